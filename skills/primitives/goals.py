"""Goal resolvers: where is a role (object, marker, the human hand, the dirt spots), in the world frame?

:class:`CameraGoals` is the perception chain of the paper: look (from the current pose, else from a few
survey poses), servo with the P-law until the object is centred under the wrist camera at the stand-off
distance (or until the arm cannot get closer), then take its deprojected 3-D point (camera -> base -> world)
as the goal. :class:`GroundTruthGoals`
reads the simulator's poses instead (a baseline and a debugging aid). Both return :class:`ObjectEstimate`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from skills.perception import Detection, SegmentationDetector, WristCamera
from skills.primitives.base import ExecutionContext, SkillFailure
from skills.servo import ServoGains, servo_velocity

__all__ = ["HAND_OFFSET", "SURVEY_POSES", "CameraGoals", "GoalResolver", "GroundTruthGoals", "ObjectEstimate"]

#: Pinch-site positions (world, m) the camera looks from when a role is not in view, in order; the tool points
#: down from each. Together they cover the table's reach band.
SURVEY_POSES: tuple[tuple[float, float, float], ...] = (
    (0.45, 0.0, 0.42),
    (0.45, 0.18, 0.42),
    (0.45, -0.18, 0.42),
    (0.36, -0.32, 0.42),
    (0.36, 0.3, 0.42),
    (0.4, -0.36, 0.5),
)
#: From the centroid of the hand's top points (the fingertips) to where it takes an object (world, m).
HAND_OFFSET = np.array([0.0, 0.02, -0.06])
#: Give up servoing after this many control steps.
SERVO_STEPS = 60
#: Servoing fails after this many consecutive frames without the object.
MAX_LOST_FRAMES = 5
#: The servo target stays within this distance of the measured pinch site (m), so it cannot wind up.
MAX_LEAD = 0.03
#: Servoing ends early when the pinch site moved less than STALL_DISTANCE m over STALL_STEPS steps.
STALL_STEPS = 8
STALL_DISTANCE = 0.002


def _anti_windup(target: NDArray, ee: NDArray) -> NDArray:
    lead = target - ee
    dist = float(np.linalg.norm(lead))
    return target if dist <= MAX_LEAD else ee + lead * (MAX_LEAD / dist)


def _stalled(trail: list[NDArray]) -> bool:
    return (
        len(trail) > STALL_STEPS
        and float(np.linalg.norm(trail[-1] - trail[-1 - STALL_STEPS])) < STALL_DISTANCE
    )


@dataclass(frozen=True)
class ObjectEstimate:
    """A role's estimated base-centre position (world frame, m), its long-axis yaw if known, and its source."""

    role: str
    position: NDArray[np.float64]
    yaw: float | None
    source: str


class GoalResolver:
    """Interface: :meth:`locate` one role, :meth:`locate_group` all roles with a prefix (the dirt spots)."""

    source = ""

    def locate(self, ctx: ExecutionContext, role: str) -> ObjectEstimate:  # pragma: no cover - interface
        raise NotImplementedError

    def locate_group(self, ctx: ExecutionContext, prefix: str, count: int) -> list[ObjectEstimate]:
        raise NotImplementedError  # pragma: no cover - interface


class GroundTruthGoals(GoalResolver):
    """Poses straight from the simulator state."""

    source = "ground_truth"

    def locate(self, ctx: ExecutionContext, role: str) -> ObjectEstimate:
        env = ctx.env
        if role == "hand":
            if env.index.hand_grasp_site < 0:
                raise SkillFailure("this scene has no human hand")
            return ObjectEstimate(
                role, env.data.site_xpos[env.index.hand_grasp_site].copy(), None, self.source
            )
        if role not in ctx.obs["objects"]:
            raise SkillFailure(f"unknown role {role!r}")
        pose = ctx.obs["objects"][role]
        yaw = None
        if env.spec_task.objects.get(role) == "box":  # the long axis of the box is its local y axis
            q = pose[3:]
            yaw = (
                float(np.arctan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2)))
                + np.pi / 2
            )
        return ObjectEstimate(role, pose[:3].copy(), yaw, self.source)

    def locate_group(self, ctx: ExecutionContext, prefix: str, count: int) -> list[ObjectEstimate]:
        env = ctx.env
        if prefix != "dirt":
            raise SkillFailure(f"no group {prefix!r}")
        pts = env.data.mocap_pos[env.index.dirt_mocap]
        return [ObjectEstimate(f"dirt{i}", p.copy(), None, self.source) for i, p in enumerate(pts)]


