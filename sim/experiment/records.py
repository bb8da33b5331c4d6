"""trial.json and experiment.json as strict JSON: a missing number is null, never NaN.

Python's `json` writes a non-finite float as the bare word NaN or Infinity, which
strict readers (JavaScript's JSON.parse, jq, Go, `json.loads` with a
`parse_constant` that refuses them) reject. `to_json` writes every non-finite float
as null (the Expert condition's map score, the metrics of a bag whose pen never
moved); the readers take null and, from files written before, NaN alike:
`trial_row` and `nan_if_none` give NaN back where `TrialRow` and `BasePose` hold a
float.
"""

from __future__ import annotations

import json
import math
import typing
from typing import Any

from itcm.report import TrialRow

_FLOAT_FIELDS = tuple(k for k, hint in typing.get_type_hints(TrialRow).items() if hint is float)
"""`TrialRow`'s fields that are floats, NaN where a trial has no value (csa, cst,
sal, ldlj, the pose error); the `float | None` ones stay None."""


def strict(value: Any) -> Any:
    """`value` (JSON-ready: dicts, lists, numbers, strings) with every non-finite
    float replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict(v) for v in value]
    return value


def to_json(value: Any) -> str:
    """Strict JSON text of `value` (`strict`), indented by 1, with a final newline."""
    return json.dumps(strict(value), indent=1, allow_nan=False) + "\n"


def nan_if_none(value: float | None) -> float:
    """A float read from JSON: NaN for null."""
    return math.nan if value is None else float(value)


def trial_row(record: dict[str, Any]) -> TrialRow:
    """The `TrialRow` of a trial record (trial.json's content), NaN where its float
    fields are null."""
    row = dict(record["row"])
    for name in _FLOAT_FIELDS:
        row[name] = nan_if_none(row[name])
    return TrialRow(**row)
