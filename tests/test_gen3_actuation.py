"""Gen3 limits, inertials and position-actuator behaviour: holding against gravity, steps, smooth tracking."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robosubtask_env import gen3

DT = 0.002
#: Published link masses (kg) from the kortex URDF.
LINK_MASSES = {
    "shoulder_link": 1.377,
    "half_arm_1_link": 1.164,
    "half_arm_2_link": 1.164,
    "forearm_link": 0.930,
    "spherical_wrist_1_link": 0.678,
    "spherical_wrist_2_link": 0.678,
    "bracelet_link": 0.501,
}


@pytest.fixture()
def arm():
    model = gen3.load_gen3_model()
    return model, mujoco.MjData(model)


def _settle_at(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, seconds: float = 0.6) -> None:
    mujoco.mj_resetDataKeyframe(model, data, model.key("ready").id)
    data.qpos[:7] = q
    data.ctrl[:7] = q
    for _ in range(int(seconds / DT)):
        mujoco.mj_step(model, data)


def test_names_limits_and_constants(arm):
    model, _ = arm
    assert [model.joint(i).name for i in range(7)] == list(gen3.JOINT_NAMES)
    assert [model.actuator(i).name for i in range(7)] == list(gen3.ACTUATOR_NAMES)
    for i, name in enumerate(gen3.JOINT_NAMES):
        joint = model.joint(name)
        lo, hi = gen3.POSITION_LIMITS[i]
        assert bool(joint.limited[0]) == np.isfinite(lo)
        if np.isfinite(lo):
            np.testing.assert_allclose(joint.range, [lo, hi])
        act = model.actuator(gen3.ACTUATOR_NAMES[i])
        assert act.trnid[0] == joint.id
        np.testing.assert_allclose(act.forcerange, [-gen3.TORQUE_LIMITS[i], gen3.TORQUE_LIMITS[i]])
        np.testing.assert_allclose(
            model.jnt_actfrcrange[joint.id], [-gen3.TORQUE_LIMITS[i], gen3.TORQUE_LIMITS[i]]
        )
        assert model.jnt_actgravcomp[joint.id]
        assert 0.0 < joint.armature[0] <= 0.2 and 0.0 < joint.damping[0] <= 2.0
    np.testing.assert_allclose(gen3.POSITION_LIMITS[[1, 3, 5], 1], [2.41, 2.66, 2.23])
    np.testing.assert_allclose(gen3.VELOCITY_LIMITS, [1.3963] * 4 + [1.2218] * 3)
    np.testing.assert_allclose(gen3.TORQUE_LIMITS, [39.0] * 4 + [9.0] * 3)
    assert model.opt.timestep == pytest.approx(0.002)
    # Euler since issue 13: implicitfast's implicit servo damping (M + dt kv) disagrees with the M the contact
    # solver sizes friction with, and held objects slipped 0.86 mm over the standard motion (Euler: 0.38).
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio == pytest.approx(10.0)


def test_link_masses_as_published(arm):
    model, _ = arm
    for body, mass in LINK_MASSES.items():
        assert model.body(body).mass[0] == pytest.approx(mass, rel=5e-3), body
        assert np.all(model.body(body).inertia > 0)
    gripper = sum(model.body(b).mass[0] for b in ("gripper_base", "left_finger_link", "right_finger_link"))
    assert gripper == pytest.approx(0.925, abs=0.01)  # Robotiq 2F-85 mass


def test_holds_arm_stretched_horizontally(arm):
    model, data = arm
    q = np.array([0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
    _settle_at(model, data, q, seconds=0.02)
    start = data.site(gen3.FLANGE_SITE).xpos.copy()
    assert start[0] > 0.9, "the arm points horizontally"
    peak_torque = np.zeros(7)
    for _ in range(int(2.0 / DT)):
        mujoco.mj_step(model, data)
        peak_torque = np.maximum(peak_torque, np.abs(data.qfrc_actuator[:7]))
    assert np.linalg.norm(data.site(gen3.FLANGE_SITE).xpos - start) < 1e-3
    # Gravity is carried by the motors (actuator gravity compensation), within the published torque limits.
    assert 20.0 < peak_torque[1] <= gen3.TORQUE_LIMITS[1] + 1e-9
    assert np.all(peak_torque <= gen3.TORQUE_LIMITS + 1e-9)


@pytest.mark.parametrize("keyframe", gen3.KEYFRAMES)
def test_keyframes_hold_still(arm, keyframe):
    model, data = arm
    mujoco.mj_resetDataKeyframe(model, data, model.key(keyframe).id)
    for _ in range(int(1.0 / DT)):
        mujoco.mj_step(model, data)
    assert np.abs(data.qpos[:7] - model.key(keyframe).qpos[:7]).max() < 1e-3
    assert data.ncon == 0


def test_explicit_servo_damping_is_stable(arm):
    """Euler integrates the servos' kv explicitly: each step scales a velocity error by 1 - dt M^-1 kv, stable
    while the largest eigenvalue stays below 2. The 0.2 kg m^2 armature keeps it near 1 (0.1 on J1-J4: 1.99)."""
    model, data = arm
    kv = -model.actuator_biasprm[:7, 2]
    assert np.all(kv > 0), "position servos with velocity feedback"
    rng = np.random.default_rng(0)
    lo, hi = gen3.POSITION_LIMITS.T
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    inertia = np.zeros((model.nv, model.nv))
    worst = 0.0
    for _ in range(300):
        data.qpos[:7] = rng.uniform(lo, hi)
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, inertia)
        rate = np.linalg.solve(inertia[:7, :7], np.diag(kv)) * model.opt.timestep
        worst = max(worst, float(np.abs(np.linalg.eigvals(rate)).max()))
    assert worst < 1.5, f"dt M^-1 kv reaches {worst:.2f}"


def test_step_response_without_oscillation(arm):
    model, data = arm
    rng = np.random.default_rng(7)
    ready = model.key("ready").qpos[:7]
    starts = [ready] + [ready + rng.uniform(-0.6, 0.6, 7) for _ in range(3)]
    step = 0.05
    for q0 in starts:
        _settle_at(model, data, q0)
        q0 = data.qpos[:7].copy()
        direction = np.where(rng.standard_normal(7) > 0, 1.0, -1.0)
        target = q0 + step * direction
        data.ctrl[:7] = target
        errors = []
        for _ in range(int(1.0 / DT)):
            mujoco.mj_step(model, data)
            errors.append((data.qpos[:7] - target) * direction)  # < 0 before the target, > 0 past it
        errors = np.array(errors)
        overshoot = errors.max(axis=0) / step
        assert np.all(overshoot < 0.05), f"overshoot {overshoot.round(3)} from {q0.round(2)}"
        assert np.abs(errors[-1]).max() < 1e-3, "steady-state error"
        # Rising 10 % -> 90 % within 0.3 s: the gains are not so soft that the arm cannot follow IK targets.
        rise = np.argmax(errors > -0.1 * step, axis=0) * DT
        assert np.all(rise < 0.3), f"rise times {rise}"
        sign_changes = np.sum(np.diff(np.sign(errors[errors.shape[0] // 4 :]), axis=0) != 0, axis=0)
        assert np.all(sign_changes <= 2), "no ringing around the target"


def test_smooth_trajectory_tracking(arm):
    model, data = arm
    ready = model.key("ready").qpos[:7]
    _settle_at(model, data, ready)
    amplitude, freq = 0.3, 0.5  # peak speed 0.94 rad/s, inside every joint's velocity limit
    assert amplitude * 2 * np.pi * freq < gen3.VELOCITY_LIMITS.min()
    errors = []
    for k in range(int(3.0 / DT)):
        t = (k + 1) * DT
        data.ctrl[:7] = ready + amplitude * np.sin(2 * np.pi * freq * t)
        mujoco.mj_step(model, data)
        errors.append(data.qpos[:7] - data.ctrl[:7])
    errors = np.abs(np.array(errors))
    # A PD servo lags by about kv/kp * speed: 0.05 s * 0.94 rad/s = 0.047 rad.
    assert errors.max() < 0.06
    assert np.all(np.isfinite(data.qpos))
    data.ctrl[:7] = ready
    for _ in range(int(1.0 / DT)):
        mujoco.mj_step(model, data)
    assert np.abs(data.qpos[:7] - ready).max() < 1e-3
