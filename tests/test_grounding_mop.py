"""The wiped patch where no look at its spots settles it (``skills.grounding.mop_wipe``): where the mop wiped,
against the other patch. Recorded heldout chain demonstrations of ``benchmark --chain 3 --variation heldout``
(``bvalh3_<episode seed>``: the truth chain read as given by the shipped checkpoint, its labels, the truth spans
and arguments; written by ``/work/data/gh2/mkfix.py``, make.py's format), each failing on the grounding before
this look; and the rules on drawn frames."""

from __future__ import annotations

import numpy as np
import pytest
from recorded_grounding import ground_fixture

from skills.grounding.catalogue import default_catalogue
from skills.grounding.mop_wipe import ground_by_wipe, wipe_frames, wipe_point
from skills.grounding.reader import FrameReader
from skills.grounding.result import TaskGrounding


@pytest.mark.parametrize(
    "name",
    [
        # a dark brown heldout table: the spots barely darker than it, 4 pixels of dots gone ("no patch lost its
        # spots"); the mop's pad wiped right of the first frame's dirt
        "bvalh3_13",
        # a lamp-lit beige table, two wipes: the orange spots of the right patch are of the table's value; the
        # chain's other wipe lies left of this one
        "bvalh3_17",
        # a lamp-lit blue-grey table: the dirt colour finds two groups of 5 and 2 pixels, both in the right patch,
        # and the first look named the left of them dirt_left (wrong)
        "bvalh3_18",
    ],
)
def test_the_wiped_patch_on_heldout_tables_whose_spots_barely_show(name):
    tasks, got = ground_fixture(name)
    for t, g in zip(tasks, got.tasks, strict=True):
        assert t["task"] == "cleaning"
        assert not g.unsettled, g.unsettled
        assert g.args == t["args"]


TABLE = (190, 170, 140)
PAD = (38, 115, 217)  # the mop's colour


def _frame(pad: tuple[int, int] | None, rest: bool = True, dirt: tuple[int, ...] = ()) -> np.ndarray:
    frame = np.zeros((120, 160, 3), np.uint8)
    frame[30:, :] = TABLE
    if rest:
        frame[100:106, 20:30] = PAD  # the mop standing at its place
    if pad is not None:
        x, y = pad
        frame[y - 3 : y + 3, x - 5 : x + 5] = PAD
    for x in dirt:
        for dy in (0, 6):
            frame[60 + dy : 62 + dy, x : x + 2] = (80, 55, 30)
    return frame


def _video(points: list[tuple[int, int] | None], dirt: tuple[int, ...] = ()) -> tuple[list, list[str]]:
    """Frame 0 and the task's start: the mop at rest; then one frame per wipe point (the pad there, lifted off
    its place); labels: reach, wipe over those frames, retract."""
    frames = [_frame(None, dirt=dirt), _frame(None, dirt=dirt)]
    frames += [_frame(p, rest=False, dirt=dirt) for p in points]
    frames += [_frame(None, dirt=dirt)]
    labels = ["reach", "reach"] + ["wipe"] * len(points) + ["retract"]
    return frames, labels


def test_the_wipe_point_is_the_pads_median_off_where_the_mop_stood():
    frames, labels = _video([(80, 60), (84, 62), (200 // 2, 55), (82, 61), (81, 59)])
    reader = FrameReader(frames, default_catalogue())
    assert wipe_frames(labels, 1, len(labels)) == [2, 3, 4, 5, 6]
    x, y = wipe_point(reader, 1, len(labels), labels)
    assert abs(x - 82) <= 1.0 and abs(y - 60) <= 1.0
    # the pad unseen in most of the wipe's frames: no point
    frames, labels = _video([(80, 60), None, None, None, (81, 59)])
    assert wipe_point(FrameReader(frames, default_catalogue()), 1, len(labels), labels) is None


def _one_cleaning(points, dirt):
    frames, labels = _video(points, dirt)
    reader = FrameReader(frames, default_catalogue())
    g = TaskGrounding("cleaning", {"patch": None}, unsettled={"patch": "no patch lost its spots"})
    ground_by_wipe(reader, [(1, len(labels))], labels, [g])
    return g


def test_the_patch_is_named_by_the_side_the_other_patchs_dirt_lies_on():
    wiped_right = _one_cleaning([(110, 60)] * 5, dirt=(40, 50, 60))
    assert wiped_right.args == {"patch": "dirt_right"} and not wiped_right.unsettled
    assert wiped_right.evidence["patch"].xy == pytest.approx((110, 60), abs=1.0)
    wiped_left = _one_cleaning([(40, 60)] * 5, dirt=(100, 110, 120))
    assert wiped_left.args == {"patch": "dirt_left"}
    # dirt on both sides of the wipe point: left unsettled, not guessed
    torn = _one_cleaning([(80, 60)] * 5, dirt=(40, 50, 110, 120))
    assert torn.args == {"patch": None} and "patch" in torn.unsettled


def test_two_wipes_of_a_chain_are_told_apart_by_their_wipe_points():
    first, labels_a = _video([(110, 60)] * 5)
    second, labels_b = _video([(40, 70)] * 5)
    frames = first + second[1:]
    labels = labels_a + labels_b[1:]
    reader = FrameReader(frames, default_catalogue())
    n = len(labels_a)
    out = [
        TaskGrounding("cleaning", {"patch": None}, unsettled={"patch": "no patch lost its spots"}),
        TaskGrounding("cleaning", {"patch": None}, unsettled={"patch": "no patch lost its spots"}),
    ]
    ground_by_wipe(reader, [(1, n), (n, len(labels))], labels, out)
    assert [g.args["patch"] for g in out] == ["dirt_right", "dirt_left"]
    # a settled wipe is left as it is
    kept = TaskGrounding("cleaning", {"patch": "dirt_left"})
    ground_by_wipe(reader, [(1, n)], labels, [kept])
    assert kept.args == {"patch": "dirt_left"}
