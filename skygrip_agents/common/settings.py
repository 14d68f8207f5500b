"""The one pattern of every agent settings class: each field declared once, checked by one mechanism.

A settings class is a frozen dataclass that derives :class:`Settings`; each field
carries its default, what is allowed and a one-line meaning, as the env's argument
table (:mod:`skygrip_env.config`) does for the env's arguments::

    @dataclass(frozen=True)
    class ArmSettings(Settings):
        integral_gain: float = setting(3.0, real(0.0, 100.0), "1/s, joint-error integrator")

Construction runs every field's check; a bad value raises the class's ``error``
(a :class:`~skygrip_env.ConfigError`) naming ``Class.field``, the value and what is
allowed. :meth:`Settings.check` holds the rules between fields (an ordering of two
thresholds, say). :meth:`Settings.from_mapping` builds one from a mapping and refuses
unknown names with a "did you mean" hint; :func:`settings_table` renders the fields as
a Markdown table (name, default, allowed, meaning) for the docs.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
from collections.abc import Callable, Iterable, Mapping
from typing import Any, ClassVar, TypeVar

from skygrip_agents.common.validation import FINITE, check_real, errors_as
from skygrip_env import ConfigError, check_bool, check_choice, check_int

__all__ = ["Check", "Settings", "choice", "flag", "instance", "integer", "integer_pair", "optional", "real",
           "real_pair", "reals", "setting", "settings_table"]

_METADATA = "skygrip_setting"
S = TypeVar("S", bound="Settings")


@dataclasses.dataclass(frozen=True)
class Check:
    """A field's check: ``test(name, value)`` raises ConfigError when ``value`` is not ``allowed``."""

    allowed: str
    test: Callable[[str, Any], Any]

    def __call__(self, name: str, value: Any) -> None:
        self.test(name, value)


def _bound(x: float) -> str:
    if x == math.inf or x == FINITE:
        return "inf"
    if x == -math.inf or x == -FINITE:
        return "-inf"
    return f"{x:g}"


def real(low: float, high: float, allowed: str | None = None) -> Check:
    """A real number (not a bool or a string) in ``[low, high]`` (``validation.above/below`` for open ends)."""
    return Check(allowed or f"{_bound(low)} to {_bound(high)}", lambda n, v: check_real(n, v, low, high))


def integer(low: int, high: int) -> Check:
    """An integer (not a bool) in ``[low, high]``."""
    return Check(f"integers {low} to {high}", lambda n, v: check_int(n, v, low, high))


def flag() -> Check:
    """True or False."""
    return Check("bool", check_bool)


def choice(options: Iterable[Any]) -> Check:
    """One of ``options`` (a mapping: one of its keys)."""
    options = tuple(options)
    return Check(", ".join(repr(o) for o in options), lambda n, v: check_choice(n, v, options))


def instance(cls: type) -> Check:
    """An instance of ``cls``."""
    def test(name: str, value: Any) -> None:
        if not isinstance(value, cls):
            raise ConfigError(f"{name}={value!r} must be a {cls.__name__}")
    return Check(f"a {cls.__name__}", test)


def optional(check: Check) -> Check:
    """None, or what ``check`` allows."""
    def test(name: str, value: Any) -> None:
        if value is not None:
            check(name, value)
    return Check(f"None or {check.allowed}", test)


def _sequence(name: str, value: Any, what: str) -> tuple:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise ConfigError(f"{name}={value!r} must be {what}")
    return tuple(value)


def reals(ranges: Iterable[tuple[float, float]], allowed: str | None = None) -> Check:
    """A sequence with one real number per ``(low, high)`` range."""
    ranges = tuple(ranges)

    def test(name: str, value: Any) -> None:
        values = _sequence(name, value, f"{len(ranges)} numbers")
        if len(values) != len(ranges):
            raise ConfigError(f"{name}={value!r} must have {len(ranges)} entries, got {len(values)}")
        for i, (v, (lo, hi)) in enumerate(zip(values, ranges, strict=True)):
            check_real(f"{name}[{i}]", v, lo, hi)
    text = allowed or f"{len(ranges)} numbers, " + ", ".join(f"{_bound(lo)} to {_bound(hi)}" for lo, hi in ranges)
    return Check(text, test)


