"""Run one simulated human demonstration: sample, simulate, render, label.

:func:`record_demonstration` draws everything of one video from a seed (variation, layout, script), steps the
physics with the hand's palm following its trajectory at every physics step, applies the script's grasp,
release and hand-over events, renders the ``demo`` camera once per video frame and labels every frame with
the phase the demonstrator is in. The outcome (placed, poured, handed over, cleared) is measured on the
final state, so a dataset can report how many demonstrations really achieved their task.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from robosubtask_env import predicates as P
from robosubtask_env.cameras import CameraRig
from robosubtask_env.catalog import get_kind
from robosubtask_env.demonstrator.plans import HandPose, SceneFacts
from robosubtask_env.demonstrator.sequence import build_trajectory
from robosubtask_env.demonstrator.trajectory import Event, Trajectory
from robosubtask_env.demonstrator.variation import (
    DEFAULT_PROFILE,
    Variation,
    VariationProfile,
    sample_distractors,
    sample_variation,
)
from robosubtask_env.demonstrator.world import DemoWorld, build_demo_model
from robosubtask_env.dirt import DirtTracker
from robosubtask_env.task import sample_layout
from robosubtask_env.tasks import get_task

FPS = 30.0
SETTLE_TIME = 0.4
#: The partner's hand draws a received object back this far (m) over this long (s), along this direction.
RECEIVER_WITHDRAW = (0.12, 1.2)
RECEIVER_DIRECTION = np.array([0.0, -1.0, 0.3]) / np.linalg.norm([0.0, -1.0, 0.3])


@dataclass
class Demonstration:
    """One rendered, labelled demonstration.

    Attributes:
        task: task name.
        seed: the seed it was drawn from.
        frames: (T, H, W, 3) uint8 video frames at :data:`FPS` unless recorded at another ``fps`` (``None`` when
            recorded without rendering).
        labels: T sub-task labels, one per frame.
        outcome: task predicates measured on the final state (e.g. ``placed``, ``fraction_in_target``).
        info: description of the sampled variation (durations, speed, hand size, ...).
    """

    task: str
    seed: int
    frames: np.ndarray | None
    labels: list[str]
    outcome: dict[str, float | bool]
    info: dict[str, object] = field(default_factory=dict)


def _profile_info(profile: VariationProfile, v: Variation) -> dict[str, object]:
    """What a non-default profile drew (recorded in the dataset's meta files)."""
    return {
        "profile": profile.name,
        "camera_shift_m": round(float(np.linalg.norm(v.camera_shift)), 4),
        "camera_tilt_deg": round(float(np.rad2deg(np.linalg.norm(v.camera_tilt))), 3),
        "light_scale": [round(x, 3) for x in v.light_scale],
        "ambient": round(v.ambient, 3),
        "skin_rgb": [round(x, 3) for x in v.style.skin_rgba[:3]],
        "sleeve_rgb": [round(x, 3) for x in v.style.sleeve_rgba[:3]],
        "table_rgb": None if v.table_rgba is None else [round(x, 3) for x in v.table_rgba[:3]],
    }


def _sample_mop_pose(
    dirt: tuple[float, float, float], rng: np.random.Generator
) -> tuple[float, float, float]:
    """The mop waits on the demonstrator's side of the dirt patch, aligned with it."""
    cx, cy, yaw = dirt
    return (float(min(cx + rng.uniform(0.16, 0.22), 0.8)), float(cy + rng.uniform(-0.1, 0.1)), float(yaw))


class _Player:
    """Steps the world along a trajectory, applying its events and the partner's withdrawal."""

    def __init__(
        self, world: DemoWorld, traj: Trajectory, dirt: DirtTracker | None, per_frame: bool = False
    ) -> None:
        self.world = world
        self.per_frame = per_frame
        self.traj = traj
        self.dirt = dirt
        self.done_segments = 0
        self.withdraw_start: float | None = None
        self.receiver_start = np.zeros(3)
        self.held: str | None = None
        # A sleeping scene (the chain scene's) only tracks dirt while the mop is awake: asleep, it wipes nothing.
        self.sleeps = bool(world.model.opt.enableflags & int(mujoco.mjtEnableBit.mjENBL_SLEEP))
        self.mop_body = world.bodies[world.mop] if world.mop is not None else -1

    def _apply(self, event: Event, t: float) -> None:
        w = self.world
        if event.kind == "attach":
            w.activate_weld(w.welds[event.role])
            self.held = event.role
        elif event.kind == "release":
            w.data.eq_active[w.welds[event.role]] = 0
            self.held = None
        elif event.kind == "handover":
            w.activate_weld(w.hand_welds[event.role])
            w.data.eq_active[w.welds[event.role]] = 0
            self.held = None
            self.withdraw_start = t
            self.receiver_start = w.data.mocap_pos[w.hand_mocap].copy()
        else:
            raise ValueError(f"unknown demonstrator event {event.kind!r}")

    def advance(self, t_end: float) -> None:
        w = self.world
        model, data = w.model, w.data
        dt = model.opt.timestep
        n = int(round((t_end - data.time) / dt))
        if self.per_frame and n:
            first, last = self.traj.pose(data.time), self.traj.pose(t_end)
            flip = -1.0 if float(first.quat @ last.quat) < 0 else 1.0
        for i in range(n):
            t = data.time + dt
            while (
                self.done_segments < len(self.traj.segments) and t >= self.traj.starts[self.done_segments + 1]
            ):
                for event in self.traj.segments[self.done_segments].events:
                    self._apply(event, t)
                self.done_segments += 1
            if self.per_frame:
                u = (i + 1) / n
                quat = (1 - u) * first.quat + u * flip * last.quat
                w.hand.set_palm(data, first.pos + u * (last.pos - first.pos), quat / np.linalg.norm(quat))
            else:
                pose = self.traj.pose(t)
                w.hand.set_palm(data, pose.pos, pose.quat)
            if self.withdraw_start is not None:
                dist, span = RECEIVER_WITHDRAW
                u = float(np.clip((t - self.withdraw_start) / span, 0.0, 1.0))
                data.mocap_pos[w.hand_mocap] = self.receiver_start + dist * u * RECEIVER_DIRECTION
            mujoco.mj_step(model, data)
            if self.dirt is not None and (not self.sleeps or data.body_awake[self.mop_body]):
                self.dirt.update(model, data)

    def pose_fingers(self) -> None:
        t = self.world.data.time
        seg = self.traj.segments[self.traj.segment_index(t)]
        pose = self.traj.pose(t)
        self.world.hand.set_fingers(self.world.data, pose.pos, pose.quat, pose.grip, seg.radius)


def _outcome(world: DemoWorld) -> dict[str, float | bool]:
    spec, data = world.spec, world.data
    out: dict[str, float | bool] = {}
    for role, marker in (("object", "place"), ("source", "place")):
        if role in world.bodies and marker in world.markers:
            centre = data.mocap_pos[world.markers[marker]]
            out["placed"] = P.placed_in_region(data, world.bodies[role], centre, 0.05) and P.is_upright(
                data, world.bodies[role]
            )
    if spec.particles:
        src, dst = get_kind(spec.objects["source"]), get_kind(spec.objects["target"])
        f_in, f_src, f_spill = P.particle_fractions(
            data,
            world.particles,
            world.bodies["source"],
            src.container.radius,
            src.height,
            world.bodies["target"],
            dst.container.radius,
            dst.height,
        )
        out.update(fraction_in_target=f_in, fraction_in_source=f_src, fraction_spilled=f_spill)
    if spec.hand_region is not None:
        out["held_by_human"] = P.weld_active(data, world.weld_eq)
    if spec.dirt_count:
        out["fraction_cleared"] = P.cleared_fraction(data, slice(0, spec.dirt_count))
    return out


def check_image_size(width: int, height: int) -> None:
    """Raises ValueError for a video size the demo camera's offscreen buffer and the encoder do not take."""
    if not (16 <= width <= 640 and 16 <= height <= 480) or width % 2 or height % 2:
        raise ValueError(f"image size {width}x{height}: width 16-640 and height 16-480, both even")


def record_demonstration(
    task: str,
    seed: int,
    width: int = 160,
    height: int = 120,
    render: bool = True,
    profile: VariationProfile = DEFAULT_PROFILE,
    fps: float = FPS,
) -> Demonstration:
    """Simulate and render one demonstration of ``task`` drawn from ``seed``.

    ``fps``: the recording's frame rate (default the training rate; another rate records the same motion, e.g.
    to check that a video's frame rate does not change what the segmenter reads: ``robosubtask bench-video``).

    ``render=False`` runs the same simulation (same labels, same outcome) without images. ``profile`` gives
    the ranges of the hand, speed, light, camera and clutter variation (default: the training ranges; see
    :func:`~robosubtask_env.demonstrator.profiles.load_variation_profile`).

    Raises:
        ValueError: for an unknown task or an image size outside 16..640 x 16..480 (even numbers).
    """
    spec = get_task(task)
    check_image_size(width, height)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), sum(map(ord, task))]))
    variation: Variation = sample_variation(rng, profile)
    layout = sample_layout(spec, rng)
    extra = {"mop": _sample_mop_pose(layout.poses["dirt"], rng)} if spec.start_holding else {}
    poses = {**layout.poses, **extra}
    occupied = [(x, y, spec.footprint(r) if r != "dirt" else 0.12) for r, (x, y, _) in poses.items()]
    if layout.hand is not None:
        occupied.append((layout.hand[0], layout.hand[1], 0.1))
    distractors = sample_distractors(variation.distractor_count, occupied, rng)

    # The rest pose is drawn inside build_trajectory; a provisional one positions the hand for settling.
    model = build_demo_model(spec, variation, distractors, np.array([0.86, 0.1, 0.1]), fps)
    world = DemoWorld.create(spec, model, variation)
    world.apply_layout(layout, extra, rng)
    facts = scene_facts(world, poses)
    traj, rest = build_trajectory(task, facts, variation, rng)
    frames = play(world, traj, rest, width, height, render, fps=fps)
    labels = traj.frame_labels(fps)
    info = {**demo_info(traj, variation, len(distractors), profile, fps), "spans": label_spans(traj)}
    return Demonstration(task, int(seed), frames, labels, _outcome(world), info)