class CameraGoals(GoalResolver):
    """Wrist-camera perception with P-law servoing (see module docstring).

    Args:
        env: the env (its model and scene index give the camera and the detector's roles).
        gains: servo gains and stand-off distance.
        size: rendered image size (width, height).
    """

    source = "camera"

    def __init__(self, env, gains: ServoGains | None = None, size: tuple[int, int] = (128, 128)) -> None:
        self.camera = WristCamera(env.model, "wrist", size)
        self.detector = SegmentationDetector(env.model, env.index)
        self.gains = gains or ServoGains()
        self.last_detection: Detection | None = None

    def _base_pose(self, ctx: ExecutionContext) -> tuple[NDArray, NDArray]:
        body = ctx.env.index.base_body
        return ctx.env.data.xpos[body].copy(), ctx.env.data.xmat[body].reshape(3, 3).copy()

    def _look(self, ctx: ExecutionContext, role: str) -> tuple[Detection | None, object]:
        frame = self.camera.capture(ctx.env.data, self.detector.geom_roles)
        return self.detector.detect(frame, role, self._base_pose(ctx)), frame

    def _to_world(self, ctx: ExecutionContext, point: NDArray) -> NDArray[np.float64]:
        base_pos, base_rot = self._base_pose(ctx)
        return base_rot @ point + base_pos

    def _find(self, ctx: ExecutionContext, role: str) -> Detection:
        """Look from the current pose, then from the survey poses, for a view of ``role`` clear of the image
        border; a view cut off by the border is the fallback (servoing then centres it)."""
        from skills.primitives.motion import transport_to  # noqa: PLC0415 - avoids an import cycle

        det, _ = self._look(ctx, role)
        if det is not None and not det.touches_border:
            return det
        partial = None if det is None else (ctx.target_pos.copy(), det)
        dmp = ctx.memory["survey_dmp"]
        for pose in SURVEY_POSES:
            transport_to(ctx, dmp, np.asarray(pose), ctx.home_quat, speed=0.4, tolerance=0.02)
            det, _ = self._look(ctx, role)
            if det is not None and not det.touches_border:
                return det
            if det is not None and (partial is None or det.n_pixels > partial[1].n_pixels):
                partial = (ctx.target_pos.copy(), det)
        if partial is None:
            raise SkillFailure(f"{role} not detected by the wrist camera from any survey pose")
        transport_to(ctx, dmp, partial[0], ctx.home_quat, speed=0.4, tolerance=0.01)
        return partial[1]

    def locate(self, ctx: ExecutionContext, role: str) -> ObjectEstimate:
        det = self._find(ctx, role)
        dt = ctx.env.control_dt
        velocity, lost = np.zeros(3), 0
        trail: list[NDArray] = []
        for _ in range(SERVO_STEPS):
            seen, frame = self._look(ctx, role)
            if seen is None:  # keep the last command through a few lost frames (e.g. at the image border)
                lost += 1
                if lost > MAX_LOST_FRAMES:
                    raise SkillFailure(f"lost sight of {role} while servoing")
                ctx.act(_anti_windup(ctx.target_pos + velocity * dt, ctx.ee_pos))
                continue
            det, lost = seen, 0
            command = servo_velocity(det, frame, self.gains)
            if command.converged and not det.touches_border:
                break
            trail.append(ctx.ee_pos.copy())
            if _stalled(trail) and not det.touches_border:
                break  # the arm cannot get closer (reach, joint limits): the current view must do
            velocity = command.velocity
            ctx.act(_anti_windup(ctx.target_pos + velocity * dt, ctx.ee_pos))
        else:
            raise SkillFailure(f"servoing on {role} did not converge in {SERVO_STEPS} steps")
        self.last_detection = det
        if role == "hand":
            return ObjectEstimate(
                role, self._to_world(ctx, det.top_centroid) + HAND_OFFSET, None, self.source
            )
        return ObjectEstimate(role, self._to_world(ctx, det.position), det.yaw, self.source)

    def locate_group(self, ctx: ExecutionContext, prefix: str, count: int) -> list[ObjectEstimate]:
        from skills.primitives.motion import transport_to  # noqa: PLC0415

        found: dict[str, NDArray] = {}
        roles = [f"{prefix}{i}" for i in range(count)]
        poses = [None, *ctx.memory.get("group_survey", SURVEY_POSES)]
        for pose in poses:
            if pose is not None:
                transport_to(ctx, ctx.memory["survey_dmp"], np.asarray(pose), None, speed=0.3, tolerance=0.02)
            frame = self.camera.capture(ctx.env.data, self.detector.geom_roles)
            for role in roles:
                if role in found:
                    continue
                det = self.detector.detect(frame, role, self._base_pose(ctx))
                if det is not None and not det.touches_border:
                    found[role] = self._to_world(ctx, det.position)
            if len(found) == count:
                break
        if not found:
            raise SkillFailure(f"no {prefix} detected by the wrist camera")
        return [ObjectEstimate(r, p, None, self.source) for r, p in found.items()]

    def close(self) -> None:
        self.camera.close()
