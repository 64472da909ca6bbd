"""Read-only tables: a validated scene's data, made of ``Frozen`` dicts and tuples so that no
reader can change it under another, and ``thaw`` to get a plain copy back."""

from __future__ import annotations

from typing import Any, NoReturn


class Frozen(dict[str, Any]):
    """A dict that refuses every change: a validated scene's tables. It compares, iterates,
    serialises to JSON and pickles (as a plain dict) like any dict."""

    @staticmethod
    def _refuse() -> NoReturn:
        raise TypeError("a Scene is read-only: make a changed copy with Scene.with_overrides")

    def __setitem__(self, key: str, value: Any) -> None:
        self._refuse()

    def __delitem__(self, key: str) -> None:
        self._refuse()

    # mypy holds a dict subclass's |= to dict's |, which no refusal (nor typeshed's own
    # dict.__ior__) matches
    def __ior__(self, other: Any) -> NoReturn:  # type: ignore[misc]
        self._refuse()

    def clear(self) -> None:
        self._refuse()

    def pop(self, *args: Any) -> Any:
        self._refuse()

    def popitem(self) -> tuple[str, Any]:
        self._refuse()

    def setdefault(self, *args: Any) -> Any:
        self._refuse()

    def update(self, *args: Any, **kwargs: Any) -> None:
        self._refuse()

    def __reduce__(self) -> tuple[type, tuple[dict[str, Any]]]:
        return dict, (thaw_table(self),)

    def __deepcopy__(self, memo: dict[int, Any]) -> dict[str, Any]:
        return thaw_table(self)


def freeze(value: Any) -> Any:
    """``value`` with every dict made a ``Frozen`` and every list a tuple, all the way down."""
    if isinstance(value, dict):
        return Frozen({key: freeze(item) for key, item in value.items()})
    if isinstance(value, list | tuple):
        return tuple(freeze(item) for item in value)
    return value


def thaw(value: Any) -> Any:
    """A plain, changeable deep copy of ``value``: dicts and lists again."""
    if isinstance(value, dict):
        return thaw_table(value)
    if isinstance(value, list | tuple):
        return [thaw(item) for item in value]
    return value


def thaw_table(table: dict[str, Any]) -> dict[str, Any]:
    """``thaw`` of a table: a plain dict of plain values."""
    return {key: thaw(item) for key, item in table.items()}
