"""The dispatcher executes task chains: chain plans (validation, plan files), a length-2 chain run by the skills
in the chain env (the standing mop fetched and put back, a hand-over), the pour's layout for any yaw, and the
``rollout --chain`` / ``execute`` argument checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robosubtask_cli.main import main
from robosubtask_env.env import RoboSubtaskEnv
from skills.dmp_orientation import quat_from_rotvec
from skills.executor import execute_plan
from skills.plan import PlanError, chain_plan
from skills.primitives.pour_pose import pour_direction, tilt_turn

CHAIN = "cleaning(dirt_left); pick_give(box)"


def test_a_chain_plan_concatenates_its_tasks_sequences_and_round_trips() -> None:
    plan = chain_plan(CHAIN)
    assert plan.task == "chain"
    assert plan.steps == ("reach", "wipe", "retract", "reach", "pick", "give", "retract")
    again = chain_plan(plan.to_dict()["chain"], steps=plan.to_dict()["steps"])
    assert again.steps == plan.steps and str(again.chain) == str(plan.chain)


def test_a_chain_plan_names_what_is_wrong() -> None:
    with pytest.raises(PlanError, match="unknown instance 'purple_cup'"):
        chain_plan("pick_pour(green_bottle, purple_cup, blue_coaster)")
    with pytest.raises(PlanError, match="must be a coaster"):
        chain_plan("pick_place(syrup, red_cup)")
    with pytest.raises(PlanError, match="1 to 4 tasks"):
        chain_plan([])
    with pytest.raises(
        PlanError, match=r"step 4: .* pick here \(task 1 \(pick_give\(box\)\)\), the steps give give"
    ):
        chain_plan(CHAIN, steps=["reach", "wipe", "retract", "reach", "give", "retract"])


def test_the_single_tasks_pour_layouts_are_unchanged() -> None:
    """yaw 0 and pi are today's +y and -y sides: the tilt about +x and its mirror about -x."""
    rel = np.array([0.9, 0.05, -0.02])
    for yaw, side in ((0.0, 1.0), (np.pi, -1.0)):
        np.testing.assert_allclose(pour_direction(yaw), [0.0, side, 0.0], atol=1e-12)
        want = quat_from_rotvec(rel * np.array([side, side, 1.0]))
        got = tilt_turn(rel, yaw)
        assert min(np.abs(got - want).max(), np.abs(got + want).max()) < 1e-12


@pytest.fixture(scope="module")
def chain_run():
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    start = env.reset(seed=0, options={"chain": CHAIN})[0]["objects"]["mop"].copy()
    result = execute_plan(env, chain_plan(CHAIN), seed=0, perception="ground_truth")
    yield env, result, start
    env.close()


def test_a_length_2_chain_executes_and_the_chain_env_judges_it_a_success(chain_run) -> None:
    env, result, mop_start = chain_run
    assert result.failure is None and result.success, result.failure
    # the steps were bound to the chain's instances, from the episode's spec
    assert env.spec_task.bindings[1].object == "mop" and env.spec_task.bindings[1].target == "dirt_left"
    assert env.spec_task.bindings[4].object == "box"
    tasks = result.predicates["tasks"]
    assert tasks[0]["cleaned"] and tasks[0]["mop_returned"] and tasks[1]["held_by_human"]
    assert result.predicates["side_effects"] == []
    # the mop was really carried (picked by friction from where it stood) and is back within 5 cm, upright
    mop = env.data.xpos[env.index.bodies["mop"]]
    assert np.linalg.norm(mop[:2] - mop_start[:2]) < 0.05
    assert "wipe" in result.step_labels and json.dumps(result.to_dict())


def test_execute_refuses_a_chain_plan_file_with_an_unknown_instance(tmp_path, capsys) -> None:
    path = tmp_path / "plan.json"
    path.write_text(json.dumps({"chain": [{"task": "pick_give", "object": "green_box"}]}))
    assert main(["execute", str(path), "--perception", "ground_truth"]) == 2
    err = capsys.readouterr().err
    assert "unknown instance 'green_box'" in err and "plan.json" in err


def test_rollout_needs_one_of_task_or_chain_and_a_chain_length_of_1_to_4(capsys) -> None:
    assert main(["rollout", "--chain", "5", "--episodes", "1"]) == 2
    assert "--chain must be 1 to 4" in capsys.readouterr().err
    assert main(["rollout", "--episodes", "1"]) == 2
    assert main(["rollout", "--task", "pick_place", "--chain", "1"]) == 2
    assert "either --task or --chain" in capsys.readouterr().err


def test_a_free_layouts_pour_yaw_is_reachable_clear_and_does_not_tilt_towards_the_base() -> None:
    from skills.primitives import ExecutionContext, GroundTruthGoals
    from skills.primitives.pour_pose import MIN_GAP, _sweep_gap, choose_pour_yaw, pour_poses
    from skills.reachability import reachable

    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    try:
        for seed in range(3):
            obs, info = env.reset(seed=seed)
            ctx = ExecutionContext(env=env, goals=GroundTruthGoals(), obs=obs, info=info, max_steps=10)
            ctx.memory.free_layout = True
            for cup_role in ("red_cup", "yellow_bowl"):
                cup = ctx.goals.locate(ctx, cup_role)
                yaw = choose_pour_yaw(ctx, "green_bottle", cup)
                assert all(reachable(p, q).reachable for p, q in pour_poses(ctx, "green_bottle", cup, yaw))
                assert _sweep_gap(ctx, "green_bottle", cup, yaw) >= MIN_GAP
                outward = cup.position[:2] / np.linalg.norm(cup.position[:2])
                assert pour_direction(yaw)[:2] @ outward < 0.5, (seed, cup_role, np.degrees(yaw))
    finally:
        env.close()
