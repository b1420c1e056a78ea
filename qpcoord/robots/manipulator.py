"""Kinematics of a mobile manipulator from its MJCF file: control points and their Jacobians.

The model (``bullwinkle.xml`` beside this file, or a user file with the same conventions: base
slide x, slide y, hinge yaw, each joint in its own nested body, then the arm joints; control
points as sites ``cp_*`` sized by their radius, ``cp_ee`` the end effector) is loaded by
Pinocchio, which gives, for a configuration ``q = (x, y, yaw, q_arm)``, each control point's
world position ``p_i(q)`` and its Jacobian ``J_i = d p_i / d q`` (``computeFrameJacobian`` in
``LOCAL_WORLD_ALIGNED``: the linear part is the world-frame velocity of the point). MuJoCo loads
the same file (for mink), and the tests check that both agree.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from qpcoord.geometry import Array
from qpcoord.robots.model import BASE_DOF, BULLWINKLE_MJCF, RobotModel

CONTROL_POINT_PREFIX = "cp_"
END_EFFECTOR = "cp_ee"


@dataclass(frozen=True)
class ControlPoint:
    name: str
    radius_m: float


class Manipulator:
    """Control-point kinematics of one MJCF mobile manipulator (Pinocchio)."""

    def __init__(self, path: str | Path = BULLWINKLE_MJCF) -> None:
        self.path = Path(path)
        built = pin.buildModelFromMJCF(str(self.path))
        self.model = built[0] if isinstance(built, tuple) else built
        self.data = self.model.createData()
        mj = mujoco.MjModel.from_xml_path(str(self.path))
        names = [mj.site(i).name for i in range(mj.nsite)]
        self.control_points = tuple(
            ControlPoint(n, float(mj.site_size[i, 0]))
            for i, n in enumerate(names)
            if n.startswith(CONTROL_POINT_PREFIX)
        )
        if END_EFFECTOR not in [c.name for c in self.control_points]:
            raise ValueError(f"{self.path}: no site named {END_EFFECTOR!r}")
        self._frames = [self.model.getFrameId(c.name) for c in self.control_points]
        if self.model.nq != self.model.nv:
            raise ValueError(f"{self.path}: every joint must be a 1-DoF slide or hinge")

    @property
    def joint_names(self) -> list[str]:
        """The joints in configuration order (the universe joint left out)."""
        return list(self.model.names)[1:]

    @property
    def dof(self) -> int:
        return int(self.model.nq)

    @property
    def arm_dof(self) -> int:
        return self.dof - BASE_DOF

    @property
    def lower(self) -> Array:
        return np.asarray(self.model.lowerPositionLimit, dtype=float)

    @property
    def upper(self) -> Array:
        return np.asarray(self.model.upperPositionLimit, dtype=float)

    def index(self, name: str) -> int:
        return [c.name for c in self.control_points].index(name)

    def positions(self, q: Array) -> Array:
        """World positions of the control points: (C, 3)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return np.array([self.data.oMf[f].translation for f in self._frames])

    def levers(self) -> Array:
        r"""Bounds ``l_ik >= |d p_i / d q_k|`` valid in every configuration: (C, n).

        A slide moves the points after it at unit speed; a hinge ``k`` moves point ``i`` at
        ``|omega x (p_i - o_k)| <= |p_i - o_k|``, and the distance from the hinge's origin to the
        point is at most the sum of the offsets between them along the chain (each joint
        placement, the site's placement, and the full travel of any slide in between). Zero
        where the point does not hang from the joint.
        """
        m = self.model
        out = np.zeros((len(self._frames), self.dof))
        slide_travel = np.maximum(np.abs(self.lower), np.abs(self.upper))
        for i, f in enumerate(self._frames):
            frame = m.frames[f]
            reach = float(np.linalg.norm(frame.placement.translation))
            j = int(frame.parentJoint)
            while j > 0:
                idx = m.joints[j].idx_q
                slide = m.joints[j].shortname().startswith("JointModelP")
                out[i, idx] = 1.0 if slide else reach
                reach += float(np.linalg.norm(m.jointPlacements[j].translation))
                if slide:
                    reach += float(slide_travel[idx])
                j = int(m.parents[j])
        return out

    def jacobians(self, q: Array) -> Array:
        """``d p_i / d q`` of every control point: (C, 3, n)."""
        q = np.asarray(q, dtype=float)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        return np.array(
            [pin.getFrameJacobian(self.model, self.data, f, frame)[:3] for f in self._frames]
        )


@cache
def load_manipulator(path: Path) -> Manipulator:
    """A manipulator model, loaded once per file."""
    return Manipulator(path)


def manipulator_for(model: RobotModel) -> Manipulator:
    """The kinematics of a catalog manipulator."""
    if model.mjcf is None:
        raise ValueError(f"model {model.name} has no arm")
    return load_manipulator(model.mjcf)


def bullwinkle() -> Manipulator:
    """The catalog's Bullwinkle."""
    return load_manipulator(BULLWINKLE_MJCF)


@cache
def mjcf_model(path: Path, base: RobotModel) -> RobotModel:
    """A user's manipulator as a :class:`RobotModel`: ``base``'s drive, limits and height, its
    own arm and ``cp_base`` radius. Raises ``KeyError`` with a one-line reason."""
    if not path.is_file():
        raise KeyError(f"no MJCF file {str(path)!r}")
    try:
        arm = load_manipulator(path)
    except (ValueError, RuntimeError) as err:
        raise KeyError(f"{path.name}: {str(err).splitlines()[0]}") from None
    radius = {c.name: c.radius_m for c in arm.control_points}.get("cp_base")
    if radius is None:
        raise KeyError(f"{path.name}: no site named 'cp_base'")
    return replace(
        base,
        name=path.stem,
        radius_m=radius,
        arm_dof=arm.arm_dof,
        mjcf=path,
    )