def demo_info(
    traj: Trajectory, variation: Variation, distractors: int, profile: VariationProfile, fps: float = FPS
) -> dict[str, object]:
    """What a demonstration's meta file says of its timing and variation."""
    return {
        "duration_s": traj.duration,
        "frames": traj.frame_count(fps),
        "speed": variation.speed,
        "hand_scale": variation.style.scale,
        "distractors": distractors,
        **(_profile_info(profile, variation) if profile != DEFAULT_PROFILE else {}),
    }


def label_spans(traj: Trajectory) -> list[tuple[str, float, float]]:
    """The trajectory's sub-task spans (label, start s, end s), rounded to ms."""
    return [(label, round(t0, 3), round(t1, 3)) for label, t0, t1 in traj.label_spans()]


def scene_facts(world: DemoWorld, poses: dict[str, tuple[float, float, float]]) -> SceneFacts:
    """What the scripts read of the world as laid out (``poses``: every placed instance's (x, y, yaw))."""
    spec, data = world.spec, world.data
    patches = {p.role for p in spec.dirt_sets()}
    return SceneFacts(
        objects={role: world.object_pos(role) for role in spec.objects},
        markers={role: data.mocap_pos[mid].copy() for role, mid in world.markers.items()},
        kinds=dict(spec.objects),
        yaws={role: float(poses[role][2]) for role in spec.objects if role in poses},
        patches={role: poses[role] for role in patches},
        receiver_site=data.site_xpos[world.hand_grasp_site].copy() if world.hand_grasp_site >= 0 else None,
        mop=world.mop or "mop",
    )


