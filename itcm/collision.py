"""Self-collision of the TIAGo's arm with its own body, with Pinocchio and coal.

The geometry is the URDF's own collision meshes (Collada, loaded by Pinocchio
through assimp) plus the parallel gripper that the testbed adds at
`arm_tool_link` (the URDF has no hand), as one box of the palm and one of the
closed fingers; their sizes are those of `assets/gripper.xml`. Pairs tested: every
link that the arm moves beyond the elbow (`arm_3_link` … the gripper) against the
base, the torso and the head, and the gripper against the upper arm
(`arm_1_link`, `arm_2_link`); neighbouring links, which touch by construction,
are not paired.

Pinocchio's `computeCollisions` does the forward kinematics, the placements and
the narrow phase in one C++ call per configuration, stopping at the first
colliding pair; the Python loop over configurations costs about 50 µs each, so
the kinematic maps filter by the height band first and test only the survivors.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from itcm.robot import TOOL_FRAME, TiagoKinematics, example_robot_data_dir

MOVING_PREFIXES = ("arm_3", "arm_4", "arm_5", "arm_6", "arm_tool", "wrist_ft", "gripper")
BODY_PREFIXES = ("base_link", "torso", "head")
UPPER_ARM_PREFIXES = ("arm_1", "arm_2")

# Boxes of the gripper in `arm_tool_link` [m]: (name, half sizes, centre); palm and
# the two closed fingers as one block (assets/gripper.xml: palm 0.0225 × 0.045 ×
# 0.025 half sizes at x = 0.0475; fingers to x = 0.15, ±0.014 m thick in z).
GRIPPER_BOXES: tuple[tuple[str, tuple[float, float, float], tuple[float, float, float]], ...] = (
    ("gripper_palm", (0.0225, 0.045, 0.025), (0.0475, 0.0, 0.0)),
    ("gripper_fingers", (0.04, 0.014, 0.014), (0.11, 0.0, 0.0)),
)


class SelfCollision:
    """Tests arm configurations for collisions of the arm with the robot's body.

    Args:
        kinematics: the robot; its reduced Pinocchio model (lift, arm, head) is used.
    """

    def __init__(self, kinematics: TiagoKinematics) -> None:
        self.kinematics = kinematics
        model = kinematics.model
        root = example_robot_data_dir()
        geom = pin.buildGeomFromUrdf(
            model,
            str(kinematics.urdf_path),
            pin.GeometryType.COLLISION,
            package_dirs=[str(root.parent), str(root)],
        )
        tool = model.frames[kinematics.frame_id(TOOL_FRAME)]
        for name, half, centre in GRIPPER_BOXES:
            shape = pin.hppfcl.Box(*(2 * np.asarray(half)))
            placement = tool.placement * pin.SE3(np.eye(3), np.asarray(centre))
            geom.addGeometryObject(
                pin.GeometryObject(name, tool.parentJoint, tool.parentFrame, placement, shape)
            )
        names = [g.name for g in geom.geometryObjects]
        moving = [i for i, n in enumerate(names) if n.startswith(MOVING_PREFIXES)]
        body = [i for i, n in enumerate(names) if n.startswith(BODY_PREFIXES)]
        upper = [i for i, n in enumerate(names) if n.startswith(UPPER_ARM_PREFIXES)]
        gripper = [i for i, n in enumerate(names) if n.startswith("gripper")]
        pairs = {(a, b) for a in moving for b in body} | {(a, b) for a in gripper for b in upper}
        for a, b in sorted(pairs):
            geom.addCollisionPair(pin.CollisionPair(min(a, b), max(a, b)))
        self.geometry = geom
        self.pairs = tuple((names[p.first], names[p.second]) for p in geom.collisionPairs)
        self._model_data = model.createData()
        self._geom_data = geom.createData()

    def collides(
        self,
        q_arm: np.ndarray,
        lift: float | np.ndarray = 0.0,
        head: np.ndarray | None = None,
    ) -> np.ndarray:
        """Whether each configuration puts the arm into the body.

        Args:
            q_arm: (N, 7) arm joint values [rad].
            lift: scalar or (N,) `torso_lift_joint` [m].
            head: (2,) or (N, 2) head joints [rad]; None means 0, 0.

        Returns:
            (N,) bool, True where some tested pair is in contact.
        """
        Q = self.kinematics.configurations(q_arm, lift, head)
        out = np.zeros(Q.shape[0], bool)
        model, data, geom, gdata = (
            self.kinematics.model,
            self._model_data,
            self.geometry,
            self._geom_data,
        )
        for i, q in enumerate(Q):
            out[i] = pin.computeCollisions(model, data, geom, gdata, q, True)
        return out
