"""The settings of the map generation: a scenario's `[build]` table (SPEC §3)."""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any, Literal

from itcm.errors import InvalidSetting
from itcm.grid import Grid

NearestRule = Literal["closeness", "distance_product"]


@dataclass(frozen=True)
class BuildSettings:
    """Settings of the map generation; a scenario's `[build]` table.

    Attributes:
        reference_height: task height [m] of the TCP in `base_footprint`.
        grid: cell sizes (`step` [m], `rot_step` [rad]). Its `z_origin` is set by
            the builder to −reference_height, so that the base's z in the TCP frame
            of a TCP at the reference height is the centre of layer 0; leave it 0.
        penalty_k: gain k of Tsai's joint-limit penalty.
        fov_horizontal_deg, fov_vertical_deg: full field of view [deg] of the head
            camera (the Xtion: 58 × 45).
        goal_yaw_deg, goal_pitch_deg: camera→TCP direction [deg] that scores the
            best visibility (geometric; pitch < 0 below the horizontal).
        check_limits: refuse samples outside the joint limits.
        limit_tolerance: how far [rad, or m for the lift] a sample may lie beyond a
            limit before it is refused: the servos overshoot a limit the controller
            keeps its margin from (measured: up to 6.6 mrad, 17 of 159,849 samples past
            1 mrad, in the thesis-length level sweep); such samples score 0 (Tsai).
        nearest: which sample a cell keeps (`itcm.selection`): "closeness", the
            highest product of closenesses (ours, the default), or
            "distance_product", the thesis' literal "lowest product of normalised
            distances".
        lift_tolerance: how far [m] a recording's lift may stray from its median
            (5th–95th percentile) and still be one lift, and how close to a whole
            number of grid steps apart two recordings' lifts must be to keep their
            cells apart (`itcm.lifts`); the testbed's servo held 0.028–0.031 m for
            a commanded 0.03 m (issue 8).
    """

    reference_height: float = 0.41
    grid: Grid = field(default_factory=Grid)
    penalty_k: float = 1e6
    fov_horizontal_deg: float = 58.0
    fov_vertical_deg: float = 45.0
    goal_yaw_deg: float = 0.0
    goal_pitch_deg: float = -45.0
    check_limits: bool = True
    limit_tolerance: float = 0.01
    nearest: NearestRule = "closeness"
    lift_tolerance: float = 0.005

    def __post_init__(self) -> None:
        if not math.isfinite(self.reference_height):
            raise InvalidSetting(
                f"build.reference_height must be finite, got {self.reference_height}"
            )
        if self.grid.z_origin not in (0.0, -self.reference_height):
            raise InvalidSetting(
                f"build.grid.z_origin is set by the builder to −reference_height "
                f"({-self.reference_height} m); got {self.grid.z_origin}"
            )
        if not (self.penalty_k > 0 and math.isfinite(self.penalty_k)):
            raise InvalidSetting(f"build.penalty_k must be > 0, got {self.penalty_k}")
        for name in ("fov_horizontal_deg", "fov_vertical_deg"):
            value = getattr(self, name)
            if not 0 < value < 360:
                raise InvalidSetting(f"build.{name} must be in (0, 360) deg, got {value}")
        for name in ("limit_tolerance", "lift_tolerance"):
            value = getattr(self, name)
            if not (value >= 0 and math.isfinite(value)):
                raise InvalidSetting(f"build.{name} must be ≥ 0, got {value}")
        if self.nearest not in ("closeness", "distance_product"):
            raise InvalidSetting(
                f"build.nearest must be 'closeness' or 'distance_product', got {self.nearest!r}"
            )

    def map_grid(self) -> Grid:
        """The grid of the map: `grid` with layer 0 at z = −reference_height."""
        return dataclasses.replace(self.grid, z_origin=-self.reference_height)

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-safe dict of the settings (the form a map file stores)."""
        return json.loads(json.dumps(dataclasses.asdict(self)))