def real_pair(low: float, high: float, allowed: str | None = None) -> Check:
    """``(a, b)``, real numbers with ``low <= a <= b <= high``."""
    def test(name: str, value: Any) -> None:
        values = _sequence(name, value, f"(low, high) numbers in [{low}, {high}]")
        if len(values) != 2:
            raise ConfigError(f"{name}={value!r} must be (low, high) numbers in [{low}, {high}]")
        check_real(f"{name}[0]", values[0], low, high)
        check_real(f"{name}[1]", values[1], float(values[0]), high)
    return Check(allowed or f"(a, b), {_bound(low)} <= a <= b <= {_bound(high)}", test)


def integer_pair(low: int, high: int) -> Check:
    """``(a, b)`` as a tuple of integers with ``low <= a <= b <= high``."""
    def test(name: str, value: Any) -> None:
        if not (isinstance(value, tuple) and len(value) == 2):
            raise ConfigError(f"{name}={value!r} is not allowed; give (low, high) integers in [{low}, {high}]")
        check_int(f"{name}[0]", value[0], low, high)
        check_int(f"{name}[1]", value[1], value[0], high)
    return Check(f"(a, b) integers, {low} <= a <= b <= {high}", test)


def setting(default: Any, check: Check, meaning: str, *, factory: Callable[[], Any] | None = None) -> Any:
    """A settings field: its ``default`` (or a ``factory`` for a mutable or settings-class default),
    its ``check`` and its one-line ``meaning`` (units first)."""
    metadata = {_METADATA: (check, meaning)}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


class Settings:
    """Base of the agents' frozen settings dataclasses (see the module docstring)."""

    #: The exception a bad value raises (a subclass of ConfigError, which callers may catch by type).
    error: ClassVar[type[ConfigError]] = ConfigError

    def __post_init__(self) -> None:
        with errors_as(self.error):
            for f in dataclasses.fields(self):
                declared = f.metadata.get(_METADATA)
                if declared is None:
                    raise TypeError(f"{type(self).__name__}.{f.name} is not declared with setting()")
                declared[0](f"{type(self).__name__}.{f.name}", getattr(self, f.name))
            self.check()

    def check(self) -> None:
        """Rules between fields (raise ConfigError naming them); none by default."""

    @classmethod
    def from_mapping(cls: type[S], values: Mapping[str, Any], *, base: S | None = None) -> S:
        """``cls`` from ``values`` (field -> value) on top of ``base`` (default: the defaults).

        Unknown names raise ``cls.error`` naming them, with a "did you mean" hint and the valid names.
        """
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = [k for k in values if k not in names]
        if unknown:
            close = difflib.get_close_matches(unknown[0], names, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            listed = ", ".join(repr(name) for name in unknown)
            raise cls.error(f"unknown {cls.__name__} field(s) {listed}{hint}; valid fields: {sorted(names)}")
        start = base if base is not None else cls()
        return dataclasses.replace(start, **dict(values)) if values else start

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    return f.default_factory()  # type: ignore[misc]


def _show(value: Any) -> str:
    if isinstance(value, Settings):
        return f"{type(value).__name__}(...)"
    if isinstance(value, float) and not isinstance(value, bool):
        return f"{value:g}"
    if isinstance(value, numbers.Number) or value is None or isinstance(value, (str, tuple)):
        return repr(value)
    return type(value).__name__


def settings_table(cls: type[Settings]) -> str:
    """The fields of ``cls`` as a Markdown table: name, default, allowed, meaning."""
    rows = [("field", "default", "allowed", "meaning")]
    for f in dataclasses.fields(cls):
        check, meaning = f.metadata[_METADATA]
        rows.append((f"`{f.name}`", f"`{_show(_default(f))}`", check.allowed, meaning))
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "|".join("---" for _ in rows[0]) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows[1:]]
    return "\n".join(lines)
