"""The wiped patch's second look (``skills.grounding.wiped``): dark dots seen at the task's start and gone at its
end. Recorded chain demonstrations (160 x 120 frames of ``generate --chains 1-4 --no-augment``, their frames kept
by tests/fixtures/grounding/make.py; each fixture's ``meta`` names its source): ``chval_*`` of the chain
validation set (seed 101; ``chvalh_*`` its ``--variation heldout``), ``fin_*`` / ``finh_*`` of ``--per-task 2 --seed 23`` (default / ``--variation
heldout``), ``a_*`` of ``--per-task 5 --seed 7`` (``ah_*`` of ``--per-task 3 --seed 7 --variation heldout``),
``meas_*`` of ``--per-task 4 --seed 22 --variation heldout``: the patches main left unsettled; ``bench3_*``: a
demonstration of ``benchmark --chain 3 --episodes 50 --seed 0`` (episode seed in the name; its decoded labels and
spans, the truth's arguments). Also the rules on drawn frames."""

from __future__ import annotations

import numpy as np
import pytest
from recorded_grounding import ground_fixture

from skills.grounding.table import find_table
from skills.grounding.wiped import compact, dark_dots, gone_dots, spot_like


@pytest.mark.parametrize(
    "name",
    [
        # a beige table of the hands' colour: the partner's resting hand and a bottle's shaded edges pass the
        # spot test inside the wiped patch's region, so its count barely drops ("no patch lost its spots")
        "chval_chain4_0001",
        "a_chain1_0000",
        # a dim grey heldout table: the spot test finds few of the spots ("no patch lost its spots")
        "finh_chain4_0001_heldout",
        # spots of the patch not wiped missed by the spot test at the end ("several patches lost their spots")
        # a dark brown table: the dots are barely darker than it, 5 pixels of them gone
        "chvalh_chain2_0000_heldout",
        "fin_chain3_0001",
        "finh_chain1_0000_heldout",
    ],
)
def test_the_wiped_patch_is_the_one_whose_dots_are_gone(name):
    tasks, got = ground_fixture(name)
    cleaning = [(t, g) for t, g in zip(tasks, got.tasks, strict=True) if t["task"] == "cleaning"]
    assert cleaning
    for t, g in cleaning:
        assert not g.unsettled, g.unsettled
        assert g.args == t["args"]
        assert g.evidence["patch"].frame == t["span"][1] - 1


@pytest.mark.parametrize(
    "name",
    [
        # a dim grey table: the dirt colour finds only the patch not wiped, split in two groups
        "chvalh_chain3_0001_heldout_clean",
        # a dim blue-grey table: no spot passes the ring test ("0 groups")
        "meas_chain4_0000_heldout",
        # the first frame's groups are two single spots of one patch ("several patches lost their spots")
        "meas_chain4_0001_heldout",
        # a lamp-lit white table: the far patch's spots fail the dirt colour, the near one is split in two
        "ah_chain4_0000_heldout",
    ],
)
def test_the_wiped_patch_where_the_dirt_colour_misses_a_patch(name):
    tasks, got = ground_fixture(name)
    ((t, g),) = [(t, g) for t, g in zip(tasks, got.tasks, strict=True) if t["task"] == "cleaning"]
    assert not g.unsettled, g.unsettled
    assert g.args == t["args"]


def test_a_cups_shaded_foot_is_no_patch():
    # a lamp-lit beige table: the near patch's spots fail the dirt spots' ring test (outside the table's fill),
    # and the red cup's shaded foot (a 10 x 5 arc) passes: grouped as a patch, the far patch was named dirt_left
    # for the second wipe (a wrong answer)
    tasks, got = ground_fixture("bench3_21")
    assert [t["args"] for t in tasks] == [{"patch": "dirt_left"}, {"patch": "dirt_right"}]
    for t, g in zip(tasks, got.tasks, strict=True):
        assert not g.unsettled, g.unsettled
        assert g.args == t["args"]


def test_only_compact_spots_are_grouped_into_patches():
    spots = np.zeros((120, 160), bool)
    spots[40:42, 40:42] = True  # a spot
    spots[50:53, 60:64] = True  # a near spot, 4 across
    spots[70, 100:110] = True  # an arc under a cup's rim, 10 across
    spots[66:71, 100] = True
    kept = compact(spots)
    assert kept[40:42, 40:42].all() and kept[50:53, 60:64].all()
    assert not kept[66:71, 100:110].any()
    # sizes scale with the frame: the same marks at twice the size
    big = compact(np.kron(spots, np.ones((2, 2), bool)))
    assert big[80:84, 80:84].all() and not big[132:142, 200:220].any()


def test_a_dot_looks_like_a_spot_on_bare_table_not_at_an_edge_nor_the_frames_border():
    frame = _table_frame()
    frame[60:62, 40:42] = (80, 55, 30)  # a spot on bare table
    frame[60:62, 70:72] = (80, 55, 30)  # and one beside it, 6 pixels off: both spots
    frame[80:96, 100:112] = (200, 40, 40)  # a red object
    frame[88:90, 98:100] = (60, 40, 30)  # a dark dot at its edge
    frame[70:72, 0:2] = (80, 55, 30)  # a dot at the frame's border
    like = spot_like(frame, find_table(frame))
    assert like[60:62, 40:42].all() and like[60:62, 70:72].all()
    assert not like[88:90, 98:100].any()
    assert not like[70:72, 0:2].any()
    assert np.count_nonzero(like) == 8


def _table_frame() -> np.ndarray:
    frame = np.zeros((120, 160, 3), np.uint8)
    frame[30:, :] = (190, 170, 140)
    return frame


def test_a_dot_is_small_and_compact_and_darker_than_around_it():
    frame = _table_frame()
    frame[60:62, 40:42] = (80, 55, 30)  # a spot
    frame[50:62, 100] = (80, 55, 30)  # a shaded edge, 12 pixels long
    frame[90:98, 60:68] = (60, 60, 60)  # a dark object
    dark, dots = dark_dots(frame, find_table(frame))
    assert dots[60:62, 40:42].all()
    assert dark[50:62, 100].all() and not dots[50:62, 100].any()
    assert not dots[90:98, 60:68].any()
    assert not dots[70:85, 20:150].any()


def test_dots_gone_are_the_ones_with_no_dark_pixel_left_beside_them():
    before = _table_frame()
    for x in (30, 36, 42):  # a patch wiped
        before[60:62, x : x + 2] = (80, 55, 30)
    for x in (110, 116):  # a patch left, seen one pixel further at the end (a camera's shimmer)
        before[80:82, x : x + 2] = (80, 55, 30)
    before[50:54, 70] = (80, 55, 30)  # a short edge that stays
    after = _table_frame()
    for x in (111, 117):
        after[80:82, x : x + 2] = (80, 55, 30)
    after[50:54, 70] = (80, 55, 30)
    gone = gone_dots(before, after, find_table(before))
    assert np.count_nonzero(gone) == 12
    assert gone[60:62, 30:44].sum() == 12
    assert not gone[:, 60:].any()
