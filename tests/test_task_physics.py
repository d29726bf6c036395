"""Physics earns every success: friction grasps, a real pour, a real wipe, a hand-over (scripted IK motions)."""

from __future__ import annotations

import numpy as np
import pytest

from robosubtask_env.catalog import get_kind
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.scripted import go_home, move, rotate_world, side, top_down


def grasp_point_in_gripper(env: RoboSubtaskEnv, role: str, height: float) -> np.ndarray:
    """The object's point at ``height`` above its base, in the pinch-site frame."""
    data, index = env.data, env.index
    body = index.bodies[role]
    point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ [0.0, 0.0, height]
    rot = data.site_xmat[index.pinch_site].reshape(3, 3)
    return rot.T @ (point - data.site_xpos[index.pinch_site])


def pick(env: RoboSubtaskEnv, obs, role: str):
    """Grasp ``role`` the way its catalogue entry says (top or side), return (obs, info, height)."""
    kind = get_kind(env.spec_task.objects[role])
    pos = obs["objects"][role][:3].copy()
    grasp = pos + [0.0, 0.0, kind.grasp_height]
    if kind.grasp == "side":
        quat = side(0.0)
        move(env, grasp + [-0.12, 0.0, 0.03], quat, 0.0, min_steps=10)
        move(env, grasp + [-0.12, 0.0, 0.0], quat, 0.0)
        move(env, grasp, quat, 0.0, min_steps=10)
    else:
        # Close across the object's narrow side: its local x axis for a box, any direction for a cylinder.
        yaw = 2 * np.arctan2(obs["objects"][role][6], obs["objects"][role][3])
        quat = top_down(yaw - np.pi / 2)
        move(env, grasp + [0.0, 0.0, 0.12], quat, 0.0, min_steps=10)
        move(env, grasp, quat, 0.0, min_steps=10)
    obs, info = move(env, grasp, quat, 1.0, min_steps=15, max_steps=15)
    return obs, info, kind.grasp_height, quat


@pytest.mark.parametrize(
    ("task", "role"), [("pick_place", "object"), ("pick_give", "object"), ("pick_pour", "source")]
)
def test_friction_grasp_holds_through_lift_and_fast_moves(task: str, role: str) -> None:
    env = RoboSubtaskEnv(task, action_mode="ee_abs")
    obs, _ = env.reset(seed=3)
    obs, info, height, quat = pick(env, obs, role)
    assert info["grasped"], "both pads must touch the object"
    before = grasp_point_in_gripper(env, role, height)
    start = obs["robot"]["ee_pos"].copy()
    obs, info = move(env, start + [0, 0, 0.20], quat, 1.0, min_steps=10)
    lifted = obs["objects"][role][2]
    assert lifted > 0.19, f"object only lifted to {lifted:.3f} m"
    top = obs["robot"]["ee_pos"].copy()
    worst = 0.0
    for offset in ([0.12, 0.15, 0.05], [0.0, 0.0, 0.0]):  # out and back at 0.5 m/s
        obs, info = move(env, top + offset, quat, 1.0, max_steps=25, speed=0.5)
        worst = max(worst, float(np.linalg.norm(grasp_point_in_gripper(env, role, height) - before)))
    assert info["grasped"]
    assert worst < 0.005, f"object moved {worst * 1000:.1f} mm in the grasp"
    # No weld anywhere for the robot: the only equality constraints are the finger coupling and the human's.
    names = [env.model.equality(i).name for i in range(env.model.neq)]
    assert set(names) <= {"finger_coupling", "human_grasp"}


def test_mop_is_held_by_friction_from_reset() -> None:
    env = RoboSubtaskEnv("cleaning", action_mode="ee_abs")
    obs, info = env.reset(seed=0)
    assert info["grasped"]
    height = get_kind("mop").grasp_height
    before = grasp_point_in_gripper(env, "mop", height)
    quat = obs["robot"]["ee_quat"]
    start = obs["robot"]["ee_pos"].copy()
    for offset in ([0.12, 0.15, 0.05], [0.0, 0.0, 0.0]):  # out and back at 0.5 m/s
        obs, info = move(env, start + offset, quat, 1.0, max_steps=25, speed=0.5)
    moved = float(np.linalg.norm(grasp_point_in_gripper(env, "mop", height) - before))
    assert info["grasped"] and moved < 0.005, f"mop moved {moved * 1000:.1f} mm in the grasp"


def test_opening_the_gripper_drops_the_object() -> None:
    env = RoboSubtaskEnv("pick_place", action_mode="ee_abs")
    obs, _ = env.reset(seed=3)
    obs, info, _, quat = pick(env, obs, "object")
    obs, info = move(env, obs["robot"]["ee_pos"] + [0, 0, 0.15], quat, 1.0, min_steps=10)
    assert obs["objects"]["object"][2] > 0.1
    for _ in range(20):
        obs, _, _, _, info = env.step(np.concatenate([obs["robot"]["ee_pos"], quat, [0.0]]))
    assert obs["objects"]["object"][2] < 0.02 and not info["grasped"]


