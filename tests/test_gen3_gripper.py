"""The 2F-85-like gripper: stroke, coupling, speed, grip force, and a friction grasp under fast motion."""

from __future__ import annotations

import argparse
import json

import mujoco
import numpy as np
import pytest

from robosubtask_cli.grasp_bench import squeeze_fixed_box
from robosubtask_cli.grasp_commands import parse_seeds
from robosubtask_cli.main import main
from robosubtask_env import gen3

DT = 0.002
GRIPPER = 7  # actuator index of "gripper" in the arm-only model
PREFIX = "gen3/"  # the grasp scene attaches the arm with a prefix, as a composed scene may


@pytest.fixture()
def arm():
    model = gen3.load_gen3_model()
    data = mujoco.MjData(model)
    gen3.apply_keyframe(model, data, "ready")
    return model, data


def _finger_q(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    return np.array([data.qpos[model.joint(name).qposadr[0]] for name in gen3.FINGER_JOINTS])


def test_names_and_single_actuator(arm):
    model, _ = arm
    assert model.actuator(GRIPPER).name == gen3.GRIPPER_ACTUATOR
    np.testing.assert_allclose(model.actuator_ctrlrange[GRIPPER], [0.0, 1.0])
    for pad in gen3.PAD_GEOMS:
        geom = model.geom(pad)
        assert geom.type[0] == mujoco.mjtGeom.mjGEOM_BOX
        assert 1.0 <= geom.friction[0] <= 1.5
        assert geom.condim[0] in (4, 6)


def test_open_stroke_and_close_on_nothing(arm):
    model, data = arm
    data.ctrl[GRIPPER] = 0.0
    for _ in range(250):
        mujoco.mj_step(model, data)
    assert gen3.gripper_opening(model, data) == pytest.approx(0.085, abs=5e-4)

    data.ctrl[GRIPPER] = 1.0
    openings, asymmetry = [], []
    for _ in range(int(1.5 / DT)):
        mujoco.mj_step(model, data)
        openings.append(gen3.gripper_opening(model, data))
        q = _finger_q(model, data)
        asymmetry.append(abs(q[0] - q[1]))
    assert openings[-1] == pytest.approx(0.0, abs=1e-3)
    assert max(asymmetry) < 1e-4, "coupled fingers must move together"
    finger_speed = np.max(-np.diff(openings)) / DT / 2.0
    assert 0.02 <= finger_speed <= 0.15, (
        f"finger speed {finger_speed * 1e3:.0f} mm/s outside the 2F-85's range"
    )
    assert data.ncon == 0, "gripper parts must not collide with each other"


def test_intermediate_command_is_proportional(arm):
    model, data = arm
    data.ctrl[GRIPPER] = 0.5
    for _ in range(int(1.0 / DT)):
        mujoco.mj_step(model, data)
    assert gen3.gripper_opening(model, data) == pytest.approx(0.0425, abs=1e-3)


def _grasp_scene(
    box_size: float = 0.05, box_mass: float = 0.2, offset: float = 0.0
) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The arm (attached with MjSpec) at the ready pose, a free box between the open pads, resting on a support.

    ``offset`` shifts the box from the pad centre towards the left pad (m).
    """
    probe = gen3.load_gen3_model()
    probe_data = mujoco.MjData(probe)
    gen3.apply_keyframe(probe, probe_data, "ready")
    site = probe_data.site(gen3.PINCH_SITE)
    pinch = site.xpos.copy()
    box_pos = pinch + offset * site.xmat.reshape(3, 3)[:, 0]

    scene = mujoco.MjSpec()
    gen3.attach_gen3(scene, prefix=PREFIX)
    half = box_size / 2
    support = scene.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.01])
    support.pos = [pinch[0], pinch[1], pinch[2] - half - 0.01]
    box = scene.worldbody.add_body(name="box", pos=box_pos)
    box.add_freejoint()
    box.add_geom(
        name="box_geom",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[half] * 3,
        mass=box_mass,
        friction=[1, 0.005, 1e-4],
    )
    model = scene.compile()
    data = mujoco.MjData(model)
    gen3.apply_keyframe(model, data, "ready", prefix=PREFIX)
    return model, data


def _box_in_pinch_frame(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    site = data.site(PREFIX + gen3.PINCH_SITE)
    return site.xmat.reshape(3, 3).T @ (data.body("box").xpos - site.xpos)


def test_friction_grasp_holds_box_during_fast_motion():
    model, data = _grasp_scene()
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC  # copied from the arm's <option>
    gripper = model.actuator(PREFIX + gen3.GRIPPER_ACTUATOR).id
    arm_act = [model.actuator(PREFIX + name).id for name in gen3.ACTUATOR_NAMES]
    ready = data.ctrl[arm_act].copy()
    data.ctrl[gripper] = 1.0
    for _ in range(int(0.8 / DT)):
        mujoco.mj_step(model, data)
    opening = gen3.gripper_opening(model, data, prefix=PREFIX)
    assert opening == pytest.approx(0.05, abs=2e-3), "pads should stop on the 5 cm box"

    box_geom = model.geom("box_geom").id
    left_pad = model.geom(PREFIX + gen3.PAD_GEOMS[0]).id
    squeeze = 0.0
    for i in range(data.ncon):
        contact = data.contact[i]
        if {contact.geom1, contact.geom2} == {box_geom, left_pad}:
            force = np.zeros(6)
            mujoco.mj_contactForce(model, data, i, force)
            squeeze += force[0]
    assert 20.0 <= squeeze <= 100.0, f"grip force {squeeze:.1f} N"

    start = _box_in_pinch_frame(model, data)
    start_height = data.body("box").xpos[2]
    # Lift (J2 back, J6 keeping the tool vertical) while swinging J1 near its speed limit, for 2 s.
    duration = 2.0
    worst_slip = 0.0
    for k in range(int(duration / DT)):
        t = (k + 1) * DT
        ramp = min(t / 0.5, 1.0)
        target = ready.copy()
        target[0] += 0.4 * np.sin(np.pi * t)
        target[1] -= 0.35 * ramp
        target[5] -= 0.35 * ramp
        data.ctrl[arm_act] = target
        mujoco.mj_step(model, data)
        worst_slip = max(worst_slip, float(np.linalg.norm(_box_in_pinch_frame(model, data) - start)))
    # 3.2-3.5 mm before the pad contact governed its own parameters and the wrist armature matched the servo
    # damping (README, "Grasp dynamics"); 0.22 mm now.
    assert worst_slip < 5e-4, f"box slipped {worst_slip * 1e3:.2f} mm in the grasp"
    assert data.body("box").xpos[2] - start_height > 0.1, "the box was lifted well off the support"
    assert model.neq == 1, "no weld: the only equality is the finger coupling"


def test_coupling_centres_an_off_centre_object():
    model, data = _grasp_scene(offset=0.012)
    start = _box_in_pinch_frame(model, data)
    assert start[0] == pytest.approx(0.012, abs=1e-6)
    data.ctrl[model.actuator(PREFIX + gen3.GRIPPER_ACTUATOR).id] = 1.0
    for _ in range(int(1.0 / DT)):
        mujoco.mj_step(model, data)
    q = np.array([data.qpos[model.joint(PREFIX + name).qposadr[0]] for name in gen3.FINGER_JOINTS])
    # Without the equality the first finger to touch stops early (2.3 mm asymmetry, box left 1.2 mm off).
    assert abs(q[0] - q[1]) < 5e-4
    assert abs(_box_in_pinch_frame(model, data)[0]) < 5e-4, "the coupled fingers push the box to the centre"


def test_pad_parameters_govern_the_contact():
    """The pads' own solref, solimp, friction and condim apply whatever the object's are (the box here has
    MuJoCo's default solref 0.02, which used to be averaged in: 0.012, 1 mm of penetration)."""
    model, data = _grasp_scene()
    data.ctrl[model.actuator(PREFIX + gen3.GRIPPER_ACTUATOR).id] = 1.0
    for _ in range(int(0.8 / DT)):
        mujoco.mj_step(model, data)
    pads = {model.geom(PREFIX + name).id for name in gen3.PAD_GEOMS}
    box = model.geom("box_geom").id
    contacts = [
        data.contact[i] for i in range(data.ncon) if {data.contact[i].geom1, data.contact[i].geom2} & pads
    ]
    assert contacts and all(box in (c.geom1, c.geom2) for c in contacts)
    pad = min(pads)
    for contact in contacts:
        np.testing.assert_allclose(contact.solref, model.geom_solref[pad])
        np.testing.assert_allclose(contact.solimp, model.geom_solimp[pad])
        assert contact.friction[0] == pytest.approx(model.geom_friction[pad, 0])
        assert contact.dist > -5e-4, f"pad sinks {-contact.dist * 1e3:.2f} mm into the box"


@pytest.mark.parametrize("width", [0.02, 0.05])
def test_steady_squeeze_on_a_fixed_box(width):
    """Closing on a box welded to the world, the pads settle (before: 0-70 N and 2.2 mm of finger motion)."""
    result = squeeze_fixed_box(width)
    assert 40.0 <= result.force_mean_n <= 60.0, f"squeeze {result.force_mean_n:.1f} N per pad"
    assert result.force_dev_pct <= 10.0, f"force {result.force_min_n:.1f}-{result.force_max_n:.1f} N"
    assert result.finger_motion_mm < 0.2, f"fingers moved {result.finger_motion_mm:.3f} mm"


def test_bench_grasp_command_writes_its_report(tmp_path, capsys):
    assert parse_seeds("0-2,7") == [0, 1, 2, 7]
    with pytest.raises(argparse.ArgumentTypeError):
        parse_seeds("3-x")
    assert main(["bench-grasp", "--objects", "cup"]) == 2  # not a graspable kind: a clear error, no run
    report = tmp_path / "grasp.json"
    assert main(["bench-grasp", "--seeds", "0", "--objects", "syrup", "--json", str(report)]) == 0
    data = json.loads(report.read_text())
    assert [(r["kind"], r["seed"]) for r in data["slip"]] == [("syrup", 0)] and data["slip"][0]["grasped"]
    assert [r["width_mm"] for r in data["fixed_box"]] == pytest.approx([20.0, 35.0, 50.0])
    assert data["met"]["fixed_box_force"] and data["met"]["fixed_box_finger"]
    assert "syrup" in capsys.readouterr().out
