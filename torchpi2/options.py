"""Declared options: what a task or learner takes besides the job's settings, declared beside its
class, and the checks that options and ``train.py`` flags share.

A task or learner lists its options in the class attribute ``options``, a tuple of
:class:`Option`: the keyword of its constructor, its type, ``--help`` text and check; the
default is the constructor's (:func:`constructor_default`). :mod:`torchpi2.cli` derives a flag
from each declaration, :mod:`torchpi2.config` checks a config's ``task_options`` and
``learner_options`` against them. This module imports nothing of torchpi2, so that tasks and
learners can import it.
"""

from __future__ import annotations

import inspect
import math
import types
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

SEED_LIMIT = 2**63
"""Seeds are integers in [0, 2^63) (what a torch generator accepts as a non-negative seed)."""


# ------------------------------------------------------------------------ checks


@dataclass(frozen=True)
class Check:
    """A requirement on a value, e.g. "a positive integer"; calling it raises ``ValueError``."""

    test: Callable[[Any], bool]
    requirement: str

    def __call__(self, value: Any) -> Any:
        if not self.test(value):
            raise ValueError(f"must be {self.requirement}, got {value}")
        return value


def _finite(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _integer(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


POSITIVE_INT = Check(lambda x: _integer(x) and x >= 1, "a positive integer")
NON_NEGATIVE_INT = Check(lambda x: _integer(x) and x >= 0, "zero or a positive integer")
AT_LEAST_TWO = Check(lambda x: _integer(x) and x >= 2, "at least 2")
POSITIVE = Check(lambda x: _finite(x) and x > 0, "a positive number")
NON_NEGATIVE = Check(lambda x: _finite(x) and x >= 0, "zero or a positive number")
SEED = Check(lambda x: _integer(x) and 0 <= x < SEED_LIMIT, "an integer in [0, 2^63)")


@dataclass(frozen=True)
class Numbers:
    """Command-line text → comma-separated finite numbers, as many as one of ``lengths`` (any
    number if empty): a float where one number is allowed and given, else a tuple. Raises
    ``ValueError`` with a one-line message."""

    lengths: tuple[int, ...] = ()

    def __call__(self, text: str) -> float | tuple[float, ...]:
        try:
            values = tuple(float(part) for part in text.split(","))
        except ValueError:
            raise ValueError(f"expected comma-separated numbers, got {text!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"must be finite numbers, got {text!r}")
        if self.lengths and len(values) not in self.lengths:
            want = ", ".join(map(str, self.lengths[:-1])) + " or " * (len(self.lengths) > 1)
            raise ValueError(
                f"expected {want}{self.lengths[-1]} numbers, got {len(values)}: {text!r}"
            )
        return values[0] if len(values) == 1 and 1 in self.lengths else values


# ----------------------------------------------------------------------- options


@dataclass(frozen=True)
class Option:
    """One option: a keyword ``name`` of a constructor (or a :class:`TrainConfig` field), and
    the flag ``--name`` derived from it.

    ``type`` is its type hint (``int``, ``str``, ``tuple[float, ...]``, …); ``help`` the
    ``--help`` text; ``check`` and ``choices`` the values allowed; ``parse`` turns the flag's
    text into the value where ``type`` cannot (e.g. :class:`Numbers`); ``metavar`` names the
    value in ``--help``.
    """

    name: str
    type: Any
    help: str
    check: Check | None = None
    choices: Sequence[str] | None = None
    parse: Callable[[str], Any] | None = None
    metavar: str | None = None

    @property
    def flag(self) -> str:
        """``--learning-rate`` for the option ``learning_rate``."""
        return flag(self.name)

    def validate(self, value: Any) -> None:
        """Raise ``ValueError`` (one line, without the flag) unless ``value`` is of the option's
        type, among its choices and passes its check (a list counts as a tuple); a value of
        another type is refused with the check's requirement where there is one."""
        if isinstance(value, list):
            value = tuple(value)
        if not of_type(value, self.type):
            wanted = type_name(self.type) if self.check is None else self.check.requirement
            raise ValueError(f"must be {wanted}, got {value!r}"[:200])
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"unknown value {value!r}; choose from {', '.join(self.choices)}")
        if self.check is not None:
            self.check(value)


def flag(name: str) -> str:
    """``--learning-rate`` for the name ``learning_rate``."""
    return "--" + name.replace("_", "-")


def declared(cls: type) -> dict[str, Option]:
    """The options that ``cls`` (a task or learner class) declares, by name."""
    return {o.name: o for o in getattr(cls, "options", ())}


def constructor_default(cls: type, name: str) -> Any:
    """The default of the keyword ``name`` of ``cls(...)``, following ``**kwargs`` up the base
    classes; ``None`` where it has none."""
    for klass in cls.__mro__:
        if "__init__" in vars(klass):
            parameter = inspect.signature(klass.__init__).parameters.get(name)
            if parameter is not None:
                return None if parameter.default is parameter.empty else parameter.default
    return None


def accepted_options(cls: type) -> set[str]:
    """Keyword arguments ``cls(...)`` accepts, following ``**kwargs`` up the base classes."""
    names: set[str] = set()
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        params = inspect.signature(klass.__init__).parameters.values()
        names |= {p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}
        if not any(p.kind is p.VAR_KEYWORD for p in params):
            break
    return names - {"self"}


# ------------------------------------------------------------------------- types


def of_type(value: Any, hint: Any) -> bool:
    """Whether ``value`` is of the type ``hint`` (an ``int`` is a ``float``, a ``bool`` is
    neither; ``dict`` means a dict with string keys)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        return any(of_type(value, arg) for arg in args)
    if origin is tuple:
        return isinstance(value, tuple) and all(of_type(v, args[0]) for v in value)
    if origin is dict:
        return isinstance(value, dict) and all(isinstance(k, str) for k in value)
    if hint is type(None):
        return value is None
    if hint is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, hint)


def type_name(hint: Any) -> str:
    """``int``, ``float or tuple[float, ...]``: ``hint`` as the text of a message."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return " or ".join(type_name(arg) for arg in typing.get_args(hint))
    return getattr(hint, "__name__", str(hint)) if typing.get_origin(hint) is None else str(hint)


def value_type(hint: Any) -> Any:
    """``int`` for ``int | None`` and so on: the type a flag's text becomes."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    return args[0] if typing.get_origin(hint) in (typing.Union, types.UnionType) else hint
