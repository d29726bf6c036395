"""Goal resolvers: where is a role (object, marker, the human hand, the dirt spots), in the world frame?

:class:`CameraGoals` is the perception chain of the paper: look (from the current pose, else from a few
survey poses), servo with the P-law until the object is centred under the wrist camera at the stand-off
distance (or until the arm cannot get closer), then take its deprojected 3-D point (camera -> base -> world)
as the goal. Its default ``camera`` mode sees what a robot sees (RGB, sensor-model depth, the camera pose from
the joint angles; :class:`~skills.pixel_detector.ColourDepthDetector`); its ``oracle`` mode reads exact
depth, the segmentation buffer and the simulator's camera and base poses (ablations, auto-labelling).
:class:`~skills.primitives.truth_goals.GroundTruthGoals` reads the simulator's object poses instead (a baseline
and a debugging aid). All return :class:`ObjectEstimate`.

Roles are a task's roles (``object``, ``place``, ``hand``, ``dirt`` ...) or, in a scene naming instances (the
chain scene), its instance names: an object (``teal_bottle``), a coaster (``pink_coaster``), a dirt patch
(``dirt_left``) or ``hand``. The camera finds an instance by its catalogue colour (:mod:`skills.detector_classes`)
and a patch's spots by the side of the table its placement region lies on; two candidates of one colour where the
scene has one such instance raise :class:`AmbiguousGoal` instead of one being picked.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robosubtask_env.catalog import get_kind
from skills.camera_pose import WristCameraPose
from skills.dmp import CartesianDMP
from skills.perception import Detection, Frame, SegmentationDetector, WristCamera
from skills.pixel_detector import AmbiguousDetection, ColourDepthDetector
from skills.primitives.base import ExecutionContext, GoalResolver, SkillFailure
from skills.primitives.memory import ObjectEstimate
from skills.primitives.motion import transport_to
from skills.primitives.truth_goals import patch_spots
from skills.reachability import reachable
from skills.servo import ServoGains, servo_velocity

__all__ = ["EDGE_POSES", "HAND_OFFSET", "SURVEY_POSES", "AmbiguousGoal", "CameraGoals", "survey_order"]

#: Pinch-site positions (world, m) the camera looks from when a role is not in view, in order; the tool points
#: down from each. Together they cover the table's reach band.
SURVEY_POSES: tuple[tuple[float, float, float], ...] = (
    (0.45, 0.0, 0.42),
    (0.45, 0.18, 0.42),
    (0.45, -0.18, 0.42),
    (0.36, -0.32, 0.42),
    (0.36, 0.3, 0.42),
    (0.4, -0.36, 0.48),  # the highest view of the hand-over zone the arm reaches with the tool down
)
#: In a free layout, views of the table's lateral edge (world, m), looked from only when no survey pose saw the
#: role (or no spot of a patch, in the table-wide survey) at all: an instance may stand out to |y| 0.5 m, and the
#: survey views end at y ~0.47 m on the left (chain execution layout 2631409861: the syrup at (0.40, 0.50) was
#: "not detected from any survey pose"; rollout seed 1031: dirt_left centred at (0.33, 0.45)). The right edge is
#: in the hand-over zone's view (the last survey pose).
EDGE_POSES: tuple[tuple[float, float, float], ...] = ((0.4, 0.44, 0.42),)
#: From the centroid of the hand's top points (the fingertips) to where it takes an object (world, m).
HAND_OFFSET = np.array([0.0, 0.02, -0.06])
#: Dirt detections within this distance of an earlier one are the same spot (m); a spot is 24 mm wide.
SAME_SPOT = 0.015
#: Dirt spots farther than the task's patch radius plus this from the spots' median are not in the patch (m).
PATCH_MARGIN = 0.03
#: Views from above the middle of a free layout's spots found so far (at most), at this pinch height (m): the
#: survey views' height, from which a whole patch fits in the image.
CENTRE_VIEWS = 2
CENTRE_VIEW_HEIGHT = 0.42
#: Pinch heights (m) of a free layout's look down on a spot, the highest the arm reaches there taken (the survey's
#: first: from 0.42 m the image covers some 20 cm around it).
LOOK_DOWN_HEIGHTS = (0.42, 0.38, 0.34, 0.30)
#: ... then, while fewer than the patch's spots are found, from beside that middle (offsets, m): the mop hangs
#: under the camera, and from above the patch its head hid 5 of the 8 spots (chain seed 24, half the patch wiped).
SIDE_VIEWS = ((-0.1, 0.0), (0.0, 0.1), (0.0, -0.1), (0.1, 0.0))
#: Give up servoing after this many control steps.
SERVO_STEPS = 60
#: Servoing fails after this many consecutive frames without the object.
MAX_LOST_FRAMES = 5
#: The servo target stays within this distance of the measured pinch site (m), so it cannot wind up.
MAX_LEAD = 0.03
#: Servoing ends early when the pinch site moved less than STALL_DISTANCE m over STALL_STEPS steps.
STALL_STEPS = 8
STALL_DISTANCE = 0.002


class AmbiguousGoal(SkillFailure):
    """The camera saw more whole candidates of a role's colour than the scene has instances of it in one view (of
    the search or of the servoing on it): the role is not located. ``candidates``: their world positions."""

    def __init__(self, message: str, candidates: list[NDArray]) -> None:
        super().__init__(message)
        self.candidates = candidates


def _within_patch(found: dict[str, NDArray], radius: float | None) -> dict[str, NDArray]:
    """The spots within the task's patch radius (plus PATCH_MARGIN) of their median: a stain elsewhere on the
    table is not part of the patch."""
    if radius is None or not found:
        return found
    centre = np.median(np.array(list(found.values()))[:, :2], axis=0)
    return {r: p for r, p in found.items() if np.linalg.norm(p[:2] - centre) <= radius + PATCH_MARGIN}


def _survey_dmp(ctx: ExecutionContext) -> CartesianDMP:
    """The transport DMP of the survey moves, which whoever runs the skills sets (the executor: reach's)."""
    if ctx.memory.survey_dmp is None:
        raise ValueError(
            "camera perception needs ctx.memory.survey_dmp (the transport DMP of its survey moves)"
        )
    return ctx.memory.survey_dmp


def survey_order(ctx: ExecutionContext, poses) -> list:
    """The survey poses in their order, or, in a free layout (the chain scene, whose instances stand anywhere),
    each next the nearest one to the last: the survey then costs short moves, not crossings of the table."""
    if not ctx.memory.free_layout:
        return list(poses)
    left, here, order = [np.asarray(p) for p in poses], ctx.target_pos.copy(), []
    while left:
        k = int(np.argmin([np.linalg.norm(p - here) for p in left]))
        here = left.pop(k)
        order.append(here)
    return order


def _anti_windup(target: NDArray, ee: NDArray) -> NDArray:
    lead = target - ee
    dist = float(np.linalg.norm(lead))
    return target if dist <= MAX_LEAD else ee + lead * (MAX_LEAD / dist)


def _stalled(trail: list[NDArray]) -> bool:
    return (
        len(trail) > STALL_STEPS
        and float(np.linalg.norm(trail[-1] - trail[-1 - STALL_STEPS])) < STALL_DISTANCE
    )


class CameraGoals(GoalResolver):
    """Wrist-camera perception with P-law servoing (see module docstring).

    Args:
        env: the env, already reset (its task gives the detector's classes; in ``oracle`` mode its model and
            scene index give the segmentation roles). The sensor noise is seeded from ``env.np_random``.
        gains: servo gains and stand-off distance.
        size: rendered image size (width, height).
        perception: ``camera`` (pixels only, the default) or ``oracle`` (exact simulator perception).
        depth_noise: apply the depth-sensor model in ``camera`` mode.
    """

    MODES = ("camera", "oracle")

    def __init__(
        self,
        env,
        gains: ServoGains | None = None,
        size: tuple[int, int] = (128, 128),
        perception: str = "camera",
        depth_noise: bool = True,
    ) -> None:
        if perception not in self.MODES:
            raise ValueError(f"unknown camera perception {perception!r}; expected one of {self.MODES}")
        self.source = perception
        self.camera = WristCamera(env.model, "wrist", size)
        if perception == "oracle":
            self.detector = SegmentationDetector(env.model, env.index)
        else:
            self.detector = ColourDepthDetector(env.spec_task)
            self.kinematics = WristCameraPose(env.model)
            self.rng = np.random.default_rng(int(env.np_random.integers(2**63))) if depth_noise else None
        self.gains = gains or ServoGains()
        self.last_detection: Detection | None = None

    def _base_pose(self, ctx: ExecutionContext) -> tuple[NDArray, NDArray]:
        if self.source == "camera":  # the base's fixed mount (calibration)
            return self.kinematics.base_pos, self.kinematics.base_rot
        body = ctx.env.index.base_body
        return ctx.env.data.xpos[body].copy(), ctx.env.data.xmat[body].reshape(3, 3).copy()

    def capture(self, ctx: ExecutionContext) -> Frame:
        """One wrist frame: the robot's (RGB, sensor depth, pose from the measured joint angles) or the oracle's."""
        if self.source == "oracle":
            return self.camera.capture(ctx.env.data, self.detector.geom_roles)
        pose = self.kinematics.in_world(ctx.obs["robot"]["qpos"])
        return self.camera.capture_rgbd(ctx.env.data, pose, self.rng)

    def _look(self, ctx: ExecutionContext, role: str) -> tuple[Detection | None, Frame]:
        frame = self.capture(ctx)
        try:
            return self.detector.detect(frame, role, self._base_pose(ctx)), frame
        except AmbiguousDetection as err:
            raise AmbiguousGoal(str(err), [self._to_world(ctx, d.position) for d in err.candidates]) from err

    def _to_world(self, ctx: ExecutionContext, point: NDArray) -> NDArray[np.float64]:
        base_pos, base_rot = self._base_pose(ctx)
        return base_rot @ point + base_pos

    def _find(self, ctx: ExecutionContext, role: str) -> Detection:
        """Look from the current pose, then from the survey poses (in a free layout, then from EDGE_POSES if
        none saw it at all), for a view of ``role`` clear of the image border; a view cut off by the border is
        the fallback (servoing then centres it)."""
        det, _ = self._look(ctx, role)
        if det is not None and not det.touches_border:
            return det
        partial = None if det is None else (ctx.target_pos.copy(), det)
        dmp = _survey_dmp(ctx)
        tours = [survey_order(ctx, SURVEY_POSES), *([EDGE_POSES] if ctx.memory.free_layout else [])]
        for k, tour in enumerate(tours):
            if k > 0 and partial is not None:
                break
            for pose in tour:
                transport_to(ctx, dmp, np.asarray(pose), ctx.ready_quat, speed=0.4, tolerance=0.02)
                det, _ = self._look(ctx, role)
                if det is not None and not det.touches_border:
                    return det
                if det is not None and (partial is None or det.n_pixels > partial[1].n_pixels):
                    partial = (ctx.target_pos.copy(), det)
        if partial is None:
            raise SkillFailure(f"{role} not detected by the wrist camera from any survey pose")
        transport_to(ctx, dmp, partial[0], ctx.ready_quat, speed=0.4, tolerance=0.01)
        return partial[1]

    def locate(self, ctx: ExecutionContext, role: str) -> ObjectEstimate:
        """Find ``role`` (a task role or an instance name), servo on it and deproject it; a dirt patch is the
        mean of its spots (:meth:`locate_group`).

        Raises:
            AmbiguousGoal: (camera, a scene naming instances) two candidates of the role's colour.
            SkillFailure: not found from any survey pose, lost while servoing, or servoing did not converge.
        """
        if role in ctx.env.spec_task.dirt_patches:
            spots = self.locate_group(ctx, role, 0)
            centre = np.mean([s.position for s in spots], axis=0)
            return ObjectEstimate(role, centre, None, self.source)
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
        if ctx.memory.free_layout:
            self._note_neighbours(ctx, role, frame)
        if role == "hand":
            return ObjectEstimate(
                role, self._to_world(ctx, det.top_centroid) + HAND_OFFSET, None, self.source
            )
        return ObjectEstimate(role, self._to_world(ctx, det.position), det.yaw, self.source)

    def _note_neighbours(self, ctx: ExecutionContext, role: str, frame: Frame) -> None:
        """Record in ``ctx.memory.neighbours`` the other objects seen in ``frame`` (the view centred on
        ``role``): a cut-off or ambiguous view of one is still where something stands. One seen within the
        footprint of a located container (or of ``role``, one) is its contents: chain seed 1's bowl of poured
        liquid, seen beside a coaster, was read as the mop, and no pour yaw beside the bowl was clear of it.
        A sighting replaces one seen nearer the view's middle only from as near (``memory.neighbour_range``):
        seed 13's mop, seen 17 cm off a later view's middle, was put 5 cm from where it stood (3.5 cm before)."""
        located = {e.role: e.position for e in ctx.memory.estimates.values()}
        located[role] = self._to_world(ctx, self.last_detection.position)
        others = [o for o in ctx.env.spec_task.objects if o != role and o != ctx.memory.held]
        for name, (other, position) in self.sightings(ctx, frame, others, located).items():
            distance = float(np.linalg.norm(position[:2] - ctx.ee_pos[:2]))
            if distance <= ctx.memory.neighbour_range.get(name, np.inf):
                ctx.memory.neighbours[name] = ObjectEstimate(other, position, None, self.source)
                ctx.memory.neighbour_range[name] = distance

    def sightings(
        self, ctx: ExecutionContext, frame: Frame, roles: list[str], located: dict[str, NDArray]
    ) -> dict[str, tuple[str, NDArray]]:
        """Where ``frame`` shows each of ``roles`` (world positions; a second candidate of one colour is
        ``role#1``), leaving out what lies within the footprint of a ``located`` container (its contents).
        Returns ``{name: (role, position)}``."""
        objects = ctx.env.spec_task.objects
        containers = [
            (p[:2], get_kind(objects[r]).footprint_radius)
            for r, p in located.items()
            if r in objects and get_kind(objects[r]).container is not None
        ]
        found: dict[str, tuple[str, NDArray]] = {}
        for other in roles:
            try:
                seen = [self.detector.detect(frame, other, self._base_pose(ctx))]
            except AmbiguousDetection as err:
                seen = list(err.candidates)
            where = [self._to_world(ctx, d.position) for d in seen if d is not None]
            where = [p for p in where if all(np.linalg.norm(p[:2] - c) >= r for c, r in containers)]
            for k, position in enumerate(where):
                found[other if k == 0 else f"{other}#{k}"] = (other, position)
        return found

    def obstacles(self, ctx: ExecutionContext) -> list[ObjectEstimate]:
        """The objects located so far and, in a free layout, the others seen beside them (not re-located
        since: a neighbour located later counts once, as located)."""
        located = ctx.memory.estimates
        return [*located.values(), *(e for e in ctx.memory.neighbours.values() if e.role not in located)]

    def locate_group(self, ctx: ExecutionContext, prefix: str, count: int) -> list[ObjectEstimate]:
        """All ``prefix`` roles (the dirt spots) over several views. The oracle stops once it has ``count`` (for
        a patch instance such as ``dirt_left``: its own spot count, ``count`` ignored); the camera mode does not
        know the count: it stops after a view that has every spot it sees clear of the image border and adds none
        to those found before (``count`` is ignored). In a scene of several patches a spot seen by the camera
        belongs to ``prefix`` only if it lies on that patch's side (its placement region grown by its radius)."""
        found: dict[str, NDArray] = {}
        own = patch_spots(ctx.env.spec_task, prefix)
        if own is not None and len(ctx.env.spec_task.dirt_patches) > 1:
            count = own[1]
        survey = ctx.memory.group_survey
        poses = [None, *(SURVEY_POSES if survey is None else survey)]
        for pose in poses:
            if pose is not None:
                transport_to(ctx, _survey_dmp(ctx), np.asarray(pose), None, speed=0.3, tolerance=0.02)
            dets, new = self._view_group(ctx, prefix, count, found)
            if len(found) == count if self.source == "oracle" else self._group_complete(dets, new, pose):
                break
        table_wide = survey is None or survey == SURVEY_POSES
        for pose in EDGE_POSES if ctx.memory.free_layout and table_wide and not found else ():
            transport_to(ctx, _survey_dmp(ctx), np.asarray(pose), None, speed=0.3, tolerance=0.02)
            self._view_group(ctx, prefix, count, found)
        if self.source == "camera" and ctx.memory.free_layout:
            self._centre_on_group(ctx, prefix, count, found)
        if self.source == "camera":
            found = _within_patch(found, ctx.env.spec_task.markers.get(prefix))
        if not found:
            raise SkillFailure(f"no {prefix} detected by the wrist camera")
        return [ObjectEstimate(r, p, None, self.source) for r, p in found.items()]

    def _view_group(
        self, ctx: ExecutionContext, prefix: str, count: int, found: dict[str, NDArray]
    ) -> tuple[list[Detection], int]:
        """Add the ``prefix`` spots of the current view clear of the image border to ``found``; returns the
        view's detections and how many spots were new."""
        frame = self.capture(ctx)
        if self.source == "oracle":
            dets = [self.detector.detect(frame, f"{prefix}{i}", self._base_pose(ctx)) for i in range(count)]
            dets = [d for d in dets if d is not None and d.role not in found]
        else:
            dets = self.detector.detect_group(frame, prefix, self._base_pose(ctx))
            dets = [d for d in dets if self._on_patch(ctx, prefix, d)]
        new = 0
        for det in dets:
            if det.touches_border:
                continue
            point = self._to_world(ctx, det.position)
            if self.source == "oracle":
                found[det.role] = point
            elif all(np.linalg.norm(point[:2] - p[:2]) > SAME_SPOT for p in found.values()):
                found[f"{prefix}{len(found)}"] = point
                new += 1
        return dets, new

    def _centre_on_group(
        self, ctx: ExecutionContext, prefix: str, count: int, found: dict[str, NDArray]
    ) -> None:
        """A free layout's patch may lie between the survey views, each of which then sees part of it: look
        again from above the middle of the spots found so far, until a view adds none (at most CENTRE_VIEWS),
        then from beside it (SIDE_VIEWS) while fewer than ``count`` are found."""
        for _ in range(CENTRE_VIEWS):
            if not found:
                return
            middle = np.median(np.array(list(found.values())), axis=0)
            pose = np.array([middle[0], middle[1], CENTRE_VIEW_HEIGHT])
            if not reachable(pose, ctx.target_quat).reachable:
                return
            transport_to(ctx, _survey_dmp(ctx), pose, None, speed=0.3, tolerance=0.02)
            if self._view_group(ctx, prefix, count, found)[1] == 0:
                break
        for offset in SIDE_VIEWS:
            if not found or len(found) >= count:
                return
            middle = np.median(np.array(list(found.values())), axis=0)
            pose = np.array([middle[0] + offset[0], middle[1] + offset[1], CENTRE_VIEW_HEIGHT])
            if reachable(pose, ctx.target_quat).reachable:
                transport_to(ctx, _survey_dmp(ctx), pose, None, speed=0.3, tolerance=0.02)
                self._view_group(ctx, prefix, count, found)

    def _on_patch(self, ctx: ExecutionContext, prefix: str, det: Detection) -> bool:
        """A spot is the patch ``prefix``'s in a one-patch scene, else where its side says (see
        :meth:`~skills.detector_classes.SceneClasses.patch_of`)."""
        scene = self.detector.scene
        return not scene.patches or scene.patch_of(self._to_world(ctx, det.position)[:2]) == prefix

    @staticmethod
    def _group_complete(dets: list[Detection], new: int, pose) -> bool:
        return bool(dets) and pose is not None and new == 0 and not any(d.touches_border for d in dets)

    def close(self) -> None:
        self.camera.close()
