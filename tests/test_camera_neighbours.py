"""The camera's neighbours in a free layout (:meth:`skills.primitives.goals.CameraGoals._note_neighbours`): what a
view shows inside a located container's footprint is its contents (chain seed 1: a bowl of poured liquid read as
the mop), and a sighting replaces one seen nearer its view's middle only from as near (chain seed 13: the mop seen
17 cm off a later view's middle was put 5 cm from where it stood)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from skills.primitives.goals import CameraGoals
from skills.primitives.memory import ObjectEstimate, SkillMemory

#: The chain scene's objects (its coasters are markers: never neighbours, though views are centred on them).
OBJECTS = {"yellow_bowl": "bowl", "mop": "mop", "box": "box"}
BOWL = np.array([0.33, 0.475, 0.0])


class Resolver(SimpleNamespace):
    """The camera resolver's parts the neighbours use: a detector that reports ``sightings`` (role -> world
    position; positions are world ones here, :meth:`_to_world` keeps them)."""

    def _to_world(self, ctx, position):
        return np.asarray(position, dtype=float)

    def _base_pose(self, ctx):
        return None

    sightings = CameraGoals.sightings


def _resolver(sightings: dict[str, list[float]], centred: list[float]) -> Resolver:
    detector = SimpleNamespace(
        detect=lambda frame, role, pose: (
            None if role not in sightings else SimpleNamespace(position=np.array(sightings[role]))
        )
    )
    return Resolver(
        detector=detector, last_detection=SimpleNamespace(position=np.array(centred)), source="camera"
    )


def _ctx(ee: list[float]) -> SimpleNamespace:
    memory = SkillMemory(free_layout=True)
    memory.estimates["yellow_bowl"] = ObjectEstimate("yellow_bowl", BOWL.copy(), None, "camera")
    return SimpleNamespace(
        env=SimpleNamespace(spec_task=SimpleNamespace(objects=OBJECTS)), memory=memory, ee_pos=np.array(ee)
    )


def _note(ctx, sightings: dict[str, list[float]], role: str, centred: list[float]) -> None:
    CameraGoals._note_neighbours(_resolver(sightings, centred), ctx, role, None)


def test_a_sighting_inside_a_located_container_is_its_contents() -> None:
    ctx = _ctx([0.215, 0.313, 0.187])
    # Seed 1: from the white coaster's view the bowl's liquid read as the mop, 5.8 cm from the bowl's centre.
    _note(ctx, {"mop": [0.353, 0.421, 0.0], "box": [0.487, 0.397, 0.0]}, "white_coaster", [0.269, 0.315, 0.0])
    assert set(ctx.memory.neighbours) == {"box"}
    # The same sighting beside the bowl's rim (8 cm out, past its 7.4 cm footprint) is an object.
    _note(ctx, {"mop": [0.33, 0.395, 0.0]}, "white_coaster", [0.269, 0.315, 0.0])
    assert np.allclose(ctx.memory.neighbours["mop"].position, [0.33, 0.395, 0.0])


def test_the_view_centred_on_a_container_counts_it_before_it_is_located() -> None:
    ctx = _ctx([0.33, 0.42, 0.3])
    del ctx.memory.estimates["yellow_bowl"]
    _note(ctx, {"mop": [0.353, 0.421, 0.0]}, "yellow_bowl", BOWL.tolist())
    assert ctx.memory.neighbours == {}
    _note(ctx, {"mop": [0.353, 0.421, 0.0]}, "box", [0.5, 0.1, 0.0])  # a box is no container
    assert "mop" in ctx.memory.neighbours


def test_a_sighting_replaces_one_seen_nearer_only_from_as_near() -> None:
    ctx = _ctx([0.31, -0.034, 0.277])  # seed 13: the red cup's view, 15.8 cm from the mop's sighting
    _note(ctx, {"mop": [0.404, 0.093, 0.0]}, "box", [0.31, -0.034, 0.0])
    ctx.ee_pos = np.array([0.523, 0.311, 0.342])  # the teal bottle's view, 17.2 cm from its own sighting
    _note(ctx, {"mop": [0.455, 0.153, 0.0]}, "box", [0.523, 0.311, 0.0])
    assert np.allclose(ctx.memory.neighbours["mop"].position, [0.404, 0.093, 0.0])
    ctx.ee_pos = np.array([0.40, 0.10, 0.3])  # a view right above it: replaces
    _note(ctx, {"mop": [0.408, 0.128, 0.0]}, "box", [0.40, 0.10, 0.0])
    assert np.allclose(ctx.memory.neighbours["mop"].position, [0.408, 0.128, 0.0])
    assert ctx.memory.neighbour_range["mop"] < 0.03


def test_moving_an_object_forgets_its_sightings_and_their_range() -> None:
    ctx = _ctx([0.31, -0.034, 0.277])
    _note(ctx, {"mop": [0.404, 0.093, 0.0], "box": [0.3, -0.2, 0.0]}, "white_coaster", [0.31, -0.034, 0.0])
    ctx.memory.moved("mop", None)
    assert set(ctx.memory.neighbours) == set(ctx.memory.neighbour_range) == {"box"}
    ctx.ee_pos = np.array([0.9, 0.5, 0.3])  # a far view sees it again after the move: it counts
    _note(ctx, {"mop": [0.7, 0.3, 0.0]}, "white_coaster", [0.9, 0.5, 0.0])
    assert np.allclose(ctx.memory.neighbours["mop"].position, [0.7, 0.3, 0.0])
