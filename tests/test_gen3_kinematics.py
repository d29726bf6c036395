"""Gen3 kinematics: the MJCF's flange pose against an independent DH model and against Pinocchio."""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pinocchio as pin  # required: the test extra installs `pin`
import pytest
from dh_reference import gen3_flange_pose

from robosubtask_env import gen3

N_CONFIGS = 250


def _random_configs(seed: int, count: int) -> np.ndarray:
    """Uniform joint samples inside the published limits (continuous joints over one full turn)."""
    rng = np.random.default_rng(seed)
    limits = np.where(np.isfinite(gen3.POSITION_LIMITS), gen3.POSITION_LIMITS, [[-np.pi, np.pi]] * 7)
    return rng.uniform(limits[:, 0], limits[:, 1], size=(count, 7))


def _rotation_error(r_a: np.ndarray, r_b: np.ndarray) -> float:
    """Angle (rad) of the relative rotation r_a^T r_b."""
    cos = (np.trace(r_a.T @ r_b) - 1.0) / 2.0
    return float(np.arccos(np.clip(cos, -1.0, 1.0)))


@pytest.fixture(scope="module")
def mj():
    model = gen3.load_gen3_model()
    return model, mujoco.MjData(model)


def _mujoco_site_pose(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, site: str) -> np.ndarray:
    data.qpos[gen3.arm_qpos_indices(model)] = q
    mujoco.mj_kinematics(model, data)
    pose = np.eye(4)
    pose[:3, :3] = data.site(site).xmat.reshape(3, 3)
    pose[:3, 3] = data.site(site).xpos
    return pose


def test_flange_matches_dh_table(mj):
    model, data = mj
    pos_err, rot_err = [], []
    for q in _random_configs(seed=0, count=N_CONFIGS):
        ours = _mujoco_site_pose(model, data, q, gen3.FLANGE_SITE)
        ref = gen3_flange_pose(q)
        pos_err.append(np.linalg.norm(ours[:3, 3] - ref[:3, 3]))
        rot_err.append(_rotation_error(ours[:3, :3], ref[:3, :3]))
    # The DH table rounds lengths to 0.1 mm; the URDF origins are exact: sub-millimetre agreement expected.
    assert max(pos_err) < 1e-3, f"worst flange position error {max(pos_err) * 1e3:.3f} mm"
    assert max(rot_err) < 1e-3, f"worst flange rotation error {max(rot_err):.2e} rad"


