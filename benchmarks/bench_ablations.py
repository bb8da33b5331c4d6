"""The ablation table (`itcm experiment --ablations`: the full operator model, then
frame mismatch, perception error and the pen's workspace edge off one at a time) at
a size given by flags: the table as measured and the wall time.

Default 6 participants × 3 conditions × (2 practice + 3 recorded) per variant,
failures retried: four experiments. Without `--map` a map is made first as
`bench_experiment.py` makes one (its time is not counted).

Run: `.venv/bin/python benchmarks/bench_ablations.py [--map MAP] [--out DIR]
[--workers 2] [--participants 6] [--reps 3] [--practice 2]`.
Exits non-zero when the run fails (there is no time target).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

from bench_experiment import make_map, size_parser, timed_experiment


def run() -> int:
    args = size_parser(__doc__, "folder of the four experiments", practice=2, reps=3).parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp:
        map_path = args.map or str(make_map(Path(tmp)))
        out = Path(args.out or Path(tmp) / "ablations")
        code, wall = timed_experiment(map_path, out, args, "--ablations", "--quiet")
        if code != 0:
            return code
        print((out / "ablations.md").read_text())
    print(f"wall {wall:.0f} s with {args.workers} workers")
    return 0


if __name__ == "__main__":
    sys.exit(run())
