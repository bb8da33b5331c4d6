"""Settings from TOML: types converted, unknown keys and wrong types rejected."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from itcm.errors import InvalidSetting
from itcm.settings import from_dict, load_toml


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
