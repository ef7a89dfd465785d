"""Dataclass trees to and from plain dicts (TOML), every key and value checked, errors naming the key.

A config section is a dataclass; a field's checks sit in its metadata (`checked(...)`), next to its default, so
the one definition of a setting is where `grep` finds it. Types come from the annotations: bool, int, float
(finite), str, Literal choices, `X | None` (None is written by leaving the key out: such a field defaults to
None), tuples, lists, dicts and nested dataclasses.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, Callable, Literal, get_args, get_origin, get_type_hints

from spotter.errors import SpotterError


class ConfigError(SpotterError):
    """A bad configuration key or value; the message names the key."""


# TOML has no null: a field that is None where its default is not (a parameter file without friction leaves the
# robot's own) is written as this word, and read back as None
NONE_WORD = "none"


def checked(
    default: Any = dataclasses.MISSING, *, factory: Callable | None = None, help: str | None = None, **checks: float
) -> Any:
    """A dataclass field with value checks: gt, ge, lt, le (bounds on a number or on each item of a tuple); `help`
    is its command-line help where a command's flags are made from the fields (`spotter experiment`)."""
    kwargs: dict[str, Any] = {"metadata": {"checks": checks, "help": help}}
    if factory is not None:
        kwargs["default_factory"] = factory
    else:
        kwargs["default"] = default
    return dataclasses.field(**kwargs)


_BOUNDS = {
    "gt": (lambda v, b: v > b, ">"),
    "ge": (lambda v, b: v >= b, ">="),
    "lt": (lambda v, b: v < b, "<"),
    "le": (lambda v, b: v <= b, "<="),
}


def _check_bounds(key: str, value: Any, checks: dict) -> None:
    items = value if isinstance(value, (tuple, list)) else (value,)
    for item in items:
        if not isinstance(item, (int, float)) or isinstance(item, bool):
            continue
        for name, bound in checks.items():
            ok, symbol = _BOUNDS[name]
            if not ok(item, bound):
                raise ConfigError(f"{key}: must be {symbol} {_number(bound)}, got {_number(item)}")


def _number(x: float) -> str:
    """Whole numbers in full (a seed's bound is 4294967295, not 4.29497e+09), others as %g."""
    return str(x) if isinstance(x, int) else f"{x:g}"


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def coerce(value: Any, tp: Any, key: str) -> Any:
    """`value` as type `tp`, or a ConfigError naming `key`."""
    origin, args = get_origin(tp), get_args(tp)
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        if type(None) in args and (value is None or (value == NONE_WORD and str not in inner)):
            return None
        if len(inner) == 1:
            return coerce(value, inner[0], key)
        raise ConfigError(f"{key}: unsupported type {tp}")  # not used by any section
    if value is None:
        raise ConfigError(f"{key}: a value is needed")
    if origin is Literal:
        if value not in args:
            raise ConfigError(f"{key}: must be one of {', '.join(map(str, args))}; got {value!r}")
        return value
    if tp is Any:
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, int) or isinstance(value, bool):
            raise ConfigError(f"{key}: must be a whole number, got {value!r}")
        return value
    if tp is float:
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise ConfigError(f"{key}: must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(f"{key}: must be a finite number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: must be text, got {value!r}")
        return value
    if origin in (tuple, list) or tp in (tuple, list):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key}: must be a list, got {value!r}")
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise ConfigError(f"{key}: must have {len(args)} values, got {len(value)}")
            items = [coerce(v, t, f"{key}[{i}]") for i, (v, t) in enumerate(zip(value, args))]
        else:
            item_tp = args[0] if args else Any
            items = [coerce(v, item_tp, f"{key}[{i}]") for i, v in enumerate(value)]
        return tuple(items) if (origin is tuple or tp is tuple) else items
    if origin is dict or tp is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{key}: must be a table, got {value!r}")
        value_tp = args[1] if args else Any
        return {str(k): coerce(v, value_tp, f"{key}.{k}") for k, v in value.items()}
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, key)
    raise ConfigError(f"{key}: unsupported type {_type_name(tp)}")


def from_dict(cls: type, data: Any, prefix: str = "") -> Any:
    """An instance of dataclass `cls` from a (partial) dict: missing keys take their defaults, unknown keys and bad
    values are one-line errors."""
    if isinstance(data, cls):
        return data
    if not isinstance(data, dict):
        raise ConfigError(f"{prefix or cls.__name__}: must be a table, got {data!r}")
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"{_join(prefix, unknown[0])}: unknown key; keys: {', '.join(fields)}")
    missing = [
        n
        for n, f in fields.items()
        if n not in data and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    ]
    if missing:
        raise ConfigError(f"{_join(prefix, missing[0])}: a value is needed")
    kwargs = {}
    for name, value in data.items():
        key = _join(prefix, name)
        factory = fields[name].default_factory
        if isinstance(value, dict) and factory is not dataclasses.MISSING:
            made = factory()
            if dataclasses.is_dataclass(made):  # a section's own defaults (the run's 128 environments) stay
                value = merge(to_dict(made), value)
        kwargs[name] = coerce(value, hints[name], key)
        _check_bounds(key, kwargs[name], fields[name].metadata.get("checks", {}))
    try:
        return cls(**kwargs)
    except ValueError as err:  # a section's own check (__post_init__)
        raise ConfigError(f"{prefix or cls.__name__}: {err}") from None


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def to_dict(obj: Any) -> Any:
    """A dataclass tree as TOML-ready data: tuples as lists, None fields left out."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if value is None:
                if f.default is not None and not (
                    f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
                ):
                    out[f.name] = NONE_WORD  # None against a default that is not: said, not left out
                continue
            out[f.name] = to_dict(value)
        return out
    if isinstance(obj, dict):
        return {str(k): to_dict(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    if isinstance(obj, float) and obj.is_integer() and abs(obj) < 1e15:
        return obj  # stays a float in TOML (1.0)
    return obj


def merge(base: dict, over: dict) -> dict:
    """`over` laid over `base`, table by table (a new dict; neither is changed)."""
    out = dict(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def parse_set(text: str) -> dict:
    """`a.b.c=VALUE` as {"a": {"b": {"c": VALUE}}}; VALUE is read as TOML (3e-4, true, [1, 2], "x"), else as
    bare text (`assist.mode=none`)."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise ConfigError(f"--set expects KEY=VALUE with a dotted key, e.g. ppo.learning_rate=3e-4; got {text!r}")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{key}: must be a finite number, got {raw.strip()}")
    for part in reversed(key.split(".")):
        value = {part: value}
    return value


def read_toml(path: Path) -> dict:
    try:
        return tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ConfigError(f"no config file {path}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ConfigError(f"{path}: not TOML: {err}") from None
    except OSError as err:  # a folder, no permission
        raise ConfigError(f"{path}: cannot read it ({err.strerror or err})") from None


def toml_text(data: dict) -> str:
    import tomli_w

    return tomli_w.dumps(data)
