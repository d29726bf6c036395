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

from dataclasses import dataclass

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
from skills.primitives.grasping import grasp_height, require_held, return_tool
from skills.primitives.memory import ObjectEstimate
from skills.primitives.motion import converge, follow, transport_to
from skills.primitives.pour_arm import clear_arm_pour
from skills.primitives.pour_pose import (
    end_offset,
    mouth_point,
    pour_direction,
    start_offset,
    tilt_turn,
)

__all__ = [
    "Pour",
    "Rim",
    "Wipe",
    "fit_tilt_dmp",
    "fit_wipe_dmp",
    "pour_demo",
    "pour_path",
    "sweep_demo",
]
#: Fraction of the full tilt by which the mouth has arrived over the cup (before the liquid can flow).
MOUTH_LEAD = 0.5
#: In a free layout the pinch stays this high (m) above the container's rim, plus this much (m) times the
#: sine of the tilt: as the bottle tilts, the gripper's closing axis turns from horizontal towards vertical and
#: its lower finger and base swing down under the pinch by up to the bottle's radius and a finger. With the
#: mouth at its end point by half the tilt the pinch is below the rim there, and the gripper pushed the cup
#: 2-3 cm in every chain pour (the single tasks keep their path). The swing follows the largest tilt reached so
#: far, not the current one: on the way back the arm lags the commanded tilt (the real one is ~10 degrees
#: steeper) while the mouth is still over the cup, and a margin that shrank with the command brought the lower
#: finger onto the rim (a cup knocked over and the bottle pulled out of the grasp, chain seed 24).
RIM_GAP = 0.01
FINGER_SWING = 0.06
#: ... and the bottle's underside keeps :data:`RIM_GAP` over the container's outer rim where it crosses it, for
#: the commanded tilt and this much (rad) either side of it (the arm lags the command): over the wide, low bowl
#: the body, not the finger, is what came down on the rim at 30-50 degrees of tilt (a bowl pushed 12 cm).
TILT_LAG = 0.2
#: ... and comes back upright this many times slower than the demonstration (whose return takes 30 % of the pour,
#: faster than its rise): on the fast return the arm lagged the path by up to 4 cm, towards the container, and the
#: bottle's body pushed the cup 2.8 cm (chain seed 27).
RETURN_SLOWDOWN = 2


@dataclass(frozen=True)
class Rim:
    """A free layout's container as the pour path must clear it.

    Attributes:
        height: the rim's world height (m).
        centre: the container's world xy (m).
        radius: its outer radius (m).
        bottle_radius: the held bottle's outer radius (m).
        bottle_length: the bottle's length (m) from the pinch down to its base.
    """

    height: float
    centre: NDArray
    radius: float
    bottle_radius: float
    bottle_length: float

    def body_floor(self, tilt: float, along: float, mouth_offset: float) -> float:
        """The lowest pinch height (m) at which the bottle, tilted by ``tilt`` (rad) towards the container with
        the pinch ``along`` (m) from its centre on the pour side, has its underside :data:`RIM_GAP` over the
        rim; ``-inf`` where the bottle does not reach over the rim."""
        s_t, c_t = np.sin(tilt), np.cos(tilt)
        if s_t < 1e-6:
            return -np.inf
        # The underside: pinch + radius * (-cos, -sin) + u * (sin, -cos) in the (along, up) plane, u from the
        # mouth's end (-mouth_offset) to the base (bottle_length); where it is over the rim's outer edge:
        u = (self.radius - along + self.bottle_radius * c_t) / s_t
        if u < -mouth_offset:
            return -np.inf
        u = min(u, self.bottle_length)
        return self.height + RIM_GAP + self.bottle_radius * s_t + u * c_t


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

        def path_of(yaw: float, q0: NDArray) -> tuple[NDArray, NDArray]:
            return self.path(ctx, binding.object, pour.cup, pour.mouth_offset, yaw, q0)

        if ctx.memory.free_layout:
            positions, targets = clear_arm_pour(ctx, binding.object, path_of)
        else:
            positions, targets = path_of(pour.yaw, ctx.target_quat.copy())
        start_pos, q0 = ctx.target_pos.copy(), ctx.target_quat.copy()
        follow(ctx, positions[1:], targets[1:], gripper=1.0)
        converge(ctx, start_pos, q0, tolerance=0.005, max_steps=20)
        require_held(ctx, binding.object)

    def path(
        self,
        ctx: ExecutionContext,
        role: str,
        cup: ObjectEstimate,
        mouth_offset: float,
        yaw: float,
        q0: NDArray,
    ) -> tuple[NDArray, NDArray]:
        """The pinch path (positions, quaternions) of pouring ``role`` into ``cup`` at ``yaw`` from the start
        orientation ``q0``."""
        cup_height = get_kind(ctx.env.spec_task.objects[cup.role]).height
        dmp: OrientationDMP = self.dmps["tilt"]
        _, quats, _, _ = dmp.rollout(start=q0, goal=q0, tau=self.params["duration"], dt=ctx.env.control_dt)
        mouth0 = mouth_point(cup, cup_height, start_offset(ctx, role, cup.role), yaw)
        mouth1 = mouth_point(cup, cup_height, end_offset(ctx, cup.role), yaw)
        rim = _rim(ctx, role, cup, cup_height) if ctx.memory.free_layout else None
        positions, targets = pour_path(
            quats, q0, (mouth0, mouth1), mouth_offset, yaw, self.params["angle"], rim
        )
        if rim is not None:
            positions, targets = slow_return(positions, targets, quats, q0, RETURN_SLOWDOWN)
        return positions, targets