def test_straight_up_height_and_tool_offset(mj):
    model, data = mj
    flange = _mujoco_site_pose(model, data, np.zeros(7), gen3.FLANGE_SITE)
    pinch = _mujoco_site_pose(model, data, np.zeros(7), gen3.PINCH_SITE)
    assert flange[2, 3] == pytest.approx(1.187, abs=1e-3)
    # Tool z points up (out of the tool) in the candle pose and the TCP lies 0.12 m along it.
    np.testing.assert_allclose(flange[:3, 2], [0.0, 0.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(pinch[:3, 3] - flange[:3, 3], 0.12 * flange[:3, 2], atol=1e-9)
    np.testing.assert_allclose(pinch[:3, :3], flange[:3, :3], atol=1e-9)


def test_pinocchio_parses_same_mjcf_and_agrees(mj):
    model, data = mj
    pmodel = pin.buildModelFromMJCF(str(gen3.GEN3_XML))
    pdata = pmodel.createData()
    assert [pmodel.names[i] for i in range(1, 8)] == list(gen3.JOINT_NAMES)
    frame_ids = {name: pmodel.getFrameId(name) for name in (gen3.FLANGE_SITE, gen3.PINCH_SITE)}
    assert all(fid < pmodel.nframes for fid in frame_ids.values())
    worst_vs_mujoco, worst_vs_dh = 0.0, 0.0
    for q in _random_configs(seed=1, count=N_CONFIGS):
        q_pin = np.zeros(pmodel.nq)
        q_pin[[pmodel.idx_qs[pmodel.getJointId(name)] for name in gen3.JOINT_NAMES]] = q
        pin.framesForwardKinematics(pmodel, pdata, q_pin)
        for site, fid in frame_ids.items():
            placement = pdata.oMf[fid]
            ours = _mujoco_site_pose(model, data, q, site)
            worst_vs_mujoco = max(
                worst_vs_mujoco,
                float(np.linalg.norm(placement.translation - ours[:3, 3])),
                _rotation_error(placement.rotation, ours[:3, :3]),
            )
        flange = pdata.oMf[frame_ids[gen3.FLANGE_SITE]]
        worst_vs_dh = max(worst_vs_dh, float(np.linalg.norm(flange.translation - gen3_flange_pose(q)[:3, 3])))
    assert worst_vs_mujoco < 1e-6
    assert worst_vs_dh < 1e-3


def test_ready_keyframe_is_a_tool_down_pose(mj):
    model, data = mj
    mujoco.mj_resetDataKeyframe(model, data, model.key("ready").id)
    mujoco.mj_forward(model, data)
    pinch = data.site(gen3.PINCH_SITE)
    assert 0.45 <= pinch.xpos[0] <= 0.55
    assert abs(pinch.xpos[1]) < 0.05
    assert 0.25 <= pinch.xpos[2] <= 0.35
    approach = pinch.xmat.reshape(3, 3)[:, 2]
    assert approach[2] < -0.99, "tool should point down at the ready pose"
    assert gen3.gripper_opening(model, data) == pytest.approx(gen3.GRIPPER_STROKE, abs=1e-6)
    assert data.ncon == 0, "ready pose must be free of self-collision"


def test_retract_keyframe_is_folded_and_collision_free(mj):
    model, data = mj
    mujoco.mj_resetDataKeyframe(model, data, model.key("retract").id)
    mujoco.mj_forward(model, data)
    pinch = data.site(gen3.PINCH_SITE).xpos
    ready_q = model.key("ready").qpos[:7]
    assert np.linalg.norm(pinch[:2]) < 0.25, "retract keeps the tool close to the base"
    assert data.ncon == 0
    assert not np.allclose(model.key("retract").qpos[:7], ready_q)


def test_wrist_camera_looks_along_tool_axis(mj):
    model, data = mj
    for q in _random_configs(seed=2, count=20):
        flange = _mujoco_site_pose(model, data, q, gen3.FLANGE_SITE)
        mujoco.mj_camlight(model, data)  # camera poses are not part of mj_kinematics
        cam_axes = data.cam(gen3.WRIST_CAMERA).xmat.reshape(3, 3)
        # MuJoCo cameras look along their -z.
        np.testing.assert_allclose(-cam_axes[:, 2], flange[:3, 2], atol=1e-9)
        offset = data.cam(gen3.WRIST_CAMERA).xpos - flange[:3, 3]
        lateral = offset - np.dot(offset, flange[:3, 2]) * flange[:3, 2]
        assert 0.04 < np.linalg.norm(lateral) < 0.07, "camera sits on the bracelet, off the tool axis"
    assert model.cam_fovy[model.camera(gen3.WRIST_CAMERA).id] == pytest.approx(42.0)


def test_attach_places_arm_and_carries_keyframes_and_option(mj):
    model, data = mj
    mujoco.mj_resetDataKeyframe(model, data, model.key("ready").id)
    mujoco.mj_kinematics(model, data)
    alone = data.site(gen3.PINCH_SITE).xpos.copy()

    scene = mujoco.MjSpec()
    other = scene.worldbody.add_body(name="other", pos=[2.0, 0.0, 0.5])
    other.add_freejoint()
    other.add_geom(size=[0.02, 0, 0], mass=0.1)
    yaw = np.pi / 2  # base rotated 90 deg about z, lifted onto a 0.75 m table
    gen3.attach_gen3(scene, pos=(0.1, 0.2, 0.75), quat=(np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)), prefix="r/")
    scene_model = scene.compile()
    scene_data = mujoco.MjData(scene_model)
    assert scene_model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert scene_model.opt.impratio == pytest.approx(10.0)
    gen3.apply_keyframe(scene_model, scene_data, "ready", prefix="r/")
    expected = np.array([0.1 - alone[1], 0.2 + alone[0], 0.75 + alone[2]])
    np.testing.assert_allclose(scene_data.site("r/" + gen3.PINCH_SITE).xpos, expected, atol=1e-9)
    np.testing.assert_allclose(scene_data.body("other").xpos, [2.0, 0.0, 0.5])
    assert scene_model.key("r/ready").id >= 0


def test_loader_rejects_bad_input():
    scene = mujoco.MjSpec()
    with pytest.raises(ValueError, match="pos"):
        gen3.attach_gen3(scene, pos=(0.0, np.nan, 0.0))
    with pytest.raises(ValueError, match="quat"):
        gen3.attach_gen3(scene, quat=(0.0, 0.0, 0.0, 0.0))
    model = gen3.load_gen3_model()
    with pytest.raises(ValueError, match="keyframe"):
        gen3.apply_keyframe(model, mujoco.MjData(model), "candle")
    with pytest.raises(ValueError, match="q must have shape"):
        gen3_flange_pose(np.zeros(6))


def test_attach_without_prefix_equals_prefixed_attach_and_stays_quiet():
    def scene_with_box() -> mujoco.MjSpec:
        scene = mujoco.MjSpec()
        box = scene.worldbody.add_body(name="box", pos=[1.0, 0.0, 0.1])
        box.add_freejoint()
        box.add_geom(size=[0.02, 0, 0])
        return scene

    # Reference: MuJoCo's own attach with a prefix (an empty one would make MuJoCo warn and write a log file).
    reference = scene_with_box()
    gen3.attach_gen3(reference, pos=(0.1, 0.2, 0.7), prefix="p/")
    expected = reference.compile()
    scene = scene_with_box()
    gen3.attach_gen3(scene, pos=(0.1, 0.2, 0.7))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = scene.compile()

    def names(m: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
        return [mujoco.mj_id2name(m, obj, i) for i in range(count)]

    for obj, count in [
        (mujoco.mjtObj.mjOBJ_BODY, model.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, model.njnt),
        (mujoco.mjtObj.mjOBJ_GEOM, model.ngeom),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu),
        (mujoco.mjtObj.mjOBJ_TENDON, model.ntendon),
        (mujoco.mjtObj.mjOBJ_KEY, model.nkey),
    ]:
        stripped = [n.removeprefix("p/") if n else n for n in names(expected, obj, count)]
        assert names(model, obj, count) == stripped
    for field in dir(expected):
        value = getattr(expected, field)
        if field.startswith(("_", "name")) or not isinstance(value, np.ndarray):
            continue
        np.testing.assert_array_equal(getattr(model, field), value, err_msg=field)
    reloaded = mujoco.MjModel.from_xml_string(scene.to_xml())
    assert reloaded.nq == model.nq and reloaded.ntendon == model.ntendon
