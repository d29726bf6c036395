"""The pour target and the demonstrator's sleeve of the poured bottle's colour (``skills.grounding.alike``).
Recorded chain demonstrations (160 x 120 frames of ``generate --chains 1-4 --no-augment``, their frames kept by
tests/fixtures/grounding/make.py; each fixture's ``meta`` names its source): ``b_chain3_0001`` of ``--per-task 4
--seed 22``, ``chvalh_chain2_0001_heldout`` of the chain validation set (seed 101, ``--variation heldout``), the
two pour targets main's grounding named wrong: the teal sleeve beside the teal bottle in the pour's middle frame
was taken for the bottle, and the mouth sought at its end; ``meas_pour_chain4_0001_heldout`` (``--per-task 4
--seed 22 --variation heldout``), the coaster main named wrong: at the task's end the resting green sleeve was
taken for the green bottle put down, and the coaster nearest it chosen; ``bench3_52`` and ``bench3_57``, the second
pour of two of ``benchmark --chain 3 --episodes 50 --seed 0`` (episode seeds 52 and 57, decoded spans), named the
yellow bowl main's grounding read: the first pour's liquid in it, there at the task's start, kept moving and showed
more of its pixels at the end, while the red cup poured into shows none; ``hvh1_109``, a pour of
``benchmark --chain 1 --variation heldout`` (episode seed 109), whose held bottle was read off a still part of its
colour. Also the rule on drawn frames."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from recorded_grounding import ground_fixture

from skills.grounding.alike import look_alike
from skills.grounding.inventory import Candidate


@pytest.mark.parametrize("name", ["b_chain3_0001", "chvalh_chain2_0001_heldout"])
def test_the_pour_target_is_read_at_the_bottles_mouth_not_the_sleeves_end(name):
    tasks, got = ground_fixture(name)
    pours = [(t, g) for t, g in zip(tasks, got.tasks, strict=True) if t["task"] == "pick_pour"]
    assert pours
    for t, g in pours:
        assert "target" not in g.unsettled, g.unsettled
        assert g.args["target"] == t["args"]["target"]


@pytest.mark.parametrize("name", ["bench3_52", "bench3_57"])
def test_liquid_an_earlier_pour_left_in_a_container_is_not_the_second_pours(name):
    tasks, got = ground_fixture(name)
    ((t, g),) = zip(tasks, got.tasks, strict=True)
    assert t["args"]["target"] == "red_cup"
    assert "target" not in g.unsettled, g.unsettled
    assert g.args["target"] == "red_cup"


def test_the_bottle_held_tilted_is_not_what_stood_still_of_its_colour():
    # a dim heldout table, `benchmark --chain 1 --variation heldout` episode seed 109 (``hvh1_109``: the
    # truth chain read as given, by /work/data/gh2/mkfix.py): in the pour's middle frame a still part of the teal
    # bottle's colour (the mop's pad under that light, 44 pixels) outsized the bottle held over the red cup (47
    # with the hand over it); its end was taken for the mouth, over the yellow bowl
    tasks, got = ground_fixture("hvh1_109")
    ((t, g),) = zip(tasks, got.tasks, strict=True)
    assert t["args"]["target"] == "red_cup"
    assert g.settled, g.unsettled
    assert g.args == t["args"]


def test_the_coaster_is_the_one_the_bottle_stands_on_not_the_one_nearest_the_resting_sleeve():
    tasks, got = ground_fixture("meas_pour_chain4_0001_heldout")
    ((t, g),) = [(t, g) for t, g in zip(tasks, got.tasks, strict=True) if t["task"] == "pick_pour"]
    assert "place" not in g.unsettled, g.unsettled
    assert g.args["place"] == t["args"]["place"]


CLS = 3


def _rgb(h: float, s: float, v: float) -> tuple[int, int, int]:
    px = cv2.cvtColor(np.uint8([[[h, s, v]]]), cv2.COLOR_HSV2RGB)[0, 0]
    return int(px[0]), int(px[1]), int(px[2])


def _scene(parts):
    """Label and RGB images with rectangles (y0, y1, x0, x1, saturation) of class CLS at hue 88 on grey."""
    labels = np.full((120, 160), -1, np.int8)
    rgb = np.full((120, 160, 3), 120, np.uint8)
    for y0, y1, x0, x1, sat in parts:
        labels[y0:y1, x0:x1] = CLS
        rgb[y0:y1, x0:x1] = _rgb(88, sat, 150)
    return labels, rgb


def _bottle(y0, y1, x0, x1) -> Candidate:
    mask = np.zeros((120, 160), bool)
    mask[y0:y1, x0:x1] = True
    ys, xs = np.nonzero(mask)
    return Candidate(
        CLS, mask, int(mask.sum()), (float(xs.mean()), float(ys.mean())), (float(xs.mean()), float(y1 - 1))
    )


def test_a_part_of_the_sleeves_colour_is_the_sleeves_and_one_of_the_bottles_is_the_bottles():
    # start: the bottle standing (saturation 207), the sleeve resting beyond the table (183)
    start_lab, start_rgb = _scene([(60, 75, 70, 76, 207), (16, 24, 24, 46, 183)])
    bottle = _bottle(60, 75, 70, 76)
    # the pour: the sleeve reaching in, as large as the bottle beside it, which is held tilted
    lab, rgb = _scene([(28, 36, 50, 62, 185), (42, 47, 62, 72, 214)])
    alike = look_alike(bottle, start_lab, start_rgb, lab, rgb)
    assert alike[28:36, 50:62].all()
    assert not alike[42:47, 62:72].any()


def test_with_no_large_other_component_at_the_start_nothing_is_a_look_alike():
    start_lab, start_rgb = _scene([(60, 75, 70, 76, 207), (16, 18, 24, 26, 183)])  # a 4-pixel fleck
    bottle = _bottle(60, 75, 70, 76)
    lab, rgb = _scene([(28, 36, 50, 62, 183), (42, 47, 62, 72, 214)])
    assert not look_alike(bottle, start_lab, start_rgb, lab, rgb).any()


def test_at_rest_only_a_part_where_the_sleeve_rested_is_the_sleeves():
    start_lab, start_rgb = _scene([(60, 75, 70, 76, 207), (16, 24, 24, 46, 183)])
    bottle = _bottle(60, 75, 70, 76)
    # the end: the sleeve back at rest; the bottle put down on a coaster, its colour shifted towards the sleeve's
    lab, rgb = _scene([(16, 24, 24, 46, 184), (80, 95, 110, 116, 186)])
    alike = look_alike(bottle, start_lab, start_rgb, lab, rgb, resting=True)
    assert alike[16:24, 24:46].all()
    assert not alike[80:95, 110:116].any()
    assert look_alike(bottle, start_lab, start_rgb, lab, rgb)[80:95, 110:116].all()
