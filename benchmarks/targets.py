"""A benchmark's targets: each figure printed against its target, exit status 1 on a miss.

Used by the `bench_*.py` scripts (run as scripts, so this folder is on sys.path):
`check` prints one line per target and remembers a miss; `finish` exits 1 if any
target was missed, so `make bench` fails.
"""

from __future__ import annotations

import sys

missed: list[str] = []


def check(what: str, measured: float, target: float, unit: str, *, at_most: bool) -> bool:
    """Print `what` against its target (`measured` ≤ `target` if `at_most`, else ≥)."""
    ok = measured <= target if at_most else measured >= target
    sign = "≤" if at_most else "≥"
    print(f"{'met' if ok else 'MISSED'}: {what} {measured:.3g} {unit} (target {sign} {target:g})")
    if not ok:
        missed.append(what)
    return ok


def finish() -> None:
    """Exit 1 naming the missed targets, if any."""
    if missed:
        print(f"targets missed: {', '.join(missed)}", file=sys.stderr)
        sys.exit(1)
