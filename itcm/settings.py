"""Settings dataclasses from TOML: unknown keys, wrong types and bad numbers are clear errors.

Every float setting must be finite and at most `MAX_MAGNITUDE` in size, and lie in
the range its field declares with `limits`; a field where infinity means something
opts in with `ALLOW_INF` in its metadata. Errors name the place (file, table) and
the key, e.g. ``scenarios/x.toml [task].pick_and_place.pick_xy[0]``.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from itcm.errors import InvalidSetting

T = TypeVar("T")

# No setting of the project (lengths [m], angles [deg or rad], durations [s], rates
# [Hz], gains, weights) comes near 1e9 in any use; the cap keeps products and grid
# indices (x / step) finite and within int64, so 1e308 is refused where it is read.
MAX_MAGNITUDE = 1e9
ALLOW_INF: Mapping[str, Any] = types.MappingProxyType({"allow_inf": True})


def limits(lo: float = -math.inf, hi: float = math.inf, **extra: Any) -> dict[str, Any]:
    """Field metadata for a number (or each number of a tuple) that must lie in [lo, hi]."""
    return {"limits": (lo, hi), **extra}


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a syntax error names the file and the line."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except FileNotFoundError as err:
        raise InvalidSetting(f"scenario file not found: {path}") from err
    except IsADirectoryError as err:
        raise InvalidSetting(f"{path}: a folder, not a scenario file") from err
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise InvalidSetting(f"{path}: not valid TOML: {err}") from err


def _number(value: float, where: str, meta: Mapping[str, Any]) -> float:
    value = float(value)
    if math.isnan(value):
        raise InvalidSetting(f"{where}: must be a number, got nan")
    if math.isinf(value) and not meta.get("allow_inf"):
        raise InvalidSetting(f"{where}: must be finite, got {value}")
    if math.isfinite(value) and abs(value) > MAX_MAGNITUDE:
        raise InvalidSetting(f"{where}: {value!r} is out of range (|value| ≤ {MAX_MAGNITUDE:g})")
    lo, hi = meta.get("limits", (-math.inf, math.inf))
    if not lo <= value <= hi:
        raise InvalidSetting(f"{where}: must be in [{lo:g}, {hi:g}], got {value!r}")
    return value


def _convert(value: Any, hint: Any, where: str, meta: Mapping[str, Any]) -> Any:
    origin = typing.get_origin(hint)
    if dataclasses.is_dataclass(hint):
        return from_dict(hint, value, where)  # type: ignore[arg-type]
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list | tuple):
            raise InvalidSetting(f"{where}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{where}[{i}]", meta) for i, v in enumerate(value))
        if len(args) != len(value):
            raise InvalidSetting(f"{where}: expected {len(args)} values, got {len(value)}")
        return tuple(
            _convert(v, a, f"{where}[{i}]", meta)
            for i, (v, a) in enumerate(zip(value, args, strict=True))
        )
    if origin in (typing.Union, types.UnionType):
        errors = []
        for arg in typing.get_args(hint):
            if arg is type(None):
                if value is None:
                    return None
                continue
            try:
                return _convert(value, arg, where, meta)
            except InvalidSetting as err:
                errors.append(str(err))
        raise InvalidSetting(" or ".join(errors) if errors else f"{where}: {value!r} is not {hint}")
    if origin is typing.Literal:
        if value not in typing.get_args(hint):
            raise InvalidSetting(f"{where}: {value!r} is not one of {typing.get_args(hint)}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InvalidSetting(f"{where}: expected a number, got {value!r}")
        return _number(value, where, meta)
    if hint in (int, str, bool):
        if not isinstance(value, hint) or (hint is int and isinstance(value, bool)):
            raise InvalidSetting(f"{where}: expected {hint.__name__}, got {value!r}")
        if hint is int and "limits" in meta:
            _number(value, where, meta)
        return value
    return value


def from_dict(cls: type[T], data: Any, where: str = "settings") -> T:
    """Build the (frozen) dataclass `cls` from a mapping, checking names, types and numbers.

    Missing keys take the dataclass defaults; nested dataclasses come from sub-tables.
    A value that is not a table (`record = 5`) is refused, as is a float that is not
    finite (unless its field's metadata has `ALLOW_INF`), larger than `MAX_MAGNITUDE`
    or outside its field's `limits`.
    """
    if not isinstance(data, Mapping):
        raise InvalidSetting(f"{where}: expected a table of settings, got {data!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise InvalidSetting(f"{where}: unknown setting(s) {unknown}; valid: {list(fields)}")
    kwargs = {k: _convert(v, hints[k], f"{where}.{k}", fields[k].metadata) for k, v in data.items()}
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as err:  # InvalidSetting of __post_init__ included
        raise InvalidSetting(f"{where}: {err}") from err
