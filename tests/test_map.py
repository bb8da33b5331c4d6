"""The map value: its provenance, checked and normalised."""

from __future__ import annotations

import pytest

from itcm.errors import InvalidSetting
from itcm.map import MapMeta
from itcm.mapfile import load_map, save_map
from tests.maps import level_map


def test_lift_layers_are_sorted_unique_integers_and_survive_the_file(tmp_path):
    meta = MapMeta(lift_layers=[2, 0, 2.0])
    assert meta.lift_layers == (0, 2)
    for bad in ((), (0.5,), (float("nan"),)):
        with pytest.raises(InvalidSetting, match="lift_layers"):
            MapMeta(lift_layers=bad)
    m = level_map([[-8, 0, 0, 0, 0, 0]], [0.5])
    assert m.meta.lift_layers == (0,)  # default: one recorded lift, layer 0
    path = tmp_path / "m.npz"
    save_map(m, path)
    assert load_map(path).meta == m.meta
