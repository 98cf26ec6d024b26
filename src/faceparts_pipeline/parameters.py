"""Settings typed once: a ``parameters_*.yml`` block parsed into a frozen dataclass, with one error form.

Every pipeline's settings are frozen dataclasses whose field defaults are the only defaults (the YAML shows
those a user would change, and ``tests/test_settings_defaults.py`` fails where the two disagree). A field is
declared with :func:`setting` (shown in the YAML), :func:`code_only` (a default only the code holds) or
:func:`run_list` (the project's list of what runs: avatars, transfers, variants; none by default), with the
range it accepts; its type annotation says the rest. :func:`from_mapping` checks unknown keys, types
and ranges, recursing into nested dataclasses, and raises :class:`SettingsError`::

    parameters_segment.yml: segment.split.grow.contrast: expected a number > 0, got -1
"""

from __future__ import annotations

import dataclasses
import numbers
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any, Literal, TypeVar, Union

T = TypeVar("T")
CODE_ONLY = "code_only"  # field metadata: a default the YAML does not show
RUN_LIST = "run_list"  # field metadata: the project's list of what runs, none by default


class SettingsError(ValueError):
    """A parameter that does not hold what its setting expects: ``<file>: <key>: expected <what>, got <value>``."""

    def __init__(self, file: str, key: str, expected: str, value: Any = dataclasses.MISSING) -> None:
        self.file, self.key, self.expected = file, key, expected
        got = "" if value is dataclasses.MISSING else f", got {value!r}"
        super().__init__(f"{file}: {key}: expected {expected}{got}")


def _bounds(ge: float | None, gt: float | None, le: float | None, lt: float | None) -> str:
    """' in [0, 1)', ' > 0' and the like: the range a number must lie in."""
    low = f"[{ge:g}" if ge is not None else f"({gt:g}" if gt is not None else None
    high = f"{le:g}]" if le is not None else f"{lt:g})" if lt is not None else None
    if low and high:
        return f" in {low}, {high}"
    if low:
        return f" >= {ge:g}" if ge is not None else f" > {gt:g}"
    if high:
        return f" <= {le:g}" if le is not None else f" < {lt:g}"
    return ""


