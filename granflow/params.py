"""Parameters declared as data: one declaration converts, validates and documents a value.

A ``Param`` pairs a converter (``positive_real``, ``boolean``, ``one_of("a", "b")``,
``integer(low=1)``, ``array_of(real)``...) with a unit and a one-line description. Scene
keys declare theirs in tables (``granflow.scene``); a plugin declares its constructor's
parameters with ``@declare`` on ``__init__``, whose signature keeps the defaults. The same
declarations convert what a scene or ``--set`` gives, refuse what does not fit with an error
naming the field, and fill ``granflow plugins NAME``.

A converter returns the value in its declared type, or raises ValueError saying why not; a
``Param`` names the field in a SceneError:

>>> integer(low=1)(1e4)
10000
>>> array_of(real, length=2)([0, 1.5])
[0.0, 1.5]
>>> one_of("hertz", "hooke")("hooke")
'hooke'
>>> positive_real(0)
Traceback (most recent call last):
ValueError: must be a real > 0
>>> dt = Param(positive_real, "time step", unit="s", default=2e-4)
>>> dt.apply("run.dt", -1e-4)
Traceback (most recent call last):
granflow.errors.SceneError: run.dt = -0.0001: must be a real > 0
>>> dt.describe("dt")
'dt [s]: real > 0, default 0.0002. time step'
"""

from __future__ import annotations

import functools
import inspect
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from .errors import SceneError