def test_pour_moves_particles_into_the_cup() -> None:
    env = RoboSubtaskEnv("pick_pour", action_mode="ee_abs")
    obs, info = env.reset(seed=0)
    assert info["fraction_in_source"] == 1.0 and info["fraction_in_target"] == 0.0
    obs, info, _, quat = pick(env, obs, "source")
    assert info["grasped"]
    src, cup = obs["objects"]["source"][:3], obs["objects"]["target"][:3]
    toward = 1.0 if src[1] > cup[1] else -1.0
    pivot = cup + [0.0, toward * 0.09, 0.20]
    move(env, obs["robot"]["ee_pos"] + [0, 0, 0.15], quat, 1.0, min_steps=10)
    move(env, pivot, quat, 1.0, min_steps=10)
    angle = toward * np.deg2rad(120)
    for k in range(1, 31):  # roll the wrist about the tool axis
        move(env, pivot, rotate_world(quat, [1, 0, 0], angle * k / 30), 1.0, max_steps=1)
    obs, info = move(env, pivot, rotate_world(quat, [1, 0, 0], angle), 1.0, min_steps=30, max_steps=30)
    assert info["fraction_in_target"] >= 0.7, info
    assert info["fraction_spilled"] <= 0.15, info


def test_holding_still_does_not_pour() -> None:
    env = RoboSubtaskEnv("pick_pour", action_mode="ee_abs")
    obs, info = env.reset(seed=0)
    obs, info, _, quat = pick(env, obs, "source")
    obs, info = move(env, obs["robot"]["ee_pos"] + [0, 0, 0.15], quat, 1.0, min_steps=20)
    assert info["fraction_in_source"] == 1.0 and info["fraction_in_target"] == 0.0


def wipe(env: RoboSubtaskEnv, obs, press: float) -> dict:
    """Zig-zag strokes along the gripper's closing axis (world y here), so the head's drag twists the handle
    against the pads' faces rather than against their weak torsional friction."""
    dirt = env.data.mocap_pos[env.index.dirt_mocap]
    centre = dirt.mean(axis=0)
    quat = obs["robot"]["ee_quat"]
    height = get_kind("mop").grasp_height - press  # pinch height that puts the head on the table
    info = {}
    move(env, [centre[0] - 0.05, centre[1] - 0.12, height + 0.05], quat, 1.0, min_steps=10)
    for dx in (-0.05, 0.05):
        move(env, [centre[0] + dx, centre[1] - 0.12, height], quat, 1.0, max_steps=20)
        _, info = move(env, [centre[0] + dx, centre[1] + 0.12, height], quat, 1.0, max_steps=25)
        move(env, [centre[0] + dx, centre[1] + 0.12, height + 0.03], quat, 1.0, max_steps=20)
    move(env, [centre[0], centre[1], height + 0.1], quat, 1.0, min_steps=10)
    _, info = go_home(env, gripper=1.0)
    return info


def test_wiping_clears_the_dirt_and_hovering_does_not() -> None:
    env = RoboSubtaskEnv("cleaning", action_mode="ee_abs")
    obs, info = env.reset(seed=0)
    assert info["fraction_cleared"] == 0.0
    info = wipe(env, obs, press=-0.03)  # 3 cm above the table: no contact, nothing cleared
    assert info["fraction_cleared"] == 0.0
    info = wipe(env, obs, press=0.005)
    assert info["fraction_cleared"] >= 0.9, info
    assert info["grasped"] and info["success"], info


def test_hand_over_to_the_human() -> None:
    env = RoboSubtaskEnv("pick_give", action_mode="ee_abs")
    obs, info = env.reset(seed=3)
    obs, info, height, quat = pick(env, obs, "object")
    assert info["grasped"]
    hand = env.data.site_xpos[env.index.hand_grasp_site].copy()
    move(env, obs["robot"]["ee_pos"] + [0, 0, 0.15], quat, 1.0, min_steps=10)
    # Closed and in the hand's zone: the human waits for the robot to open.
    obs, info = move(env, hand + [0, 0, height - get_kind("box").height / 2], quat, 1.0, min_steps=10)
    assert not info["held_by_human"]
    obs, info = move(env, obs["robot"]["ee_pos"], quat, 0.0, min_steps=15, max_steps=15)
    back = obs["robot"]["ee_pos"] + [0.0, 0.12, 0.05]
    move(env, back, quat, 0.0, min_steps=10)
    _, info = go_home(env)
    assert info["held_by_human"] and info["retracted"] and info["success"], info
    assert env.data.xpos[env.index.bodies["object"]][2] > 0.15  # still in the air, in the human's hand
