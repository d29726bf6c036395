"""Grasp-dynamics measurements: slip of a held object under a standard motion, and the squeeze on a fixed box.

Slip: each graspable object (syrup, box, bottle) is picked the way :mod:`robosubtask_env.scripted` picks it,
then the arm runs the standard motion: a 20 cm lift, an out-and-back transport at 0.5 m/s (21 cm each way)
and a pour roll (the tool rolled 90 deg about world x at 60 deg/s and back). The object's grasp point is
tracked in the pinch-site frame; its drift from where it sat right after the gripper closed is the slip.
Creep is the slip gained during the transport divided by the transport's duration.

Fixed box: the arm alone at ``ready`` closes on a box welded to the world between its pads. The left pad's
normal force and the finger joints are sampled every physics step; the window that counts starts
:data:`STEADY_AFTER` s after the first touch.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from robosubtask_env import gen3
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.scripted import grasp_point_in_gripper, move, pick, rotate_world

#: Graspable object kind -> (task, role) whose scene holds it.
GRASP_OBJECTS: dict[str, tuple[str, str]] = {
    "syrup": ("pick_place", "object"),
    "box": ("pick_give", "object"),
    "bottle": ("pick_pour", "source"),
}
LIFT = 0.20  # m
TRANSPORT_OFFSET = (0.12, 0.15, 0.05)  # m, out then back: 0.21 m each way
TRANSPORT_SPEED = 0.5  # m/s
ROLL_ANGLE = np.deg2rad(90.0)
ROLL_STEPS = 30  # control steps for the roll each way: 60 deg/s at 20 Hz, inside J7's 70 deg/s limit
#: Widths of the fixed box (m) squeezed by the pads.
FIXED_WIDTHS = (0.02, 0.035, 0.05)
#: The fixed-box window starts this long after the first pad touch (s) and lasts FIXED_WINDOW s.
STEADY_AFTER = 0.3
FIXED_WINDOW = 0.7
TOUCH_FORCE = 1.0  # N: a pad "touches" above this normal force


@dataclass(frozen=True)
class SlipResult:
    """Slip (mm) of one object's grasp point in the pinch-site frame after each phase of the standard motion."""

    kind: str
    seed: int
    grasped: bool
    after_lift_mm: float
    after_transport_mm: float
    after_roll_mm: float
    max_mm: float
    transport_s: float
    creep_mm_per_s: float

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class FixedBoxResult:
    """The squeeze on a box welded to the world, over the window after the first touch."""

    width_mm: float
    touch_s: float
    force_mean_n: float
    force_min_n: float
    force_max_n: float
    force_dev_pct: float  # largest |force - mean| / mean
    finger_motion_mm: float  # peak-to-peak of the left finger joint

    def as_dict(self) -> dict:
        return asdict(self)


def _slip(env: RoboSubtaskEnv, role: str, height: float, start: np.ndarray) -> float:
    return float(np.linalg.norm(grasp_point_in_gripper(env, role, height) - start)) * 1e3


def measure_slip(kind: str, seed: int) -> SlipResult:
    """Pick ``kind`` in its task's scene (layout from ``seed``) and run the standard motion.

    Raises:
        ValueError: for a kind no task grasps.
    """
    if kind not in GRASP_OBJECTS:
        raise ValueError(f"unknown graspable object {kind!r}; expected one of {', '.join(GRASP_OBJECTS)}")
    task, role = GRASP_OBJECTS[kind]
    env = RoboSubtaskEnv(task, action_mode="ee_abs")
    obs, _ = env.reset(seed=seed)
    obs, info, height, quat = pick(env, obs, role)
    start = grasp_point_in_gripper(env, role, height)
    worst = 0.0
    ee = obs["robot"]["ee_pos"].copy()
    move(env, ee + [0.0, 0.0, LIFT], quat, 1.0, min_steps=10)
    after_lift = _slip(env, role, height, start)
    top = ee + [0.0, 0.0, LIFT]
    t0 = env.data.time
    for offset in (TRANSPORT_OFFSET, (0.0, 0.0, 0.0)):
        move(env, top + offset, quat, 1.0, max_steps=25, speed=TRANSPORT_SPEED)
        worst = max(worst, _slip(env, role, height, start))
    transport_s = env.data.time - t0
    after_transport = _slip(env, role, height, start)
    for k in [*range(1, ROLL_STEPS + 1), *range(ROLL_STEPS - 1, -1, -1)]:
        move(env, top, rotate_world(quat, [1.0, 0.0, 0.0], ROLL_ANGLE * k / ROLL_STEPS), 1.0, max_steps=1)
        worst = max(worst, _slip(env, role, height, start))
    _, info = move(env, top, quat, 1.0, min_steps=10, max_steps=10)
    after_roll = _slip(env, role, height, start)
    env.close()
    return SlipResult(
        kind=kind,
        seed=seed,
        grasped=bool(info["grasped"]),
        after_lift_mm=after_lift,
        after_transport_mm=after_transport,
        after_roll_mm=after_roll,
        max_mm=max(worst, after_roll),
        transport_s=transport_s,
        creep_mm_per_s=abs(after_transport - after_lift) / transport_s,
    )