def pour_path(
    quats: NDArray,
    q0: NDArray,
    mouth: tuple[NDArray, NDArray],
    mouth_offset: float,
    yaw: float,
    angle: float,
    rim: Rim | None = None,
) -> tuple[NDArray, NDArray]:
    """Pinch positions and quaternions of a pour, one per tilt DMP quaternion ``quats`` (started at ``q0``).

    The mouth goes from ``mouth[0]`` to ``mouth[1]`` by :data:`MOUTH_LEAD` of ``angle`` (rad), the pinch is
    ``mouth_offset`` (m) below it along the bottle. With ``rim`` (a free layout) the pinch keeps
    :data:`RIM_GAP` + :data:`FINGER_SWING` times the sine of the largest tilt so far above the rim, and the
    bottle's underside clear of it (:meth:`Rim.body_floor`, over :data:`TILT_LAG` either side of the tilt).
    """
    side = pour_direction(yaw)[:2]
    positions, targets = np.empty((len(quats), 3)), np.empty((len(quats), 4))
    peak = 0.0  # the largest tilt (rad) commanded so far
    for i, q in enumerate(quats):
        rel = quat_to_rotvec(quat_multiply(q, quat_conjugate(q0)))
        frac = float(minimum_jerk(rel[0] / (MOUTH_LEAD * angle)))
        # The demonstration tilts about world +x (top towards -y); another pour side turns it about z.
        turn = tilt_turn(rel, yaw)
        targets[i] = quat_multiply(turn, q0)
        up = _rotate(turn, np.array([0.0, 0.0, 1.0]))
        positions[i] = mouth[0] + frac * (mouth[1] - mouth[0]) - mouth_offset * up
        if rim is not None:
            tilt = abs(float(rel[0]))
            peak = max(peak, min(tilt, np.pi / 2))
            along = float((positions[i, :2] - rim.centre) @ side)
            body = max(
                rim.body_floor(t, along, mouth_offset) for t in (tilt - TILT_LAG, tilt, tilt + TILT_LAG)
            )
            positions[i, 2] = max(positions[i, 2], rim.height + RIM_GAP + FINGER_SWING * np.sin(peak), body)
    return positions, targets


def slow_return(
    positions: NDArray, quats_out: NDArray, quats: NDArray, q0: NDArray, factor: int
) -> tuple[NDArray, NDArray]:
    """The path with its part after the largest tilt resampled ``factor`` times finer (linear in position,
    normalised linear in the quaternion: neighbouring steps differ by a fraction of a degree)."""
    tilt = np.array([abs(quat_to_rotvec(quat_multiply(q, quat_conjugate(q0)))[0]) for q in quats])
    last = len(tilt) - 1 - int(np.argmax(tilt[::-1] >= tilt.max() - 1e-3 * tilt.max()))  # the hold's end
    u = np.linspace(last, len(positions) - 1, factor * (len(positions) - 1 - last) + 1)
    idx = np.arange(len(positions))
    back_pos = np.column_stack([np.interp(u, idx, positions[:, k]) for k in range(3)])
    lo = np.minimum(np.floor(u).astype(int), len(positions) - 2)
    w = (u - lo)[:, None]
    q_a, q_b = quats_out[lo], quats_out[lo + 1]
    q_b = np.where((np.sum(q_a * q_b, axis=1) < 0)[:, None], -q_b, q_b)
    back_q = (1 - w) * q_a + w * q_b
    back_q /= np.linalg.norm(back_q, axis=1, keepdims=True)
    return np.vstack([positions[:last], back_pos]), np.vstack([quats_out[:last], back_q])


def _rim(ctx: ExecutionContext, bottle_role: str, cup: ObjectEstimate, cup_height: float) -> Rim:
    bottle = get_kind(ctx.env.spec_task.objects[bottle_role])
    return Rim(
        height=float(cup.position[2] + cup_height),
        centre=np.asarray(cup.position[:2], dtype=float),
        radius=get_kind(ctx.env.spec_task.objects[cup.role]).footprint_radius,
        bottle_radius=bottle.footprint_radius,
        bottle_length=grasp_height(bottle),
    )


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
