"""Task chains as data (robosubtask_env.chain): parsing, validation errors, labels, bindings, random draws."""

from __future__ import annotations

import numpy as np
import pytest

from robosubtask_env.chain import (
    MAX_TASKS,
    Chain,
    ChainError,
    SceneInstances,
    chain_bindings,
    parse_chain,
    random_chain,
)
from robosubtask_env.subtasks import TASK_SEQUENCES
from robosubtask_env.tasks import CHAIN_SCENE
from robosubtask_env.tasks.chain_scene import SINGLE_TASKS

POUR = {"task": "pick_pour", "source": "green_bottle", "target": "red_cup", "place": "blue_coaster"}


def test_dicts_and_strings_give_the_same_chain() -> None:
    data = [POUR, {"task": "pick_give", "object": "box"}, {"task": "cleaning", "patch": "dirt_left"}]
    chain = parse_chain(data, CHAIN_SCENE)
    assert chain.as_data() == data
    text = "pick_pour(green_bottle, red_cup, blue_coaster); pick_give(object=box); cleaning(dirt_left)"
    assert parse_chain(text, CHAIN_SCENE) == chain
    assert parse_chain(str(chain), CHAIN_SCENE) == chain
    assert parse_chain(chain, CHAIN_SCENE) == chain


def test_labels_are_the_tasks_sequences_concatenated() -> None:
    chain = parse_chain("cleaning(dirt_right); pick_place(syrup, white_coaster)", CHAIN_SCENE)
    assert chain.labels == TASK_SEQUENCES["cleaning"] + TASK_SEQUENCES["pick_place"]
    assert len(chain) == 2


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ([], "1 to 4 tasks, got 0"),
        (
            [{"task": "pick_give", "object": "box"}] + [{"task": "cleaning", "patch": "dirt_left"}] * 4,
            "got 5",
        ),
        ([{"task": "juggle", "object": "box"}], "unknown task 'juggle'"),
        (["juggle(box)"], "unknown task 'juggle'"),
        ([{"object": "box"}], "no 'task' key"),
        ([{"task": "pick_place", "object": "box"}], "missing target"),
        ([{"task": "pick_give", "object": "box", "target": "red_cup"}], "extra target"),
        (["pick_give(box, red_cup)"], "too many arguments"),
        ([{"task": "pick_give", "object": "green_cup"}], "unknown instance 'green_cup'"),
        ([{**POUR, "source": "box"}], "source must be a bottle holding liquid"),
        ([{"task": "pick_place", "object": "syrup", "target": "red_cup"}], "target must be a coaster"),
        (
            [{"task": "pick_place", "object": "red_cup", "target": "white_coaster"}],
            "object must be an object",
        ),
        ([{**POUR, "target": "teal_bottle"}], "target must be a cup or bowl"),
        ([{"task": "cleaning", "patch": "white_coaster"}], "patch must be a dirt patch"),
        ([{"task": "pick_give", "object": "mop"}], "object must be an object the human can take"),
        ([42], "expected a dict"),
        (["pick_give box"], "not of the form"),
    ],
)
def test_bad_chains_are_refused_with_a_clear_message(data, message) -> None:
    with pytest.raises(ChainError, match=message):
        parse_chain(data, CHAIN_SCENE)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("pick_place(syrup, white_coaster); pick_place(box, white_coaster)", "white_coaster already holds"),
        (
            "pick_pour(green_bottle, red_cup, blue_coaster); pick_pour(green_bottle, yellow_bowl, pink_coaster)",
            "green_bottle was already moved",
        ),
        ("pick_give(box); pick_give(syrup)", "hand already holds"),
        ("cleaning(dirt_left); cleaning(dirt_left)", "dirt_left was already cleaned"),
        ("pick_give(syrup); pick_place(syrup, pink_coaster)", "syrup was already moved"),
    ],
)
def test_impossible_chains_are_refused(text, message) -> None:
    with pytest.raises(ChainError, match=message):
        parse_chain(text, CHAIN_SCENE)