def _fixed_box_scene(width: float) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The arm at ``ready`` with a box of ``width`` (along the closing axis) welded to the world at the pinch
    site: a body without joints, so it cannot move at all."""
    spec = gen3.load_gen3_spec()
    probe = spec.compile()
    probe_data = mujoco.MjData(probe)
    gen3.apply_keyframe(probe, probe_data, "ready")
    site = probe_data.site(gen3.PINCH_SITE)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, site.xmat)
    box = spec.worldbody.add_body(name="fixed_box", pos=site.xpos.copy(), quat=quat)
    box.add_geom(name="fixed_box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[width / 2, 0.015, 0.015])
    model = spec.compile()
    data = mujoco.MjData(model)
    gen3.apply_keyframe(model, data, "ready")
    return model, data


def pad_normal_force(model: mujoco.MjModel, data: mujoco.MjData, pad: int, other: int) -> float:
    """Sum of the normal forces (N) of the contacts between geoms ``pad`` and ``other``."""
    total = 0.0
    force = np.zeros(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        if {contact.geom1, contact.geom2} == {pad, other}:
            mujoco.mj_contactForce(model, data, i, force)
            total += force[0]
    return total


def squeeze_fixed_box(width: float) -> FixedBoxResult:
    """Close the gripper on a world-fixed box of ``width`` (m) and measure the squeeze's steadiness."""
    if not 0.0 < width < gen3.GRIPPER_STROKE:
        raise ValueError(f"box width must be within the 0-{gen3.GRIPPER_STROKE} m stroke, got {width}")
    model, data = _fixed_box_scene(width)
    pad, box = model.geom(gen3.PAD_GEOMS[0]).id, model.geom("fixed_box").id
    finger = model.joint(gen3.FINGER_JOINTS[0]).qposadr[0]
    data.ctrl[model.actuator(gen3.GRIPPER_ACTUATOR).id] = 1.0
    touch = None
    forces, fingers = [], []
    while touch is None or data.time < touch + STEADY_AFTER + FIXED_WINDOW:
        mujoco.mj_step(model, data)
        force = pad_normal_force(model, data, pad, box)
        if touch is None and force > TOUCH_FORCE:
            touch = data.time
        if touch is not None and data.time >= touch + STEADY_AFTER:
            forces.append(force)
            fingers.append(data.qpos[finger])
        if data.time > 3.0 and touch is None:
            raise RuntimeError(f"the pads never touched the {width * 1e3:.0f} mm box")
    force_arr, finger_arr = np.asarray(forces), np.asarray(fingers)
    mean = float(force_arr.mean())
    return FixedBoxResult(
        width_mm=width * 1e3,
        touch_s=float(touch),
        force_mean_n=mean,
        force_min_n=float(force_arr.min()),
        force_max_n=float(force_arr.max()),
        force_dev_pct=float(np.max(np.abs(force_arr - mean)) / max(mean, 1e-9) * 100.0),
        finger_motion_mm=float(np.ptp(finger_arr)) * 1e3,
    )


def close_time(target: float = 0.001) -> float:
    """Seconds from fully open to an opening of ``target`` (m) closing on nothing (arm at the ready pose)."""
    model = gen3.load_gen3_model()
    data = mujoco.MjData(model)
    gen3.apply_keyframe(model, data, "ready")
    data.ctrl[model.actuator(gen3.GRIPPER_ACTUATOR).id] = 1.0
    while gen3.gripper_opening(model, data) > target:
        mujoco.mj_step(model, data)
        if data.time > 3.0:
            raise RuntimeError("the gripper did not close within 3 s")
    return float(data.time)
