"""The grounding catalogue: the chain scene's file is what the scene spec says, and bad data is refused."""

from __future__ import annotations

import json

import pytest

from robosubtask_env.chain import TASK_ARGS
from robosubtask_env.tasks.chain_scene import CHAIN_SCENE
from skills.grounding import Catalogue, default_catalogue
from skills.grounding.catalogue import CHAIN_SCENE_FILE
from skills.scene_catalogue import catalogue_of


def test_chain_scene_file_matches_the_spec():
    built = catalogue_of(CHAIN_SCENE)
    assert default_catalogue() == built, (
        f"{CHAIN_SCENE_FILE} is out of date; write json.dumps(catalogue_of(CHAIN_SCENE).to_dict(), indent=1)"
    )


def test_catalogue_knows_every_task_argument_and_the_patch_sides():
    cat = default_catalogue()
    assert set(cat.task_args) == set(TASK_ARGS)
    assert cat.of("dirt_left").side == 0 and cat.of("dirt_right").side == 1
    assert set(cat.options("pick_place", "target")) == {"white_coaster", "pink_coaster", "blue_coaster"}
    assert cat.of("teal_bottle").family == cat.of("green_bottle").family == "bottle"


def test_catalogue_round_trips_and_refuses_bad_data():
    cat = default_catalogue()
    assert Catalogue.from_dict(json.loads(json.dumps(cat.to_dict()))) == cat
    with pytest.raises(ValueError, match="not a grounding catalogue"):
        Catalogue.from_dict({"instances": []})
    data = cat.to_dict()
    data["allowed"]["pick_give.object"] = ["unicorn"]
    with pytest.raises(ValueError, match="unknown instance"):
        Catalogue.from_dict(data)
    with pytest.raises(KeyError, match="unknown instance"):
        cat.of("unicorn")
    with pytest.raises(ValueError, match="unknown task"):
        cat.args_of("juggle")
