"""The lifts of recordings, and how a map keeps them apart.

With a level TCP, raising the lift by δ moves the arm and the TCP straight up by δ,
as raising the base by δ would. So a sample recorded at lift L is the sample of a
base at the map's reference lift L_ref raised by δ = L − L_ref, and the builder
files it there (`itcm.builder`): its base cell lies δ higher in the TCP frame, in
layer δ/step, and the merge turns that layer back into the lift L (`itcm.merge`).
Recordings at lifts a whole number of grid steps apart land in different layers and
their cells stay apart; lifts closer than that would share a layer and be merged
into a lift none of them had, so they are refused.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidRecording


@dataclass(frozen=True)
class FileLift:
    """The lift of one recording file.

    Attributes:
        source: the file.
        samples: its number of samples.
        median, low, high: median and 5th / 95th percentile of its lift [m].
        layer: its base layer in the map, (median − reference lift) / step.
    """

    source: str
    samples: int
    median: float
    low: float
    high: float
    layer: int

    def line(self) -> str:
        """One line for a person."""
        return (
            f"{self.source}: {self.samples} samples at lift {self.median:.3f} m "
            f"({self.low:.3f} … {self.high:.3f} m), layer {self.layer:+d}"
        )


def file_lifts(
    lifts: Sequence[np.ndarray], sources: Sequence[str], step: float, tolerance: float
) -> tuple[float, list[FileLift]]:
    """The reference lift [m] and the lift of each file, checked.

    Args:
        lifts: per file the (N_i,) `torso_lift_joint` samples [m].
        sources: the files' names, one per entry of `lifts`.
        step: the map's grid step [m].
        tolerance: how far [m] a file's 5th and 95th percentile may lie from its
            median, and its median from a whole number of steps off the reference.

    Returns:
        The reference lift, the lowest file median (a lift the robot had), and the
        files' `FileLift`s in the order given.

    Raises:
        InvalidRecording: a file whose lift was not held (naming it and its range),
            or two files whose lifts are neither equal nor a whole number of steps
            apart (naming both and their lifts).
    """
    if len(lifts) != len(sources) or not lifts:
        raise InvalidRecording(f"{len(lifts)} lift arrays for {len(sources)} files")
    stats = []
    for lift, source in zip(lifts, sources, strict=True):
        lift = np.asarray(lift, float)
        low, median, high = np.percentile(lift, [5, 50, 95])
        if median - low > tolerance or high - median > tolerance:
            raise InvalidRecording(
                f"{source}: the lift was not held: its 5th–95th percentile spans "
                f"{low:.4f} … {high:.4f} m around {median:.4f} m (tolerance ± {tolerance:g} m, "
                "[build] lift_tolerance); a map keeps lifts apart only per recording"
            )
        stats.append((source, lift.size, float(median), float(low), float(high)))
    first = int(np.argmin([s[2] for s in stats]))
    ref = stats[first][2]
    out = []
    for source, n, median, low, high in stats:
        layers = (median - ref) / step
        layer = round(layers)
        if abs(layers - layer) * step > tolerance:
            raise InvalidRecording(
                f"{source} at lift {median:.4f} m and {stats[first][0]} at lift {ref:.4f} m "
                f"differ by {median - ref:.4f} m, not a whole number of grid steps "
                f"({step:g} m, tolerance {tolerance:g} m): their cells would share a layer "
                "and give lifts neither had; record at lifts a grid step apart"
            )
        out.append(FileLift(source, int(n), median, low, high, layer))
    return ref, out