#: ``on_frame(k, world)``: called after frame ``k``'s state is reached (before it is rendered).
FrameHook = Callable[[int, DemoWorld], None]


def play(
    world: DemoWorld,
    traj: Trajectory,
    rest: HandPose,
    width: int,
    height: int,
    render: bool,
    on_frame: FrameHook | None = None,
    per_frame: bool = False,
    fps: float = FPS,
) -> np.ndarray | None:
    """Settle the scene with the hand at ``rest``, then step it along ``traj`` and render the ``demo`` camera
    once per frame at ``fps`` ((T, H, W, 3) uint8, ``None`` without rendering; the model's timestep must divide
    a frame, :func:`~robosubtask_env.demonstrator.world.build_demo_model`).

    ``per_frame``: evaluate the trajectory once per video frame and interpolate the palm linearly between
    (quaternions normalised) at the physics steps inside it, instead of at every step; within a 33 ms frame
    the minimum-jerk path is nearly straight, and it halves the cost of a sleeping scene's step.
    """
    spec, model = world.spec, world.model
    world.hand.set_palm(world.data, rest.pos, rest.quat)
    mujoco.mj_step(model, world.data, int(round(SETTLE_TIME / model.opt.timestep)))
    world.data.time = 0.0
    dirt = None
    if spec.dirt_total:
        head = model.geom(f"{world.mop}_head").id
        dirt = DirtTracker(head_geom=head, table_geom=model.geom("table_top").id, dirt_mocap=world.dirt_mocap)
    player = _Player(world, traj, dirt, per_frame)
    rig = CameraRig(model) if render else None
    n_frames = traj.frame_count(fps)
    frames = np.empty((n_frames, height, width, 3), dtype=np.uint8) if render else None
    try:
        for k in range(n_frames):
            player.advance(k / fps)
            if on_frame is not None:
                on_frame(k, world)
            if rig is None:
                continue
            player.pose_fingers()
            if dirt is not None:
                cleared = world.data.userdata[: spec.dirt_total] > 0.5
                model.geom_rgba[world.dirt_discs[cleared], 3] = 0.0
            mujoco.mj_forward(model, world.data)
            frames[k] = rig.rgb(world.data, "demo", width, height)
    finally:
        if rig is not None:
            rig.close()
    return frames
