"""The same scenario and seed give the same bytes whatever the process around them:
Python's hash seed, the BLAS / OpenMP / llvmpipe thread counts, and another run
competing for the cores at the same time.

Two interpreters run the same short `itcm trial` and the same Gymnasium episode at
once, one with `PYTHONHASHSEED=0` and every library on one thread, the other with
another hash seed and several threads; their `trial.json`, bag files and
observations must be byte-identical (one interpreter's run twice in a row is what
`test_operator_human.test_same_seed_same_trial` and `test_envs` check).
"""

from __future__ import annotations

import filecmp
import os
import subprocess
import sys
from pathlib import Path

from tests.paths import ROOT

SCENARIO = """
[task]
kind = "pick_and_place"
[trial]
max_seconds = 4.0
"""

# One process: the trial through the CLI, then a seeded episode of the environment
# whose observations' bytes are hashed (every key, in sorted order).
RUN = """
import hashlib, sys
import numpy as np
from itcm.cli import main
assert main(["trial", sys.argv[1], "--pose", "expert", "--seed", "1", "--out", sys.argv[2]]) == 0
import gymnasium as gym
import sim  # registers the environments
env = gym.make("itcm/PickPlace-v0")
h = hashlib.sha256()
obs, _ = env.reset(seed=3)
rng = np.random.default_rng(3)
for _ in range(40):
    for key in sorted(obs):
        h.update(np.ascontiguousarray(obs[key]).tobytes())
    obs, *_ = env.step(rng.uniform(-1, 1, 8).astype(np.float32))
env.close()
print(h.hexdigest())
"""

SETTINGS = (
    {
        "PYTHONHASHSEED": "0",
        "OMP_NUM_THREADS": "1",
        "OPENBLAS_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
        "LP_NUM_THREADS": "1",
    },
    {
        "PYTHONHASHSEED": "4242",
        "OMP_NUM_THREADS": "4",
        "OPENBLAS_NUM_THREADS": "4",
        "MKL_NUM_THREADS": "4",
        "LP_NUM_THREADS": "4",
    },
)


def test_hash_seed_and_thread_counts_change_no_byte(tmp_path: Path) -> None:
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO)
    runs = []
    for k, settings in enumerate(SETTINGS):
        env = {**os.environ, **settings, "PYTHONPATH": str(ROOT)}
        out = tmp_path / f"t{k}"
        proc = subprocess.Popen(
            [sys.executable, "-c", RUN, str(scenario), str(out)],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        runs.append((out, proc))
    results = []
    for out, proc in runs:
        stdout, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr
        results.append((out, stdout.split()[-1]))
    (a, obs_a), (b, obs_b) = results
    assert obs_a == obs_b
    assert (a / "trial.json").read_bytes() == (b / "trial.json").read_bytes()
    files = sorted(p.name for p in (a / "bag").iterdir())
    assert "metadata.yaml" in files and any(f.endswith(".db3") for f in files)
    same, differ, errors = filecmp.cmpfiles(a / "bag", b / "bag", files, shallow=False)
    assert same == files and not differ and not errors
