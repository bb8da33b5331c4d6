"""Settings from TOML: types converted, unknown keys and wrong types rejected."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest

from itcm.errors import InvalidSetting
from itcm.settings import ALLOW_INF, MAX_MAGNITUDE, from_dict, limits, load_toml
from itcm.task_settings import TaskSettings


@dataclass(frozen=True)
class Inner:
    gain: float = 1.0
    name: str = "a"


@dataclass(frozen=True)
class Outer:
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    many: tuple[float, ...] = ()
    count: int = 1
    flag: bool = False
    maybe: tuple[float, float] | None = None
    inner: Inner = field(default_factory=Inner)


def test_nested_tables_and_tuples_convert():
    s = from_dict(
        Outer,
        {"xyz": [1, 2.5, 3], "many": [1, 2], "count": 4, "maybe": [0.5, 1], "inner": {"gain": 2}},
    )
    assert s == Outer(
        xyz=(1.0, 2.5, 3.0), many=(1.0, 2.0), count=4, maybe=(0.5, 1.0), inner=Inner(gain=2.0)
    )
    assert isinstance(s.xyz[0], float)
    assert from_dict(Outer, {}) == Outer()


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"nope": 1}, "unknown setting"),
        ({"xyz": [1, 2]}, "expected 3 values"),
        ({"count": 1.5}, "expected int"),
        ({"count": True}, "expected int"),
        ({"flag": "yes"}, "expected bool"),
        ({"xyz": "abc"}, "expected a list"),
        ({"inner": {"gain": "x"}}, r"inner\.gain"),
    ],
)
def test_bad_values_name_the_setting(data, message):
    with pytest.raises(InvalidSetting, match=message):
        from_dict(Outer, data, "test")


def test_toml_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[record\nminutes = 1")
    with pytest.raises(InvalidSetting, match=r"bad\.toml"):
        load_toml(bad)
    with pytest.raises(InvalidSetting, match="not found"):
        load_toml(tmp_path / "missing.toml")


@dataclass(frozen=True)
class Bounded:
    gain: float = 1.0
    timeout: float = field(default=math.inf, metadata=ALLOW_INF)
    ratio: float = field(default=0.5, metadata=limits(0.0, 1.0))
    count: int = field(default=1, metadata=limits(1))
    point: tuple[float, float] | None = None


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"gain": math.nan}, r"t\.gain: must be a number, got nan"),
        ({"gain": math.inf}, r"t\.gain: must be finite, got inf"),
        ({"gain": -math.inf}, r"t\.gain: must be finite, got -inf"),
        ({"gain": 1e308}, r"t\.gain: 1e\+308 is out of range"),
        ({"timeout": math.nan}, r"t\.timeout: must be a number, got nan"),
        ({"ratio": 1.5}, r"t\.ratio: must be in \[0, 1\], got 1\.5"),
        ({"count": 0}, r"t\.count: must be in \[1, inf\], got 0"),
        ({"point": [0.0, math.nan]}, r"t\.point\[1\]: must be a number, got nan"),
        ({"point": [0.0, "a"]}, r"t\.point\[1\]: expected a number, got 'a'"),
    ],
)
def test_numbers_are_finite_and_in_range(data, message):
    with pytest.raises(InvalidSetting, match=message):
        from_dict(Bounded, data, "t")


def test_inf_only_where_the_field_opts_in():
    assert from_dict(Bounded, {"timeout": math.inf}).timeout == math.inf
    assert from_dict(Bounded, {"gain": -MAX_MAGNITUDE}).gain == -MAX_MAGNITUDE
    assert from_dict(Bounded, {"ratio": 1, "count": 3}) == Bounded(ratio=1.0, count=3)


@pytest.mark.parametrize("value", [5, "x", [1, 2]])
def test_a_scalar_for_a_table_is_refused(value):
    with pytest.raises(InvalidSetting, match=r"t\.inner: expected a table of settings"):
        from_dict(Outer, {"inner": value}, "t")
    with pytest.raises(InvalidSetting, match=r"top: expected a table of settings"):
        from_dict(Outer, value, "top")


def test_post_init_errors_name_the_place():
    with pytest.raises(InvalidSetting, match=r"f\.toml \[task\]: task\.height must be > 0 m"):
        from_dict(TaskSettings, {"height": 0.0}, "f.toml [task]")
