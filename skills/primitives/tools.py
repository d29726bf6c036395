"""Pour and wipe: the tool-use skills, and the geometry and demonstrations they are built on.

**Pour.** The held bottle is tilted about the world x axis (perpendicular to the gripper's closing axis, so
the pads' contact lines carry the load) by an orientation DMP learnt from a tilt-hold-return demonstration
that goes just past horizontal (1.65 rad): the liquid particles are frictionless spheres, and a steeper
bottle lets them slide out fast enough to fly over the cup. The pinch position follows from the DMP's
tilt: the mouth is steered from a start point beside the cup (:func:`pour_start`) to a point slightly on
the near side of the cup's centre (the particles leave the mouth moving away from the bottle) as the tilt
grows, reaching it by half the tilt so nothing flows before it is over the cup, while the bottle body
swings up and away from the rim. Which side of the cup it pours from, and so about which horizontal axis it
tilts, is :mod:`skills.primitives.pour_pose`'s choice.

**Wipe.** ``reach`` locates the dirt spots and fits their patch (:mod:`skills.primitives.dirt_patch`);
``wipe`` lowers the head onto the table and runs a Cartesian DMP learnt from a U-shaped sweep (along the
first row, across, back along the second), mapped from its normalised frame onto the fitted patch.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from robosubtask_env.catalog import get_kind
from robosubtask_env.interpolation import minimum_jerk
from skills.dmp import CartesianDMP
from skills.dmp_orientation import (
    OrientationDMP,
    quat_conjugate,
    quat_from_rotvec,
    quat_multiply,
    quat_to_rotvec,
)
from skills.primitives.base import Binding, ExecutionContext, Skill, SkillFailure
from skills.primitives.dirt_patch import HEAD_REACH, patch_to_world
from skills.primitives.grasping import require_held, return_tool
from skills.primitives.motion import converge, follow, transport_to
from skills.primitives.pour_pose import (
    POUR_END_OFFSET,
    mouth_point,
    start_offset,
    tilt_turn,
)

__all__ = [
    "Pour",
    "Wipe",
    "fit_tilt_dmp",
    "fit_wipe_dmp",
    "pour_demo",
    "sweep_demo",
]
#: Fraction of the full tilt by which the mouth has arrived over the cup (before the liquid can flow).
MOUTH_LEAD = 0.5
#: In a free layout the pinch stays this high (m) above the container's rim, plus this much (m) times the
#: sine of the tilt: as the bottle tilts, the gripper's closing axis turns from horizontal towards vertical and
#: its lower finger and base swing down under the pinch by up to the bottle's radius and a finger. With the
#: mouth at its end point by half the tilt the pinch is below the rim there, and the gripper pushed the cup
#: 2-3 cm in every chain pour (the single tasks keep their path).
RIM_GAP = 0.01
FINGER_SWING = 0.06


def pour_demo(angle: float = 1.65, duration: float = 1.0, dt: float = 2e-3) -> tuple[NDArray, NDArray]:
    """Quaternions of a pour demonstration: tilt about world x by ``angle``, hold, tilt back (minimum jerk)."""
    t = dt * np.arange(int(round(duration / dt)) + 1)
    u = t / duration
    rise, back = minimum_jerk(u / 0.4), minimum_jerk((u - 0.7) / 0.3)
    theta = angle * (rise - back)
    return t, quat_from_rotvec(np.outer(theta, [1.0, 0.0, 0.0]))


def fit_tilt_dmp(angle: float = 1.65, n_basis: int = 40) -> OrientationDMP:
    """Orientation DMP of :func:`pour_demo`."""
    t, q = pour_demo(angle)
    return OrientationDMP(n_basis=n_basis).fit(t, q)


def sweep_demo(duration: float = 1.0, dt: float = 2e-3) -> tuple[NDArray, NDArray]:
    """A U-shaped sweep in a normalised patch frame: (-1, -1) -> (1, -1) -> (1, 1) -> (-1, 1), z = 0."""
    corners = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    lengths = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    t = dt * np.arange(int(round(duration / dt)) + 1)
    arc = minimum_jerk(t / duration) * lengths.sum()
    bounds = np.concatenate([[0.0], np.cumsum(lengths)])
    xy = np.empty((len(t), 2))
    for i, s in enumerate(arc):
        k = min(int(np.searchsorted(bounds, s, side="right")) - 1, len(lengths) - 1)
        xy[i] = corners[k] + (corners[k + 1] - corners[k]) * (s - bounds[k]) / lengths[k]
    return t, np.column_stack([xy, np.zeros(len(t))])


def fit_wipe_dmp(n_basis: int = 60) -> CartesianDMP:
    """Cartesian DMP of :func:`sweep_demo`."""
    t, x = sweep_demo()
    return CartesianDMP(n_basis=n_basis).fit(t, x)


class Pour(Skill):
    """Tilt the held bottle over the cup along the tilt DMP, hold, and bring it back upright.

    ``angle`` must be the tilt of the DMP's demonstration (rad): the mouth's progress is measured against it.
    """

    name = "pour"
    behaviour = "pour"
    default_params = {"duration": 7.0, "angle": 1.65, "timeout_s": 14.0}

    def run(self, ctx: ExecutionContext, binding: Binding) -> None:
        pour = ctx.memory.pour
        if pour is None or ctx.memory.held != binding.object:
            raise SkillFailure("pour needs the bottle held at the pour start pose (move to the cup first)")
        require_held(ctx, binding.object)
        cup = pour.cup
        cup_height = get_kind(ctx.env.spec_task.objects[cup.role]).height
        start_pos, q0 = ctx.target_pos.copy(), ctx.target_quat.copy()
        dmp: OrientationDMP = self.dmps["tilt"]
        _, quats, _, _ = dmp.rollout(start=q0, goal=q0, tau=self.params["duration"], dt=ctx.env.control_dt)
        mouth0 = mouth_point(cup, cup_height, start_offset(ctx, binding.object, cup.role), pour.yaw)
        mouth1 = mouth_point(cup, cup_height, POUR_END_OFFSET, pour.yaw)
        positions, targets = np.empty((len(quats), 3)), np.empty((len(quats), 4))
        rim = cup.position[2] + cup_height
        for i, q in enumerate(quats):
            rel = quat_to_rotvec(quat_multiply(q, quat_conjugate(q0)))
            frac = float(minimum_jerk(rel[0] / (MOUTH_LEAD * self.params["angle"])))
            # The demonstration tilts about world +x (top towards -y); another pour side turns it about z.
            turn = tilt_turn(rel, pour.yaw)
            targets[i] = quat_multiply(turn, q0)
            up = _rotate(turn, np.array([0.0, 0.0, 1.0]))
            positions[i] = mouth0 + frac * (mouth1 - mouth0) - pour.mouth_offset * up
            if ctx.memory.free_layout:
                swing = FINGER_SWING * np.sin(min(abs(float(rel[0])), np.pi / 2))
                positions[i, 2] = max(positions[i, 2], rim + RIM_GAP + swing)
        follow(ctx, positions[1:], targets[1:], gripper=1.0)
        converge(ctx, start_pos, q0, tolerance=0.005, max_steps=20)
        require_held(ctx, binding.object)


def _rotate(q: NDArray, v: NDArray) -> NDArray:
    out = np.empty(3)
    mujoco.mju_rotVecQuat(out, v, q)
    return out


class Wipe(Skill):
    """Press the mop head onto the patch and sweep it along the wipe DMP, then lift."""

    name = "wipe"
    behaviour = "wipe"
    default_params = {"press": 0.008, "duration": 4.0, "lift": 0.06, "speed": 0.15, "timeout_s": 14.0}

    def run(self, ctx: ExecutionContext, binding: Binding) -> None:
        patch = ctx.memory.patch
        if patch is None:
            raise SkillFailure("wipe needs the dirt patch located (reach first)")
        head = ctx.memory.head_offset
        z = head - self.params["press"]
        quat = ctx.target_quat.copy()
        dmp: CartesianDMP = self.dmps["sweep"]
        _, local, _, _ = dmp.rollout(
            start=[-1.0, -1.0, 0.0], goal=[-1.0, 1.0, 0.0], tau=self.params["duration"], dt=ctx.env.control_dt
        )
        xy = patch_to_world(patch, local[:, :2], HEAD_REACH)
        path = np.column_stack([xy, np.full(len(xy), z)])
        transport_to(ctx, self.dmps["transport"], path[0], quat, speed=self.params["speed"], tolerance=0.012)
        follow(ctx, path[1:], None)
        up = ctx.target_pos + np.array([0.0, 0.0, self.params["lift"]])
        transport_to(ctx, self.dmps["transport"], up, quat, speed=self.params["speed"], tolerance=0.01)
        if ctx.memory.tool_home is not None and binding.object is not None:  # fetched from the table: back
            return_tool(ctx, binding.object, self.dmps["transport"], 2 * self.params["speed"])
