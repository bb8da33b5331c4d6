"""Build an ITCM from recorded arm configurations (SPEC §3).

Pipeline, vectorised over the N samples (no Python loop over samples; steps 2, 4 and 5
run in passes of `_CHUNK` samples, which keeps their temporaries in the cache):

1. validate: shapes, finite values, joint limits (`InvalidRecording` otherwise);
2. FK `T_base_tcp` (N, 4, 4) with each sample's lift;
3. keep samples whose TCP height is within ± step/2 of `reference_height`;
4. invert: `T_tcp_base = T_base_tcp⁻¹`, the base pose seen from the TCP, and file a
   sample recorded at lift L as a base at the reference lift raised by L − L_ref
   (`itcm.lifts`), so that recordings at several lifts keep their cells apart;
5. discretise with the map's grid (a sample tilted beyond the level bin never
   lands in a level cell, `itcm.grid`) and keep, per cell, the sample nearest the
   cell centre (`itcm.selection`, rule `settings.nearest`);
6. score the kept samples (`itcm.scoring`): penalised manipulability `w_c = w · P`
   and visibility, each min–max normalised over the map, `score = (manip + visib) / 2`.

The scores are computed only for the samples that step 5 keeps: a sample's scores
do not depend on the others and the normalisation runs over the kept cells, so
this gives the same map as scoring every sample first, for a fraction of the
singular value decompositions.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from itcm.build_settings import BuildSettings
from itcm.errors import InvalidRecording
from itcm.grid import Grid
from itcm.map import ItcmMap, MapMeta
from itcm.robot import ARM_JOINTS, LIFT_JOINT, TCP_FRAME, TiagoKinematics
from itcm.scoring import normalise, score_samples
from itcm.selection import cell_offsets, nearness, select_nearest
from itcm.transforms import rigid_inverse

__all__ = ["BuildSettings", "build_map", "validate_samples"]


# Samples per pass of the per-sample steps (FK, cells, offsets): their (n, 4, 4)
# temporaries then stay in the cache and are not allocated afresh for all N samples
# (FK of the thesis' 159,849 samples: 0.35–0.67 s of CPU whole, 0.19 s in passes of
# 16,384).
_CHUNK = 16_384


def _chunks(n: int) -> list[slice]:
    """Consecutive slices of at most `_CHUNK` of n samples."""
    return [slice(i, min(i + _CHUNK, n)) for i in range(0, n, _CHUNK)]


def _cells(grid: Grid, T_tcp_base: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cells (n, 6) of base poses (n, 4, 4), their offsets (n, 3) [m] and angles (n,)
    [rad] from the cell centres (`cell_offsets`)."""
    cells = grid.cells(T_tcp_base)
    return (cells, *cell_offsets(grid, cells, T_tcp_base))


def _first_bad(bad: np.ndarray) -> tuple[int, int]:
    i, j = np.argwhere(bad)[0]
    return int(i), int(j)


def validate_samples(
    q_arm: np.ndarray,
    lift: np.ndarray | float,
    kinematics: TiagoKinematics,
    settings: BuildSettings,
) -> tuple[np.ndarray, np.ndarray]:
    """Check recorded samples; return them as float arrays (N, 7) and (N,).

    Raises:
        InvalidRecording: wrong shapes, no samples, a non-finite value (naming the
            joint and the sample index) or, if `settings.check_limits`, a value
            beyond a joint limit by more than `settings.limit_tolerance` (naming
            the joint, sample index, value and limits).
    """
    q_arm = np.asarray(q_arm, float)
    if q_arm.ndim != 2 or q_arm.shape[1] != len(ARM_JOINTS):
        raise InvalidRecording(f"arm samples must be (N, {len(ARM_JOINTS)}), got {q_arm.shape}")
    n = q_arm.shape[0]
    if n == 0:
        raise InvalidRecording("the recording holds no samples")
    lift = np.asarray(lift, float)
    if lift.ndim == 0:
        lift = np.full(n, float(lift))
    if lift.shape != (n,):
        raise InvalidRecording(f"lift samples must be ({n},) like the arm's, got {lift.shape}")
    values = np.concatenate([q_arm, lift[:, None]], axis=1)
    names = (*ARM_JOINTS, LIFT_JOINT)
    bad = ~np.isfinite(values)
    if bad.any():
        i, j = _first_bad(bad)
        raise InvalidRecording(
            f"{names[j]} is {values[i, j]} at sample {i} "
            f"({int(bad.sum())} non-finite values in {n} samples)"
        )
    if settings.check_limits:
        lower = np.append(kinematics.arm_lower, kinematics.lift_limits[0])
        upper = np.append(kinematics.arm_upper, kinematics.lift_limits[1])
        tol = settings.limit_tolerance
        bad = (values < lower - tol) | (values > upper + tol)
        if bad.any():
            i, j = _first_bad(bad)
            raise InvalidRecording(
                f"{names[j]} = {values[i, j]:.6g} at sample {i} is outside its limits "
                f"[{lower[j]:.6g}, {upper[j]:.6g}] (tolerance {tol:g}; "
                f"{int(bad.any(axis=1).sum())} of {n} samples out of limits)"
            )
    return q_arm, lift


