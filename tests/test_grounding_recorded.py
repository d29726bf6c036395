"""Grounding on recorded chain demonstrations (160 x 120 frames of ``generate --chains 1-4 --no-augment``: the
``*_heldout`` ones of ``--per-task 3 --seed 7 --variation heldout`` but chain1_0002_heldout, which is of
``--per-task 4 --seed 22 --variation heldout``; ``chval_*`` / ``chvalh_*`` of the chain validation set (seed
101, default / heldout), ``fin_*`` of ``--per-task 2 --seed 23``, ``meas_*`` of ``--per-task 4 --seed 22``
(default and heldout), ``s31_*`` of ``--per-task 2 --seed 31 --variation heldout``; each fixture's
``meta`` names its source; the frames grounding reads kept in tests/fixtures/grounding/ by its make.py; ``bench*_*``:
a demonstration of ``benchmark --chain L --episodes 50 --seed 0``, its decoded labels and spans): the cases main's
grounding got wrong or left unsettled. Also the rules behind them on label images."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from recorded_grounding import ground_fixture

from robosubtask_vision import table_surface
from skills.grounding import default_catalogue
from skills.grounding.colours import ColourClasses
from skills.grounding.inventory import components
from skills.grounding.table import find_table


def test_a_white_coaster_on_a_dark_table_and_a_box_beside_a_coasters_rim():
    # chain4_0001_heldout: a dark brown table under a dim light (the white coaster is seen at value ~140, below
    # the bright-white threshold; main read the syrup's white coaster as the pink one nearest it), and the box
    # put on the blue coaster whose rim's purple fringe was a second "box" gone (main: unsettled).
    tasks, got = ground_fixture("chain4_0001_heldout")
    assert [t["args"] for t in tasks] == [
        {"object": "syrup", "target": "white_coaster"},
        {"object": "box", "target": "blue_coaster"},
    ]
    assert got.settled, [t.unsettled for t in got.tasks]
    assert [t.args for t in got.tasks] == [t["args"] for t in tasks]


def test_the_box_is_not_doubled_by_the_pink_coasters_rim():
    # chain3_0002_heldout: the pink coaster's blended rim labelled box-purple counted as a second box (main:
    # "2 candidates of the colour of box", unsettled).
    tasks, got = ground_fixture("chain3_0002_heldout")
    assert got.settled, [t.unsettled for t in got.tasks]
    assert got.tasks[0].args == tasks[0]["args"] == {"object": "box", "target": "white_coaster"}


@pytest.mark.parametrize("name", ["chain3_0001_heldout", "chain4_0002_heldout"])
def test_the_wiped_patch_on_heldout_tables(name):
    # chain3_0001_heldout: a brown table of the dirt's own hue, too dark for the spots to be darker (they are
    # more saturated); chain4_0002_heldout: a green table whose far patch's one-pixel spots take a hue blended
    # with the table's. Main: "no patch lost its spots" / "several patches lost their spots".
    tasks, got = ground_fixture(name)
    assert [t["task"] for t in tasks] == ["cleaning", "cleaning"]
    assert got.settled, [t.unsettled for t in got.tasks]
    assert [t.args for t in got.tasks] == [t["args"] for t in tasks]
    assert {t.args["patch"] for t in got.tasks} == {"dirt_left", "dirt_right"}


def test_dirt_on_a_lamp_lit_dark_table():
    # chain1_0002_heldout: a dark green table (median value 65) lit to ~175 in its middle, where the spots are
    # seen at 90-116: darker than the table there, not than its median (main: "no patch lost its spots").
    tasks, got = ground_fixture("chain1_0002_heldout")
    assert got.settled, [t.unsettled for t in got.tasks]
    assert got.tasks[0].args == tasks[0]["args"] == {"patch": "dirt_left"}


def _scene(table_rgb: tuple[int, int, int]) -> np.ndarray:
    frame = np.zeros((120, 160, 3), np.uint8)
    frame[30:, :] = table_rgb
    return frame


@pytest.mark.parametrize(
    "table_rgb, white", [((42, 30, 20), (140, 140, 140)), ((200, 180, 150), (242, 242, 242))]
)
def test_white_is_told_from_the_table_under_any_light(table_rgb, white):
    classes = ColourClasses(default_catalogue())
    frame = _scene(table_rgb)
    frame[70:76, 70:82] = white
    frame[0:20, :] = (60, 60, 60)  # a grey wall above a dark table is brighter than it, but no white
    table = find_table(frame)
    labels = classes.labels(frame, table)
    w = classes.class_of["white_coaster"]
    assert np.all(labels[70:76, 70:82] == w)
    assert not np.any(labels[:20] == w)
    assert not np.any(labels[40:60, 10:50] == w)


def test_a_discs_fringe_is_no_object_but_a_coaster_behind_a_bottle_is_a_coaster():
    classes = ColourClasses(default_catalogue())
    frame = _scene((200, 180, 150))
    table = find_table(frame)
    box, pink, syrup = (classes.class_of[n] for n in ("box", "pink_coaster", "syrup"))
    labels = np.full((120, 160), -1, np.int8)
    labels[60:68, 40:54] = box  # a ring of box-purple around a pink disc (its blended rim) ...
    labels[61:67, 41:53] = pink
    labels[80:96, 100:108] = box  # ... and the box itself
    labels[60:68, 100:114] = pink  # a pink coaster seen only around a syrup bottle's foot
    labels[61:67, 101:113] = syrup
    assert [c.centre for c in components(labels, box, table, classes.discs)] == [(103.5, 87.5)]
    assert len(components(labels, box, table)) == 2  # without the discs named, both (scene_check's count)
    assert len(components(labels, pink, table, classes.discs)) == 2  # the disc and the rim around the syrup


@pytest.mark.parametrize(
    "name, task, why",
    [
        # A fragment of the teal bottle's colour on the lying green bottle (its highlight) flickers: main
        # "several candidates left their places (teal_bottle, teal_bottle)".
        ("chval_chain1_0002", 0, "a fragment beside the whole one"),
        # The teal bottle put on the pink coaster in front of the syrup, which it hides: main "(teal_bottle,
        # syrup)".
        ("chval_chain2_0000", 0, "a candidate hidden by the moved one"),
        # The partner's wrist (its skin of the syrup's colour) changes as it takes the green bottle: main
        # "(syrup, green_bottle)".
        ("chval_chain4_0000", 0, "a fragment beside the whole one"),
        # The blue coaster's purple rim fringe, half hidden behind the red cup, covered by the box put there:
        # main "(box, box)".
        ("chval_chain4_0002", 0, "a fragment beside the whole one"),
        # The blend of the green bottle's top with the red cup behind it takes the syrup's orange: main
        # "(green_bottle, syrup)".
        ("fin_chain2_0001", 0, "a fragment beside the whole one"),
    ],
)
def test_one_object_moved_is_not_several(name, task, why):
    tasks, got = ground_fixture(name)
    arg = {"pick_place": "object", "pick_give": "object", "pick_pour": "source"}[tasks[task]["task"]]
    assert not got.tasks[task].unsettled.get(arg), (why, got.tasks[task].unsettled)
    assert got.tasks[task].args[arg] == tasks[task]["args"][arg]


def _labelled(*parts: tuple[int, slice, slice]) -> np.ndarray:
    labels = np.full((120, 160), -1, np.int8)
    for cls, ys, xs in parts:
        labels[ys, xs] = cls
    return labels


def test_left_places_explains_the_extra_changes_by_the_one_moved():
    from skills.grounding.moved import left_places

    classes = ColourClasses(default_catalogue())
    table = find_table(_scene((200, 180, 150)))
    teal, syrup = classes.class_of["teal_bottle"], classes.class_of["syrup"]
    keep_larger = lambda cands: cands  # noqa: E731 (no family variants here)
    at_colour = lambda c: classes.classes[c.cls].sat  # noqa: E731
    start = _labelled((teal, slice(60, 80), slice(40, 48)), (syrup, slice(60, 80), slice(90, 98)))
    cands = [c for cls in (teal, syrup) for c in components(start, cls, table)]
    # The teal bottle carried away and put down in front of the syrup: the syrup's pixels show teal.
    hidden = _labelled((teal, slice(62, 82), slice(88, 100)))
    assert [cands[i].cls for i in left_places(cands, hidden, classes, keep_larger, at_colour)] == [teal]
    # Both gone and nothing of either seen where they stood: two objects left, the rules do not decide.
    empty = _labelled()
    assert len(left_places(cands, empty, classes, keep_larger, at_colour)) == 2
    # A small teal fragment (a highlight) beside the whole syrup bottle: the whole one moved.
    start = _labelled((teal, slice(60, 64), slice(40, 43)), (syrup, slice(60, 80), slice(90, 98)))
    start[60:80, 20:28] = teal  # the teal bottle itself, standing still
    cands = [c for cls in (teal, syrup) for c in components(start, cls, table)]
    still = _labelled((teal, slice(60, 80), slice(20, 28)))
    gone = left_places(cands, still, classes, keep_larger, at_colour)
    assert [cands[i].cls for i in gone] == [syrup]


def test_the_syrups_pixels_taken_for_dirt_at_the_end_stay_the_syrups():
    # benchmark chain-1 seed 24: the syrup stands still while the teal bottle is given; at the task's end 25 of its
    # 48 pixels pass the dirt spot test (none at the start), so it "left its place" beside the teal bottle
    tasks, got = ground_fixture("bench1_24")
    assert got.settled, [t.unsettled for t in got.tasks]
    assert got.tasks[0].args == tasks[0]["args"] == {"object": "teal_bottle"}


def test_new_dirt_spots_are_kept_pixels_only_of_a_dirt_coloured_object():
    from skills.grounding.moved import left_places

    classes = ColourClasses(default_catalogue())
    table = find_table(_scene((200, 180, 150)))
    teal, syrup = classes.class_of["teal_bottle"], classes.class_of["syrup"]
    keep_larger = lambda cands: cands  # noqa: E731
    at_colour = lambda c: classes.classes[c.cls].sat  # noqa: E731
    start = _labelled((teal, slice(60, 80), slice(40, 48)), (syrup, slice(60, 80), slice(90, 98)))
    cands = [c for cls in (teal, syrup) for c in components(start, cls, table)]
    # the teal bottle taken; the syrup's lower part now labelled none, dirt spots that were none at the start
    end = _labelled((syrup, slice(60, 68), slice(90, 98)))
    spots = np.zeros(end.shape, bool)
    spots[68:80, 90:98] = True
    assert len(left_places(cands, end, classes, keep_larger, at_colour)) == 2
    gone = left_places(cands, end, classes, keep_larger, at_colour, spots)
    assert [cands[i].cls for i in gone] == [teal]
    # new spots where the teal bottle stood do not keep it (no teal pixel is of the dirt's colour)
    spots[60:80, 40:48] = True
    gone = left_places(cands, end, classes, keep_larger, at_colour, spots)
    assert [cands[i].cls for i in gone] == [teal]


def test_the_mops_white_handle_is_no_second_white_coaster():
    # meas_chain4_0000 (B default, seed 22): the mop's upright handle, lit, shows white pixels scattered along
    # it that close into a component half a coaster's size, beside the white coaster the teal bottle is put on
    # (main: "2 candidates of the colour of white_coaster", the place unsettled).
    tasks, got = ground_fixture("meas_chain4_0000")
    assert tasks[0]["args"]["place"] == "white_coaster"
    assert got.settled, [t.unsettled for t in got.tasks]
    assert got.tasks[0].args == tasks[0]["args"]


def test_a_sparse_disc_component_beside_a_solid_one_is_none_but_alone_it_stays():
    classes = ColourClasses(default_catalogue())
    table = find_table(_scene((200, 180, 150)))
    white = classes.class_of["white_coaster"]
    solid = _labelled((white, slice(60, 68), slice(40, 54)))
    sparse = _labelled((white, slice(80, 96, 2), slice(100, 110, 2)))  # a quarter of its closed area
    both = np.where(sparse >= 0, sparse, solid)
    assert [c.centre for c in components(both, white, table, classes.discs)] == [(46.5, 63.5)]
    assert len(components(both, white, table)) == 2  # without the discs named, both (scene_check's count)
    assert len(components(sparse, white, table, classes.discs)) == 1  # a coaster seen as a ring stays one


def test_the_outline_takes_a_lit_tables_darker_part_but_not_a_strip_at_its_far_edge():
    # meas_chain3_0001_heldout (B heldout, seed 22): a bright green table under a spotlight whose fill stops
    # where the light falls off, leaving the table's left part and the teal bottle lying there outside the
    # outline (main: the pour's source and target and the give's box unsettled).
    tasks, got = ground_fixture("meas_chain3_0001_heldout")
    assert [t["task"] for t in tasks] == ["pick_pour", "pick_give"]
    assert got.settled, [t.unsettled for t in got.tasks]
    assert [t.args for t in got.tasks] == [t["args"] for t in tasks]


def test_the_outline_takes_a_lamp_lit_beige_tables_dim_third():
    # benchmark chain-1 seed 23: the fill takes the lamp-lit middle of a beige table; its widening by the table's
    # colour is 1.44 times its hull (main took it from 1.5), and the teal bottle lying in the dim left third was
    # outside the outline ("no candidate left its place")
    tasks, got = ground_fixture("bench1_23")
    assert got.settled, [t.unsettled for t in got.tasks]
    assert [t.args for t in got.tasks] == [t["args"] for t in tasks]
    assert tasks[0]["args"]["source"] == "teal_bottle"


def _hsv_rgb(h: int, s: int, v: int) -> tuple[int, int, int]:
    return tuple(int(c) for c in cv2.cvtColor(np.uint8([[[h, s, v]]]), cv2.COLOR_HSV2RGB)[0, 0])


def test_the_outline_is_widened_by_the_tables_colour_only_where_the_fill_stopped_short():
    lit, dim = _hsv_rgb(54, 53, 250), _hsv_rgb(54, 53, 170)
    frame = _scene(lit)
    frame[0:30] = (60, 60, 60)
    frame[30:, :70] = dim  # the left part beyond the light: the fill stops at its edge
    table = find_table(frame)
    assert table_surface(frame)[60:, :70].sum() == 0
    assert table.box == (0.0, 30.0, 160.0, 120.0)
    assert table.outline[40:, :].all()
    frame[30:, :70] = lit
    frame[30:34] = dim  # a dim strip at the far edge: widening there would add a few rows only
    assert find_table(frame).box == (0.0, 36.0, 160.0, 120.0)


@pytest.mark.parametrize(
    "name, arg, coaster",
    [
        # A white table: the white coaster shows no pixel of its own; the syrup put on it (main: the blue
        # coaster, the nearest seen one, ten of its radii away).
        ("s31_chain2_0001_heldout", "target", "white_coaster"),
        # The teal bottle put back on the blue coaster, unseen on its table (main: the white coaster).
        ("chvalh_chain3_0001_heldout", "place", "blue_coaster"),
        # A lamp-lit white table whose lit part the white class takes (4615 pixels, "seen" as the white coaster):
        # the teal bottle put on the white coaster ("put where no coaster is seen, and 0 are unseen"); a
        # demonstration of `benchmark --chain 3 --variation heldout`, episode seed 105 (its second task)
        ("hvh3_105", "place", "white_coaster"),
    ],
)
def test_an_object_put_on_no_coaster_seen_is_on_the_one_no_pixel_shows(name, arg, coaster):
    tasks, got = ground_fixture(name)
    assert tasks[0]["args"][arg] == coaster
    assert got.settled, [t.unsettled for t in got.tasks]
    assert got.tasks[0].args == tasks[0]["args"]
