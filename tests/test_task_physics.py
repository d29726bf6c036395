"""Physics earns every success: friction grasps, a real pour, a real wipe, a hand-over (scripted IK motions)."""

from __future__ import annotations

import numpy as np
import pytest

from robosubtask_cli.grasp_bench import GRASP_OBJECTS, measure_slip
from robosubtask_env.catalog import get_kind
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.scripted import go_ready, grasp_point_in_gripper, move, pick, pour, wipe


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
    assert worst < 0.0005, f"object moved {worst * 1000:.2f} mm in the grasp"  # 2.7-5.3 mm before issue 13
    # No weld anywhere for the robot: the only equality constraints are the finger coupling and the human's.
    names = [env.model.equality(i).name for i in range(env.model.neq)]
    assert set(names) <= {"finger_coupling", "human_grasp"}


# Seeds 3 and 8: the layouts that slipped most before, in the pour roll (3) and in the transport (8).
@pytest.mark.parametrize("seed", [3, 8])
@pytest.mark.parametrize("kind", sorted(GRASP_OBJECTS))
def test_standard_motion_slip_below_goal(kind: str, seed: int) -> None:
    """Lift 20 cm, out and back at 0.5 m/s, a 90 deg pour roll: after the motion the grasp point is within the
    issue's 0.5 mm of where it was in the pinch frame, at every sample of the motion too, and it creeps at most
    the issue's 0.2 mm per second of transport (before issue 13: up to 9 mm and 3 mm/s; seeds 0-9 now: at most
    0.38 mm and 0.10 mm/s)."""
    result = measure_slip(kind, seed)
    assert result.grasped, "both pads must still touch the object"
    assert result.after_roll_mm <= 0.5, f"{kind} moved {result.after_roll_mm:.2f} mm in the grasp"
    assert result.max_mm <= 0.5, f"{kind} moved up to {result.max_mm:.2f} mm during the motion"
    assert result.creep_mm_per_s <= 0.2, f"{kind} crept {result.creep_mm_per_s:.3f} mm/s"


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
    obs, info = pour(env, obs, quat)
    assert info["fraction_in_target"] >= 0.7, info
    assert info["fraction_spilled"] <= 0.15, info


def test_holding_still_does_not_pour() -> None:
    env = RoboSubtaskEnv("pick_pour", action_mode="ee_abs")
    obs, info = env.reset(seed=0)
    obs, info, _, quat = pick(env, obs, "source")
    obs, info = move(env, obs["robot"]["ee_pos"] + [0, 0, 0.15], quat, 1.0, min_steps=20)
    assert info["fraction_in_source"] == 1.0 and info["fraction_in_target"] == 0.0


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
    _, info = go_ready(env)
    assert info["held_by_human"] and info["retracted"] and info["success"], info
    assert env.data.xpos[env.index.bodies["object"]][2] > 0.15  # still in the air, in the human's hand