def test_the_scene_roles() -> None:
    scene = SceneInstances.of(CHAIN_SCENE)
    assert set(scene.liquids) == {"green_bottle", "teal_bottle"}
    assert set(scene.pour_targets) == {"red_cup", "yellow_bowl"}
    assert set(scene.coasters) == {"white_coaster", "pink_coaster", "blue_coaster"}
    assert set(scene.patches) == {"dirt_left", "dirt_right"}
    assert scene.mop == "mop" and "mop" not in scene.placeable


def test_bindings_name_the_chains_instances() -> None:
    chain = parse_chain([POUR, "cleaning(dirt_right)"], CHAIN_SCENE)
    bindings = chain_bindings(chain, CHAIN_SCENE, SINGLE_TASKS)
    assert len(bindings) == len(chain.labels)
    assert bindings[0].object == "green_bottle" and set(bindings[0].scan) == {"red_cup", "blue_coaster"}
    assert (bindings[3].object, bindings[3].target) == ("green_bottle", "red_cup")  # pour
    assert (bindings[5].object, bindings[5].target) == ("green_bottle", "blue_coaster")  # place
    assert (bindings[8].object, bindings[8].target) == ("mop", "dirt_right")  # wipe


@pytest.mark.parametrize("length", range(1, MAX_TASKS + 1))
def test_random_chains_are_valid_and_seeded(length: int) -> None:
    seen = set()
    for seed in range(30):
        chain = random_chain(CHAIN_SCENE, length, np.random.default_rng(seed))
        assert len(chain) == length and parse_chain(chain.as_data(), CHAIN_SCENE) == chain
        assert random_chain(CHAIN_SCENE, length, np.random.default_rng(seed)) == chain
        seen.update(t.task for t in chain.tasks)
    assert seen == set(TASK_SEQUENCES)


@pytest.mark.parametrize("length", [0, 5])
def test_random_chain_length_is_checked(length: int) -> None:
    with pytest.raises(ChainError, match="1 to 4 tasks"):
        random_chain(CHAIN_SCENE, length, np.random.default_rng(0))


def test_a_chain_object_is_plain_data() -> None:
    chain = parse_chain("pick_give(teal_bottle)", CHAIN_SCENE)
    assert isinstance(chain, Chain) and chain.tasks[0].moved == "teal_bottle"
    assert chain.as_data() == [{"task": "pick_give", "object": "teal_bottle"}]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"particles": 5}, "either particles"),
        ({"liquids": {"purple_jug": 5}}, "'purple_jug' .* is not an object role"),
        ({"givable": ("red_carpet",)}, "'red_carpet' .* is not an object role"),
        ({"dirt_patches": {"dirt_middle": 8}}, "dirt patch 'dirt_middle' is not a marker role"),
        ({"start_episode": None}, "no sub-task sequence"),
    ],
)
def test_a_scene_spec_with_inconsistent_instances_is_refused(change, message) -> None:
    from dataclasses import replace

    with pytest.raises(ValueError, match=message):
        replace(CHAIN_SCENE, **change)


def test_per_instance_parts_of_the_chain_scene() -> None:
    sets = CHAIN_SCENE.particle_sets()
    assert [(s.role, s.prefix, s.count) for s in sets] == [
        ("green_bottle", "green_bottle_particle", 20),
        ("teal_bottle", "teal_bottle_particle", 20),
    ]
    patches = CHAIN_SCENE.dirt_sets()
    assert [(p.role, p.start, p.count) for p in patches] == [("dirt_left", 0, 8), ("dirt_right", 8, 8)]
    assert CHAIN_SCENE.hand_welds()["syrup"] == "human_grasp_syrup" and len(CHAIN_SCENE.hand_welds()) == 4


def test_single_task_scenes_keep_their_part_names() -> None:
    from robosubtask_env.tasks import CLEANING, PICK_GIVE, PICK_POUR

    assert PICK_POUR.particle_sets() == (("source", "particle", 20),)
    assert CLEANING.dirt_sets() == (("dirt", "dirt", 8, 0),) and "dirt" not in CLEANING.observed_markers
    assert PICK_GIVE.hand_welds() == {"object": "human_grasp"} and PICK_POUR.hand_welds() == {}
