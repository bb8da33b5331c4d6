"""Cell sets: keys, ∩ with the min, ∪ with the max, and the laws of both."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from itcm.cellset import CellScores, intersect, key_column, task_keys, task_unkeys, union
from itcm.errors import InvalidSetting


def _parts(rng, n: int, size: int = 60) -> list[CellScores]:
    out = []
    for _ in range(n):
        cells = rng.integers(-4, 5, (size, 4))
        cells[:, 2] %= 16
        out.append(CellScores.from_cells(cells, rng.random(size)))
    return out


def _as_dict(c: CellScores) -> dict[int, float]:
    return dict(zip(c.keys.tolist(), c.score.tolist(), strict=True))


def _same(a: CellScores, b: CellScores) -> bool:
    return np.array_equal(a.keys, b.keys) and np.array_equal(a.score, b.score)


def test_keys_round_trip_and_are_linear():
    rng = np.random.default_rng(0)
    cells = rng.integers(-1000, 1000, (200, 4))
    np.testing.assert_array_equal(task_unkeys(task_keys(cells)), cells)
    shift = np.array([7, -3, 0, 2])
    offset = task_keys([shift])[0] - task_keys([[0, 0, 0, 0]])[0]
    assert np.all(task_keys(cells + shift) - task_keys(cells) == offset)
    order = np.lexsort(cells.T[::-1])
    assert np.all(np.diff(task_keys(cells[order])) >= 0)
    with pytest.raises(InvalidSetting, match="beyond"):
        task_keys([[20000, 0, 0, 0]])


def test_intersection_keeps_common_cells_with_the_min():
    a = CellScores.from_cells([[0, 0, 0, 0], [1, 0, 0, 0], [2, 0, 3, 0]], [0.9, 0.2, 0.5])
    b = CellScores.from_cells([[1, 0, 0, 0], [2, 0, 3, 0], [5, 5, 5, 5]], [0.7, 0.6, 0.1])
    r = intersect(a, b)
    np.testing.assert_array_equal(r.cells, [[1, 0, 0, 0], [2, 0, 3, 0]])
    np.testing.assert_array_equal(r.score, [0.2, 0.5])


def test_union_keeps_all_cells_with_the_max():
    a = CellScores.from_cells([[0, 0, 0, 0], [1, 0, 0, 0]], [0.9, 0.2])
    b = CellScores.from_cells([[1, 0, 0, 0], [-1, 2, 0, 1]], [0.7, 0.1])
    r = union(a, b)
    np.testing.assert_array_equal(r.cells, [[-1, 2, 0, 1], [0, 0, 0, 0], [1, 0, 0, 0]])
    np.testing.assert_array_equal(r.score, [0.1, 0.9, 0.7])


def test_repeated_cells_keep_the_max():
    c = CellScores.from_cells([[1, 1, 1, 1], [0, 0, 0, 0], [1, 1, 1, 1]], [0.3, 0.5, 0.8])
    np.testing.assert_array_equal(c.cells, [[0, 0, 0, 0], [1, 1, 1, 1]])
    np.testing.assert_array_equal(c.score, [0.5, 0.8])
    with pytest.raises(InvalidSetting, match="increasing"):
        CellScores(np.array([3, 1]), np.array([0.1, 0.2]))


def test_merge_laws_order_and_idempotence():
    rng = np.random.default_rng(1)
    parts = _parts(rng, 3)
    for op in (intersect, union):
        results = [op(*p) for p in itertools.permutations(parts)]
        assert all(_same(results[0], r) for r in results[1:])
        assert _same(op(op(parts[0], parts[1]), parts[2]), op(parts[0], op(parts[1], parts[2])))
        assert _same(op(parts[0], parts[0]), parts[0])
        assert _same(op(parts[0]), parts[0])
    a, b = _as_dict(parts[0]), _as_dict(parts[1])
    assert _as_dict(intersect(parts[0], parts[1])) == {k: min(a[k], b[k]) for k in a if k in b}
    expect = {k: max(a.get(k, -1.0), b.get(k, -1.0)) for k in a | b}
    assert _as_dict(union(parts[0], parts[1])) == expect
    assert len(intersect(parts[0], parts[1])) < min(len(parts[0]), len(parts[1]))


def test_key_columns_are_the_cell_indices():
    cells = np.array([[-3, 7, 15, -2], [0, -16000, 0, 16000]])
    keys = task_keys(cells)
    for c in range(4):
        np.testing.assert_array_equal(key_column(keys, c), cells[:, c])


def test_an_empty_set_is_the_identity_of_the_union():
    part = intersect(*_parts(np.random.default_rng(2), 1))
    assert _same(union(CellScores.from_cells(np.zeros((0, 4)), []), part), part)