def _field(
    default: Any,
    *,
    code: bool,
    ge: float | None,
    gt: float | None,
    le: float | None,
    lt: float | None,
    check: Callable[[Any], bool] | None,
    expected: str | None,
    run: bool = False,
) -> Any:
    metadata = {CODE_ONLY: code, RUN_LIST: run, "bounds": (ge, gt, le, lt), "check": check, "expected": expected}
    if isinstance(default, dict | list) or dataclasses.is_dataclass(default):
        value = default
        return dataclasses.field(default_factory=lambda: _copy(value), metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def _copy(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy(v) for v in value]
    return value  # frozen dataclasses and tuples are immutable


def setting(
    default: Any,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    check: Callable[[Any], bool] | None = None,
    expected: str | None = None,
) -> Any:
    """A field the YAML shows (its value there must equal ``default``); numbers bounded by ``ge`` / ``gt`` / ``le`` /
    ``lt``; ``check`` a further test of the parsed value, ``expected`` what it says when that fails."""
    return _field(default, code=False, ge=ge, gt=gt, le=le, lt=lt, check=check, expected=expected)


def code_only(
    default: Any,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    check: Callable[[Any], bool] | None = None,
    expected: str | None = None,
) -> Any:
    """A field with a default only the code holds (the YAML may still set it); as :func:`setting` otherwise."""
    return _field(default, code=True, ge=ge, gt=gt, le=le, lt=lt, check=check, expected=expected)


def run_list(default: Any = None, *, check: Callable[[Any], bool] | None = None, expected: str | None = None) -> Any:
    """A field listing what the project runs (its avatars, transfers, sweep variants): the YAML holds the project's
    list, the code's default is none (``default``), so it is the one kind of field whose YAML value differs."""
    return _field(default, code=False, ge=None, gt=None, le=None, lt=None, check=check, expected=expected, run=True)


def is_run_list(field: dataclasses.Field) -> bool:
    """Whether a dataclass field is declared with :func:`run_list`."""
    return bool(field.metadata.get(RUN_LIST))


def is_code_only(field: dataclasses.Field) -> bool:
    """Whether a dataclass field is declared with :func:`code_only`."""
    return bool(field.metadata.get(CODE_ONLY))


def _is_integer(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


# type -> (what it looks like in an error, whether a value is one, the value as one)
_SCALARS: dict[Any, tuple[str, Callable[[Any], bool], Callable[[Any], Any]]] = {
    bool: ("true or false", lambda v: isinstance(v, bool), bool),
    int: ("an integer", _is_integer, int),
    float: ("a number", _is_number, float),
    str: ("a string", lambda v: isinstance(v, str), str),
    type(None): ("null", lambda v: v is None, lambda v: None),
    Any: ("a value", lambda v: True, lambda v: v),
}


def _describe(tp: Any) -> str:
    """What a value of type ``tp`` looks like, in the words of an error message."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp in _SCALARS:
        return _SCALARS[tp][0]
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    if origin in (Union, types.UnionType):
        return " or ".join(_describe(a) for a in sorted(args, key=lambda a: a is not type(None)))  # null first
    if origin is tuple:
        count = "" if len(args) == 2 and args[1] is Ellipsis else f"{len(args)} "
        return f"a list of {count}{_plural(args[0])}"
    if origin is dict:
        return f"a mapping of {_plural(args[0])} to {_plural(args[1])}"
    return "a mapping of " + ", ".join(f.name for f in dataclasses.fields(tp))


def _plural(tp: Any) -> str:
    words = {bool: "booleans", int: "integers", float: "numbers", str: "strings", Any: "values"}
    return words.get(tp, _describe(tp))


class _Mismatch(Exception):
    """A value that is not of the expected type (turned into a :class:`SettingsError` by the caller)."""


def _convert(tp: Any, value: Any, file: str, key: str) -> Any:
    """``value`` as type ``tp`` (lists become tuples, ints floats); :class:`_Mismatch` where it is not one."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp in _SCALARS:
        _, accepts, cast = _SCALARS[tp]
        if not accepts(value):
            raise _Mismatch
        return cast(value)
    if origin is Literal:
        return _convert_choice(args, value)
    if origin in (Union, types.UnionType):
        return _convert_union(args, value, file, key)
    if origin is tuple:
        return _convert_tuple(args, value, file, key)
    if origin is dict:
        if not isinstance(value, Mapping):
            raise _Mismatch
        return {_convert(args[0], k, file, key): _checked(args[1], v, file, f"{key}.{k}") for k, v in value.items()}
    if not dataclasses.is_dataclass(tp):
        raise TypeError(f"{key}: settings of type {tp!r} are not supported")
    if isinstance(value, tp):
        value = {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    elif not isinstance(value, Mapping):
        raise _Mismatch
    return from_mapping(tp, value, file, key)


def _convert_choice(choices: tuple[Any, ...], value: Any) -> Any:
    """``value`` where it is one of ``choices`` (``true`` is no ``1``)."""
    for choice in choices:
        if value == choice and type(value) is type(choice):
            return choice
    raise _Mismatch


def _convert_union(options: tuple[Any, ...], value: Any, file: str, key: str) -> Any:
    """The first of ``options`` (null and fixed choices first) that ``value`` is."""
    for option in sorted(options, key=lambda a: a is not type(None) and typing.get_origin(a) is not Literal):
        try:
            return _convert(option, value, file, key)
        except _Mismatch:
            continue
    raise _Mismatch


def _convert_tuple(args: tuple[Any, ...], value: Any, file: str, key: str) -> tuple:
    """A list as a tuple: ``tuple[T, ...]`` of any length, ``tuple[A, B]`` of exactly that many."""
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, list | tuple):
        raise _Mismatch
    if len(args) == 2 and args[1] is Ellipsis:
        return tuple(_convert(args[0], v, file, f"{key}[{i}]") for i, v in enumerate(value))
    if len(value) != len(args):
        raise _Mismatch
    return tuple(_convert(a, v, file, f"{key}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True)))


def _checked(tp: Any, value: Any, file: str, key: str) -> Any:
    try:
        return _convert(tp, value, file, key)
    except _Mismatch:
        raise SettingsError(file, key, _describe(tp), value) from None


def _parse_field(field: dataclasses.Field, tp: Any, value: Any, file: str, key: str) -> Any:
    ge, gt, le, lt = field.metadata.get("bounds", (None,) * 4)
    bounds, check = _bounds(ge, gt, le, lt), field.metadata.get("check")
    expected = field.metadata.get("expected") or _describe(tp) + bounds
    try:
        parsed = _convert(tp, value, file, key)
    except _Mismatch:
        raise SettingsError(file, key, expected, value) from None
    values = [v for v in (parsed if isinstance(parsed, tuple) else (parsed,)) if isinstance(v, int | float)]
    for v in values if bounds else ():
        if not ((ge is None or v >= ge) and (gt is None or v > gt) and (le is None or v <= le) and (lt is None or v < lt)):
            raise SettingsError(file, key, expected, value)
    if check is not None and not check(parsed):
        raise SettingsError(file, key, expected, value)
    return parsed


def parse_fields(cls: type, mapping: Mapping[str, Any] | None, file: str, key: str) -> dict[str, Any]:
    """The keys ``mapping`` gives, each checked against ``cls``'s field of that name and converted (no defaults
    filled in): for overrides merged over settings already parsed, and for :func:`from_mapping`."""
    if mapping is None:
        mapping = {}
    if not isinstance(mapping, Mapping):
        raise SettingsError(file, key, _describe(cls), mapping)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(str(k) for k in mapping if k not in fields)
    if unknown:
        raise SettingsError(file, key, f"keys among {', '.join(fields)}", unknown)
    hints = typing.get_type_hints(cls)
    return {name: _parse_field(fields[name], hints[name], value, file, f"{key}.{name}") for name, value in mapping.items()}


def from_mapping(cls: type[T], mapping: Mapping[str, Any] | None, file: str, key: str) -> T:
    """``mapping`` (a ``parameters_*.yml`` block; None: empty) as the frozen dataclass ``cls``: missing keys take the
    field defaults; unknown keys, wrong types and values out of range raise :class:`SettingsError` naming ``file``
    and the dotted ``key``. A class may check one field against another in ``check(self) -> (field, expected) |
    None``."""
    settings = cls(**parse_fields(cls, mapping, file, key))
    problem = settings.check() if hasattr(settings, "check") else None
    if problem is not None:
        name, expected = problem
        raise SettingsError(file, f"{key}.{name}", expected, getattr(settings, name))
    return settings


def validate(settings: T, file: str, key: str) -> T:
    """``settings`` (a dataclass built in code) checked as :func:`from_mapping` checks a YAML block; returned as is."""
    from_mapping(type(settings), {f.name: getattr(settings, f.name) for f in dataclasses.fields(settings)}, file, key)
    return settings


def as_plain(settings: Any) -> Any:
    """Settings as plain YAML-like values (tuples as lists), e.g. for MLflow or a checkpoint."""
    if dataclasses.is_dataclass(settings):
        return {f.name: as_plain(getattr(settings, f.name)) for f in dataclasses.fields(settings)}
    if isinstance(settings, dict):
        return {k: as_plain(v) for k, v in settings.items()}
    if isinstance(settings, tuple | list):
        return [as_plain(v) for v in settings]
    return settings
