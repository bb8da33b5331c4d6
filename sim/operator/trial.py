"""One trial of the pick-and-place by a simulated participant, headless.

The experimenter's side: the robot is put at the condition's base pose (on the
loaded model), the head looks between the two markers, the participant's
`HumanOperator` drives through the one `TeleopLoop`, and the outcome is judged on
the simulator's truth: failed when the cup fell, left the robot's reach, or the
operator gave up (stuck) or ran out of time; successful when the operator finished
with the cup upright inside the place circle.

tct (SPEC.md §6): from coupling until the TCP is 0.30 m from the place position
(its last crossing after the cup was first released there), measured per control
period.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from itcm.errors import InvalidSetting
from itcm.taskmap import BasePose
from itcm.transforms import norm
from sim.controller import ControllerSettings
from sim.master import MasterDevice, MasterSettings
from sim.operator.human import HumanOperator, OperatorSettings, SceneKnowledge
from sim.operator.participant import draw_participant
from sim.physics import Physics
from sim.scene import CameraSettings, SceneSettings
from sim.sinks import BagSink, MetricsSink, VideoSink
from sim.slave import Slave
from sim.teleop import CameraFrame, LoopSettings, TeleopLoop
from sim.views import overview_camera, write_png


@dataclass(frozen=True)
class TrialSettings:
    """The experimenter's numbers (a scenario's `[trial]` table).

    Attributes:
        max_seconds: time limit of a trial [s] (our guess: ~5× an expert's time).
        joint_state_hz: `/joint_states` rate of the bag [Hz].
        fallen_tilt_deg: the cup fell when its axis tilts more than this [deg].
        reach: the cup left the robot's reach when pushed to a horizontal distance
            from the base beyond this (or 2 cm beyond where it stood, if that was
            already further) [m] (the TIAGo arm's reach from the torso ≈ 1 m plus
            the lift-free shoulder offset; our figure).
        circle_radius: radius of the place circle [m] (the place marker's, 0.06 m).
        retreat_distance: tct ends at this TCP distance from the place position [m]
            (SPEC.md §6).
        camera: width, height [px] the head camera is rendered at for the operator
            (small: the operator's update rate × its cost sets the real-time factor).
        perception: render the head camera for the operator (off: the operator gets
            no camera and cannot see; only for benchmarking the loop).
        lift: lift [m] for poses that do not give one (the expert's, SPEC.md §6).
        video_fps: frames per simulated second of `--video` [Hz].
    """

    max_seconds: float = 150.0
    joint_state_hz: float = 50.0
    fallen_tilt_deg: float = 45.0
    reach: float = 1.15
    circle_radius: float = 0.06
    retreat_distance: float = 0.30
    camera: tuple[int, int] = (240, 180)
    perception: bool = True
    lift: float = 0.03
    video_fps: int = 15

    def __post_init__(self) -> None:
        if self.max_seconds <= 0 or self.circle_radius <= 0 or self.reach <= 0:
            raise InvalidSetting(f"trial times and distances must be > 0: {self}")


TRIAL_MASTER = MasterSettings(filter=False, slave_origin=(0.60, 0.0, 0.60), scale=15.0)
"""The master of a trial: no recording filter, the pen's centre 0.60 m ahead of the
base and scale 15 (ours: the pen's 7-cm depth then spans 0.075–1.125 m ahead, 0.15–
1.05 m inside the operator's 5-mm margin: from ITCM-low's place marker 0.20 m ahead
and ITCM-high's pre-grasp 0.24 m ahead on the demo map to the expert's cup 0.95 m
ahead with a few cm misjudged; the recording's 13 spans 0.91 m, too little for both;
its width ±1.2 m, its height −0.30–1.50 m)."""


@dataclass(frozen=True)
class TrialScenario:
    """Everything a trial needs besides the pose, participant and seed."""

    scene: SceneSettings = field(default_factory=SceneSettings)
    master: MasterSettings = field(default_factory=lambda: TRIAL_MASTER)
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    operator: OperatorSettings = field(default_factory=OperatorSettings)
    trial: TrialSettings = field(default_factory=TrialSettings)


class SegmentationLoop(TeleopLoop):
    """The `TeleopLoop` whose head-camera frames carry the segmentation only.

    The simulated operator reads segmentation, never colour, and an RGB frame with
    the lamp's shadows costs several times a segmentation frame in software GL;
    `rgb` is an empty (0, 0, 3) array.
    """

    def camera(self) -> CameraFrame:
        return segmentation_frame(self.physics)


def segmentation_frame(physics: Physics) -> CameraFrame:
    """The head camera now, segmentation only (`rgb` empty (0, 0, 3))."""
    return CameraFrame(
        rgb=np.zeros((0, 0, 3), np.uint8),
        segmentation=physics.render_segmentation(),
        fovy=math.radians(physics.settings.camera.fovy_deg),
        T_base_cam=physics.in_base(physics.camera_pose()),
    )


def scene_knowledge(model: mujoco.MjModel) -> SceneKnowledge:
    """Geom ids of the visible geoms of the gripper's palm, cup, place marker and table
    top, and of the robot (every geom not of the room, table or cup)."""

    def ids(*names: str) -> tuple[int, ...]:
        return tuple(int(model.geom(n).id) for n in names)

    return SceneKnowledge(
        gripper=ids("gripper_palm_visual"),
        cup=ids("cup_visual"),
        place_marker=ids("room_place_marker"),
        table=ids("table_top_visual", "room_pick_marker", "room_place_marker"),
        robot=tuple(
            i
            for i in range(model.ngeom)
            if not model.geom(i).name.startswith(("room_", "table_", "cup_"))
        ),
    )


class _Judge:
    """A sink that watches the trial for the experimenter (truth): tct's end, the
    cup's fall or its leaving the reach."""

    def __init__(self, settings: TrialSettings, place_base: np.ndarray, cup_start: float) -> None:
        self.s, self.place, self.cup_start = settings, place_base, cup_start
        self.released = False
        self.tct_end: float | None = None
        self.failure: str | None = None

    def period(self, loop: TeleopLoop) -> None:
        truth = loop.truth()
        cup = truth.T_base_cup
        # every control period: float arithmetic, the same values as np.clip and norm
        if math.degrees(math.acos(min(max(cup[2, 2], -1.0), 1.0))) > self.s.fallen_tilt_deg:
            self.failure = "cup fell"
        elif norm(cup[:2, 3]) > max(self.s.reach, self.cup_start + 0.02):
            self.failure = "cup out of reach"  # pushed beyond the reach (or further out)
        d = norm(truth.T_base_tcp[:3, 3] - self.place)
        if d < self.s.retreat_distance:
            self.tct_end = None  # the last retreat counts (a correction comes back)
        elif self.released and self.tct_end is None:
            self.tct_end = loop.time

    def close(self) -> None:
        return None


def verdict(
    settings: TrialSettings,
    failure: str | None,
    upright: bool,
    distance: float,
    tct_end: float | None,
    coupled: float | None,
) -> tuple[str | None, float | None]:
    """The trial's failure (None: success) and tct [s], as the experimenter judges it.

    Args:
        failure: what already ended the trial (stuck, time limit, cup fell), or None;
        upright: the cup stands at the end; distance: its centre from the place
            circle's centre [m]; tct_end: when the TCP last got `retreat_distance`
            from the place position after the release [s] (None: it never did);
            coupled: when the operator coupled [s].

    A trial whose TCP never retreated to `retreat_distance` has no tct: the task
    (SPEC.md §6: tct ends there) is not done, so it is a failure.
    """
    if failure is None and not (upright and distance <= settings.circle_radius):
        failure = "cup outside the place circle"
    if failure is None and (tct_end is None or coupled is None):
        failure = f"no retreat to {settings.retreat_distance:.2f} m from the place"
    return failure, (tct_end - coupled if failure is None else None)


def resolve_pose(pose: BasePose, scenario: TrialScenario) -> SceneSettings:
    """The scene with the base at `pose` (in the world = task frame) and its lift."""
    s = scenario.trial
    cam = CameraSettings(scenario.scene.camera.fovy_deg, s.camera[0], s.camera[1])
    return dataclasses.replace(
        scenario.scene, base_pose=(pose.x, pose.y, pose.yaw), lift=pose.lift, camera=cam
    )


def run_trial(
    scenario: TrialScenario,
    pose: BasePose,
    participant: int = 0,
    repetition: int = 1,
    seed: int = 0,
    bag: Path | None = None,
    video: Path | None = None,
    overview: Path | None = None,
    watchers: Sequence[Any] = (),
    physics: Physics | None = None,
) -> dict[str, Any]:
    """Run one trial from base pose `pose` (world = task frame, with its lift).

    Args:
        participant: k of the participant drawn from `scenario.operator.participants`
            with `seed`; repetition: n ≥ 1 (practice).
        bag: write the ROS 2 bag there (with the truth topics); video: the head
            camera as MP4 there; overview: a PNG of the scene at the trial's end.
        watchers: further sinks (`sim.teleop.Sink`) that see every control period
            (diagnosis: `loop.operator` is the `HumanOperator`).
        physics: a loaded scene to run in (reset to `pose` here, left open), built
            from `resolve_pose` of this scenario with any pose: a trial's bytes are
            those of a fresh scene's; default a new scene, closed at the end.

    Returns:
        The trial's record (JSON-ready): success, failure, tct [s], the cup's final
        distance to the place circle's centre [m], phase times [s], the operator's
        counts (with the master's indexing, `clutches` too), the pose and the simulated
        time [s] (no wall time: the same seed gives the same record).
    """
    scene = resolve_pose(pose, scenario)
    own = physics is None
    if physics is None:
        physics = Physics(scene)
    else:
        physics.reset(scene.base_pose, scene.lift)
        if physics.settings != scene:
            raise InvalidSetting(f"the loaded scene is not this trial's: {physics.settings}")
    s = scenario.scene
    table_z = s.table.height
    mid = np.array(
        [(s.pick_xy[0] + s.place_xy[0]) / 2, (s.pick_xy[1] + s.place_xy[1]) / 2, table_z]
    )
    physics.look_at(mid)
    place_world = np.array([*s.place_xy, table_z + s.cup.height * 0.45, 1.0])
    place_base = np.linalg.solve(physics.base_pose(), place_world)[:3]
    slave = Slave(physics, scenario.controller)
    who = draw_participant(scenario.operator.participants, participant, seed)
    operator = HumanOperator(
        scenario.operator,
        who,
        repetition,
        scenario.master,
        scene_knowledge(physics.model),
        (seed, participant, repetition),
    )
    cup_start = float(np.linalg.norm(physics.in_base(physics.cup_pose())[:2, 3]))
    judge = _Judge(scenario.trial, place_base, cup_start)
    metrics = MetricsSink()
    sinks: list[Any] = [judge, metrics, *watchers]
    if bag is not None:
        sinks.append(BagSink(bag, scenario.trial.joint_state_hz, truth=True))
    if video is not None:
        sinks.append(VideoSink(video, scenario.trial.video_fps))
    loop_settings = LoopSettings(perception=scenario.trial.perception)
    failure = None
    with SegmentationLoop(
        operator, MasterDevice(scenario.master), slave, sinks, loop_settings
    ) as loop:
        while not operator.finished:
            if loop.time >= scenario.trial.max_seconds:
                failure = f"time limit {scenario.trial.max_seconds:.0f} s"
                break
            loop.update()
            judge.released = judge.released or "release" in operator.outcome.phase_times
            if judge.failure is not None:
                failure = judge.failure
                break
        sim_seconds = loop.time
        cup = physics.in_base(physics.cup_pose())
        cup_world = physics.cup_pose()[:2, 3]
        if overview is not None:
            write_png(overview, physics.render(overview_camera(physics), 960, 720))
    if own:
        physics.close()
    out = operator.outcome
    failure = failure or out.gave_up
    place_xy = np.asarray(s.place_xy)
    distance = float(np.linalg.norm(cup_world - place_xy))
    upright = math.degrees(math.acos(np.clip(cup[2, 2], -1, 1))) <= scenario.trial.fallen_tilt_deg
    failure, tct = verdict(
        scenario.trial, failure, upright, distance, judge.tct_end, out.phase_times.get("watch")
    )
    record = {
        "success": failure is None,
        "failure": failure,
        "tct_s": tct,
        "cup_distance_m": distance,
        "phase_times_s": out.phase_times,
        "events": [[t, p] for t, p in out.events],
        "corrections": out.corrections,
        "missed_grasps": out.missed,
        "pushes_felt": out.pushes,
        "edge_hits": out.edge_hits,
        "submovements": out.submovements,
        "thinking_s": out.thinking,
        "participant": dataclasses.asdict(who),
        "repetition": repetition,
        "seed": seed,
        "pose_world": {k: (v if math.isfinite(v) else None) for k, v in pose.as_dict().items()},
        "metrics": metrics.summary(),
        "sim_seconds": sim_seconds,
    }
    if scenario.master.indexing:  # (without, the record stays as it was before indexing)
        record["clutches"] = out.clutches
    return record
