"""Build time of an ITCM from 160,000 samples: the thesis' 53 min of recording at 50 Hz.

Two sets of random in-limit arm samples, the lift fixed:

- "uniform": drawn uniformly within the joint limits; most TCPs miss the height
  band, as in an unfiltered recording;
- "at height": uniform samples kept only if their TCP lies in the height band, as
  in the thesis' recording (its TCP height was commanded): every sample goes
  through the whole pipeline.

Prints the build time, samples per second, map size (cells and file size) and
the mean offset of the kept samples from their cell centres. Target: under 5 s
on one core. Run: `.venv/bin/python benchmarks/bench_build.py`.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
from targets import check, finish

from itcm.build_settings import BuildSettings
from itcm.builder import build_map
from itcm.mapfile import save_map
from itcm.robot import TCP_FRAME, TiagoKinematics

N_SAMPLES = 160_000
LIFT = 0.05  # m, fixed as in the thesis; about 4 % of uniform samples reach 0.41 m
SEED = 20180101
TARGET_S = 5.0  # build time [s] of N_SAMPLES on one core (README)


def samples_in_band(kin: TiagoKinematics, rng: np.random.Generator, settings: BuildSettings):
    """N_SAMPLES random in-limit arm configurations (N, 7) whose TCP is in the band."""
    half = settings.grid.step / 2
    kept: list[np.ndarray] = []
    total = 0
    while total < N_SAMPLES:
        q = rng.uniform(kin.arm_lower, kin.arm_upper, (500_000, 7))
        z = kin.fk(TCP_FRAME, q, LIFT)[:, 2, 3]
        q = q[np.abs(z - settings.reference_height) <= half]
        kept.append(q)
        total += len(q)
    return np.concatenate(kept)[:N_SAMPLES]


def run(name: str, q: np.ndarray, kin: TiagoKinematics, settings: BuildSettings) -> float:
    """Build `q` once (after a warm-up); prints the figures and returns the time [s]."""
    build_map(q[:1000], LIFT, kin, settings)  # warm-up: imports, caches
    start = time.perf_counter()
    m = build_map(q, LIFT, kin, settings)
    seconds = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "map.npz"
        save_map(m, path)
        size_mb = path.stat().st_size / 1e6
    err = 1e3 * np.asarray(m.meta.centre_error)
    print(
        f"{name:>9}: {len(q)} samples, {m.meta.n_kept} in the height band, "
        f"built in {seconds:.2f} s ({len(q) / seconds:,.0f} samples/s); "
        f"map {len(m)} cells, {size_mb:.1f} MB; mean offset to the cell centre "
        f"x {err[0]:.1f} mm, y {err[1]:.1f} mm, z {err[2]:.1f} mm, "
        f"rotation {np.degrees(m.meta.centre_angle):.1f}°"
    )
    return seconds


def main() -> None:
    kin = TiagoKinematics()
    settings = BuildSettings()
    rng = np.random.default_rng(SEED)
    uniform = run(
        "uniform", rng.uniform(kin.arm_lower, kin.arm_upper, (N_SAMPLES, 7)), kin, settings
    )
    at_height = run("at height", samples_in_band(kin, rng, settings), kin, settings)
    check(f"build of {N_SAMPLES:,} uniform samples", uniform, TARGET_S, "s", at_most=True)
    check(f"build of {N_SAMPLES:,} samples at height", at_height, TARGET_S, "s", at_most=True)
    finish()


if __name__ == "__main__":
    main()