def build_map(
    q_arm: np.ndarray,
    lift: np.ndarray | float,
    kinematics: TiagoKinematics,
    settings: BuildSettings | None = None,
    sources: Sequence[str] = (),
    reference_lift: float | None = None,
) -> ItcmMap:
    """Build the ITCM of recorded arm configurations.

    Args:
        q_arm: (N, 7) arm joint values [rad] in `ARM_JOINTS` order.
        lift: (N,) `torso_lift_joint` values [m] (or one value for all).
        kinematics: the robot the samples were recorded on.
        settings: build settings (defaults: SPEC §3).
        sources: names of the recordings, kept in the map's metadata.
        reference_lift: the map's reference lift L_ref [m] (`meta.lift`, the lift
            of base layer 0); by default the lower median of the kept samples'
            lifts, a lift the robot had. `itcm.lifts.file_lifts` gives it for
            several recordings.

    Returns:
        The map on `settings.map_grid()`: per cell the pose `T_tcp_base` of the kept
        sample's base at the reference lift (the recorded base raised by its lift
        minus L_ref) and its scores; `meta.centre_error` holds the mean |offset| per
        axis [m] of the kept samples from their cell centres, `meta.centre_angle`
        the mean rotational offset [rad], `meta.lift_layers` the base layers of the
        kept samples' lifts.

    Raises:
        InvalidRecording: see `validate_samples`; or no sample in the height band
            (the message gives the band and the observed TCP height range).
    """
    settings = settings or BuildSettings()
    q_arm, lift = validate_samples(q_arm, lift, kinematics, settings)
    n = q_arm.shape[0]
    grid = settings.map_grid()

    T_base_tcp = np.concatenate([kinematics.fk(TCP_FRAME, q_arm[c], lift[c]) for c in _chunks(n)])
    z = T_base_tcp[:, 2, 3]
    half = grid.step / 2
    in_band = np.abs(z - settings.reference_height) <= half
    if not in_band.any():
        raise InvalidRecording(
            f"no sample has its TCP within {settings.reference_height:g} ± {half:g} m; "
            f"the TCP heights of the {n} samples span [{z.min():.4f}, {z.max():.4f}] m"
        )
    q_band, lift_band, T_band = q_arm[in_band], lift[in_band], T_base_tcp[in_band]
    if reference_lift is None:
        reference_lift = float(np.sort(lift_band)[(lift_band.size - 1) // 2])
    T_tcp_base = rigid_inverse(T_band)
    # the base raised by δ = L − L_ref along its own z axis: T_tcp_base · Trans(0, 0, δ)
    T_tcp_base[:, :3, 3] += T_tcp_base[:, :3, 2] * (lift_band - reference_lift)[:, None]

    parts = [_cells(grid, T_tcp_base[c]) for c in _chunks(lift_band.size)]
    cells, dp, angle = (np.concatenate(p) for p in zip(*parts, strict=True))
    kept = select_nearest(Grid.keys(cells), nearness(grid, dp, angle, settings.nearest))
    raw = score_samples(kinematics, q_band[kept], lift_band[kept], T_band[kept, :3, 3], settings)
    score, manip, visib = normalise(raw)

    meta = MapMeta(
        reference_height=settings.reference_height,
        lift=float(reference_lift),
        robot_hash=kinematics.model_hash,
        sources=tuple(str(s) for s in sources),
        n_samples=n,
        n_kept=int(in_band.sum()),
        kind="itcm",
        settings=settings.as_dict(),
        centre_error=tuple(float(e) for e in np.abs(dp[kept]).mean(axis=0)),
        centre_angle=float(angle[kept].mean()),
        lift_layers=tuple(np.unique(np.rint((lift_band - reference_lift) / grid.step))),
    )
    return ItcmMap(
        grid=grid,
        cells=cells[kept],
        score=score,
        manip=manip,
        visib=visib,
        T_tcp_base=T_tcp_base[kept],
        meta=meta,
    )
