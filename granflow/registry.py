"""One kind's plugin classes by name, merged over every plugin: what a scene's names resolve
to, with the plugins that could not be used kept apart (``PluginManager.broken``)."""

from __future__ import annotations

import inspect
from abc import ABCMeta
from collections.abc import Iterator, Mapping
from contextlib import suppress
from importlib.metadata import EntryPoint
from typing import NoReturn

from .errors import GranflowError, PluginError


def unfit(base: type, kind: str, name: str, entry: object) -> str | None:
    """Why ``entry`` cannot be the ``kind`` plugin ``name`` (it is no subclass of ``base``,
    or leaves out a method ``base`` declares abstract), in one line; None when it can."""
    if not (inspect.isclass(entry) and issubclass(entry, base)):
        what = _path(entry) if inspect.isclass(entry) else repr(entry)
        return f"{kind} {name!r} = {what} is not a subclass of granflow.{base.__name__}"
    if isinstance(entry, ABCMeta) and inspect.isabstract(entry):
        missing = ", ".join(sorted(entry.__abstractmethods__))
        return (
            f"{kind} {name!r} = {_path(entry)} does not implement {missing} "
            f"(abstract in granflow.{base.__name__})"
        )
    return None


def _path(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


def one_line(exc: BaseException) -> str:
    """An error as one line, with its type unless granflow raised it on purpose."""
    text = str(exc) if isinstance(exc, GranflowError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())


class Registry(Mapping[str, type]):
    """One kind's classes by name. A plugin may provide a ``"module:Class"`` reference
    instead of a class: it is imported when first looked up, so that a command that never
    builds the class never pays for its imports, and one that cannot be imported, or does not
    fit the kind's ``base`` class, is kept in ``broken`` under its plugin's entry
    point. (A class given as itself is checked when its plugin is registered.)"""

    def __init__(
        self,
        kind: str,
        base: type,
        entries: dict[str, type | str],
        owners: dict[str, str],
        broken: dict[str, str],
    ) -> None:
        self.kind, self.base = kind, base
        self._entries, self._owners, self._broken = entries, owners, broken

    def __getitem__(self, name: str) -> type:
        entry = self._entries[name]
        if isinstance(entry, str):
            try:
                loaded = EntryPoint(name, entry, "").load()
            except Exception as exc:  # a plugin's import may raise anything
                self._refuse(name, f"{self.kind} {name!r} = {entry}: {one_line(exc)}")
            problem = unfit(self.base, self.kind, name, loaded)
            if problem:
                self._refuse(name, problem)
            entry = self._entries[name] = loaded
        return entry

    def __contains__(self, name: object) -> bool:
        """Whether some plugin provides ``name`` (usable or not: looking it up says)."""
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def _refuse(self, name: str, problem: str) -> NoReturn:
        """Keep ``problem`` in ``broken`` under the plugin that provides ``name``; raise it."""
        owner = self._owners[name]
        known = self._broken.get(owner)
        if known is None or problem not in known:
            self._broken[owner] = f"{known}; {problem}" if known else problem
        raise PluginError(f"plugin {owner}: {problem}")

    def loadable(self) -> dict[str, type]:
        """Every class that can be used; the others are left out, kept in ``broken``."""
        loaded = {}
        for name in self:
            with suppress(PluginError):
                loaded[name] = self[name]
        return loaded