class _Marker:
    """A default that is no value: ``REQUIRED`` or ``ABSENT``."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __repr__(self) -> str:
        return self.name


REQUIRED: Any = _Marker("required")  # a Param default: the value must be given
ABSENT: Any = _Marker("optional")  # a Param default: the key may be left out


class Invalid(ValueError):
    """A refusal of one part of a nested value: where in it (``[2].a[0]``), the part, why.

    Containers (``array_of``, ``table_of``) raise it so that the error names the entry
    itself, ``walls.segments[2].a[0] = nan``, rather than the whole list."""

    def __init__(self, where: str, value: Any, reason: str) -> None:
        self.where, self.value, self.reason = where, value, reason
        super().__init__(f"{where} = {value!r}: {reason}")

    def inside(self, where: str) -> Invalid:
        """The same refusal, one level further out (``where`` before the path so far)."""
        return Invalid(where + self.where, self.value, self.reason)


def _refusal(where: str, value: Any, exc: ValueError) -> Invalid:
    """``exc`` raised for the part ``value`` at ``where``, as an ``Invalid``."""
    return exc.inside(where) if isinstance(exc, Invalid) else Invalid(where, value, str(exc))


class Converter:
    """Turns a given value into the declared type, or raises ValueError with the reason."""

    @property
    def description(self) -> str:
        """What it accepts, in a few words (a class attribute where it is fixed)."""
        return "any value"

    def __call__(self, value: Any) -> Any:
        return value

    def __str__(self) -> str:
        return self.description


@dataclass(frozen=True)
class Real(Converter):
    """A finite real number, optionally bounded (``low``/``high``, open or closed)."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    @property
    def description(self) -> str:
        lo, hi = self.low, self.high
        if lo is not None and hi is not None:
            left, right = "(" if self.low_open else "[", ")" if self.high_open else "]"
            return f"real in {left}{lo:g}, {hi:g}{right}"
        if lo is not None:
            return f"real {'>' if self.low_open else '>='} {lo:g}"
        if hi is not None:
            return f"real {'<' if self.high_open else '<='} {hi:g}"
        return "real"

    def __call__(self, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError("must be a number")
        number = float(value)
        if not math.isfinite(number):
            raise ValueError("must be finite")
        too_low = self.low is not None and (
            number < self.low or (self.low_open and number == self.low)
        )
        too_high = self.high is not None and (
            number > self.high or (self.high_open and number == self.high)
        )
        if too_low or too_high:
            raise ValueError(f"must be a {self.description}")
        return number


@dataclass(frozen=True)
class Integer(Converter):
    """A whole number (an integral float such as 1e4 is accepted) in [``low``, ``high``]."""

    low: int | None = None
    high: int | None = None

    @property
    def description(self) -> str:
        if self.low is not None and self.high is not None:
            return f"integer in [{self.low}, {self.high}]"
        if self.high is not None:
            return f"integer <= {self.high}"
        return "integer" if self.low is None else f"integer >= {self.low}"

    def __call__(self, value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError("must be a whole number")
        if not (math.isfinite(value) and float(value).is_integer()):
            raise ValueError("must be a whole number")
        if (self.low is not None and value < self.low) or (
            self.high is not None and value > self.high
        ):
            raise ValueError(f"must be an {self.description}")
        return int(value)


class Boolean(Converter):
    """A TOML boolean, or the word true or false in any case; nothing else (not 0, 1, no)."""

    description = "boolean (true or false)"

    def __call__(self, value: Any) -> bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("true", "false"):
            return value.strip().lower() == "true"
        raise ValueError("must be true or false")


@dataclass(frozen=True)
class OneOf(Converter):
    """One of a fixed set of strings."""

    choices: tuple[str, ...]

    @property
    def description(self) -> str:
        return "one of " + ", ".join(repr(c) for c in self.choices)

    def __call__(self, value: Any) -> str:
        if not isinstance(value, str) or value not in self.choices:
            raise ValueError(f"must be {self.description}")
        return value


class Text(Converter):
    """A non-empty string."""

    description = "text"

    def __call__(self, value: Any) -> str:
        if not isinstance(value, str) or not value:
            raise ValueError("must be a non-empty string")
        return value


class FilePath(Converter):
    """A file path, as text or a path object."""

    description = "path"

    def __call__(self, value: Any) -> Path:
        if not isinstance(value, str | os.PathLike) or not str(value):
            raise ValueError("must be a path")
        return Path(value)


@dataclass(frozen=True)
class ArrayOf(Converter):
    """A list of items of one kind, of exactly ``length`` items or at least ``min_length``."""

    item: Converter
    length: int | None = None
    min_length: int = 0

    @property
    def description(self) -> str:
        size = f"{self.length} " if self.length is not None else ""
        return f"list of {size}{self.item}"

    def __call__(self, value: Any) -> list[Any]:
        if not isinstance(value, list | tuple):
            raise ValueError(f"must be a {self.description}")
        if self.length is not None and len(value) != self.length:
            raise ValueError(f"must have {self.length} entries")
        if len(value) < self.min_length:
            raise ValueError(f"must have at least {self.min_length} entries")
        out = []
        for k, item in enumerate(value):
            try:
                out.append(self.item(item))
            except ValueError as exc:
                raise _refusal(f"[{k}]", item, exc) from None
        return out


@dataclass(frozen=True)
class TableOf(Converter):
    """A table (dict) with declared keys, each converted by its ``Param``: an unknown key
    or a missing required one is refused, naming it."""

    params: tuple[tuple[str, Param], ...]

    @property
    def description(self) -> str:
        keys = ", ".join(k if p.default is REQUIRED else f"{k}?" for k, p in self.params)
        return f"table {{{keys}}}"

    def __call__(self, value: Any) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise ValueError(f"must be a {self.description}")
        declared = dict(self.params)
        out: dict[str, Any] = {}
        for key, item in value.items():
            if key not in declared:
                raise Invalid(f".{key}", item, f"unknown key (valid: {', '.join(declared)})")
            try:
                out[key] = declared[key].convert(item)
            except ValueError as exc:
                raise _refusal(f".{key}", item, exc) from None
        for key, param in declared.items():
            if key not in out and param.default is REQUIRED:
                raise Invalid(f".{key}", None, "missing")
        return out


@dataclass(frozen=True)
class Optional(Converter):
    """Either None (the default, meaning 'not set') or a value of ``inner``."""

    inner: Converter

    @property
    def description(self) -> str:
        return str(self.inner)

    def __call__(self, value: Any) -> Any:
        return None if value is None else self.inner(value)


@dataclass(frozen=True)
class OrWord(Converter):
    """A value of ``inner``, or the one word ``word`` (a choice left to granflow: "auto")."""

    word: str
    inner: Converter

    @property
    def description(self) -> str:
        return f"{self.inner} or {self.word!r}"

    def __call__(self, value: Any) -> Any:
        if value == self.word:
            return self.word
        try:
            return self.inner(value)
        except ValueError as exc:
            raise ValueError(f"{exc} (or be {self.word!r})") from None


real = Real()
positive_real = Real(0.0, low_open=True)
non_negative_real = Real(0.0)
boolean = Boolean()
text = Text()
file_path = FilePath()


def real_in(low: float, high: float, *, low_open: bool = False, high_open: bool = False) -> Real:
    """A real number in [low, high] (either end open)."""
    return Real(low, high, low_open, high_open)


def integer(low: int | None = None, high: int | None = None) -> Integer:
    """A whole number in [low, high] (either bound optional)."""
    return Integer(low, high)


def one_of(*choices: str) -> OneOf:
    """One of the given strings."""
    return OneOf(tuple(choices))


def array_of(item: Converter, length: int | None = None, min_length: int = 0) -> ArrayOf:
    """A list of ``item`` values."""
    return ArrayOf(item, length, min_length)


def table_of(**params: Param) -> TableOf:
    """A table with these keys (a ``Param`` each; ``default=ABSENT`` for optional ones)."""
    return TableOf(tuple(params.items()))


def or_word(word: str, inner: Converter) -> OrWord:
    """An ``inner`` value or the word ``word``."""
    return OrWord(word, inner)


def optional(inner: Converter) -> Optional:
    """None or an ``inner`` value."""
    return Optional(inner)


@dataclass(frozen=True)
class Param:
    """One parameter: its converter (type and range), unit, one-line description, default,
    and whether it changes the run's physics (``physics``): a resumed run may change only
    the parameters that do not (a run's length, its threads, its name)."""

    convert: Converter
    doc: str = ""
    unit: str = ""
    default: Any = REQUIRED
    physics: bool = True

    def apply(self, field: str, value: Any) -> Any:
        """``value`` converted, or a SceneError naming ``field``."""
        try:
            return self.convert(value)
        except Invalid as exc:
            raise SceneError(field + exc.where, exc.value, exc.reason) from None
        except ValueError as exc:
            raise SceneError(field, value, str(exc)) from None

    def describe(self, name: str) -> str:
        """One line for listings: name, range, unit, default and description."""
        unit = f" [{self.unit}]" if self.unit else ""
        default = (
            ", required"
            if self.default is REQUIRED
            else ", optional"
            if self.default is ABSENT or self.default is None
            else f", default {self.default!r}"
        )
        return f"{name}{unit}: {self.convert}{default}. {self.doc}".rstrip()


def convert_table(
    table: dict[str, Any], declared: dict[str, Param], prefix: str, fill: bool = True
) -> dict[str, Any]:
    """Every key of ``table`` converted by its declaration; an unknown key, a missing
    required one or a bad value raises SceneError naming ``prefix.key`` (an unknown key's
    message lists the valid ones). With ``fill`` the declared defaults are filled in."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        if key not in declared:
            valid = ", ".join(declared) or "none"
            raise SceneError(f"{prefix}.{key}", value, f"unknown key (valid: {valid})")
        out[key] = declared[key].apply(f"{prefix}.{key}", value)
    for key, param in declared.items():
        if key in out:
            continue
        if param.default is REQUIRED:
            raise SceneError(f"{prefix}.{key}", None, "missing")
        if fill and param.default is not ABSENT:
            out[key] = param.default
    return out


_DECLARED = "__granflow_parameters__"


def declare(**params: Param) -> Callable[[Callable[..., None]], Callable[..., None]]:
    """Declare a plugin constructor's parameters; defaults come from its signature.

    Every named parameter of the signature must be declared. The wrapped ``__init__``
    receives converted values, and a bad one raises SceneError naming the parameter, both
    when a scene builds the plugin and when Python code calls the constructor.

    >>> class Spring:
    ...     @declare(k=Param(positive_real, "stiffness", unit="N/m"))
    ...     def __init__(self, k=1.0):
    ...         self.k = k
    >>> Spring(k=2).k
    2.0
    >>> Spring(k=0)
    Traceback (most recent call last):
    granflow.errors.SceneError: k = 0: must be a real > 0
    >>> describe_all(parameters_of(Spring))
    ['k [N/m]: real > 0, default 1.0. stiffness']
    """

    def wrap(init: Callable[..., None]) -> Callable[..., None]:
        signature = inspect.signature(init)
        named = [
            p
            for p in list(signature.parameters.values())[1:]
            if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
        ]
        missing = {p.name for p in named} ^ set(params)
        if missing:
            raise TypeError(f"{init.__qualname__}: declare exactly its parameters ({missing})")
        declared = {
            p.name: replace(params[p.name], default=REQUIRED if p.default is p.empty else p.default)
            for p in named
        }

        @functools.wraps(init)
        def checked(self: Any, *args: Any, **kwargs: Any) -> None:
            try:
                bound = signature.bind(self, *args, **kwargs)
            except TypeError as exc:
                raise SceneError(type(self).__name__, kwargs, str(exc)) from None
            for name, value in list(bound.arguments.items())[1:]:
                bound.arguments[name] = declared[name].apply(name, value)
            init(*bound.args, **bound.kwargs)

        setattr(checked, _DECLARED, declared)
        return checked

    return wrap


def parameters_of(cls: type[object]) -> dict[str, Param] | None:
    """The declared parameters of a plugin class (None when it declares none)."""
    return getattr(cls.__init__, _DECLARED, None)


def describe_all(declared: dict[str, Param]) -> Sequence[str]:
    """One line per parameter, for listings."""
    return [param.describe(name) for name, param in declared.items()]
