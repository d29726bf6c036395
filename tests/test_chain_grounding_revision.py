"""The grounding stage's check against the runner-up chain (robosubtask.chain_grounding): the best chain is
kept whenever the video settles it; the runner-up is taken only when the video settles every one of its
arguments and not the best's; else, with one task contradicted, the one chain with another task in its place
that the video settles; otherwise the best chain's unsettled arguments are the failure."""

from dataclasses import dataclass, field

import numpy as np
import pytest

import skills.grounding
from robosubtask.chain_grounding import ground_reading, unsettled_reason
from robosubtask_env.subtasks import TASK_NAMES
from skills.grounding import ChainGrounding, TaskGrounding


@dataclass
class Reading:
    tasks: tuple[str, ...]
    runner_up: tuple[str, ...] | None
    spans: tuple = ((0, 10),)
    frame_labels: list = field(default_factory=list)
    margin_per_frame: float = 0.5


class Segmenter:
    def __init__(self):
        self.asked = []

    def segment_given_chain(self, features, chain, median_window, name):
        self.asked.append(tuple(chain))
        return Reading(tuple(chain), None)


def grounding_by_task(settles):
    """A stand-in for ground_chain: each task settles (its object found) or not, per ``settles``."""

    def ground(frames, tasks, spans, labels):
        out = []
        for task in tasks:
            if settles[task]:
                out.append(TaskGrounding(task, {"object": "box"}))
            else:
                out.append(TaskGrounding(task, {"object": None}, unsettled={"object": "no candidate left"}))
        return ChainGrounding(out, 0.0)

    return ground


@pytest.fixture
def ground_as(monkeypatch):
    def use(settles):
        monkeypatch.setattr(skills.grounding, "ground_chain", grounding_by_task(settles))

    return use


FEATS = np.zeros((4, 10), dtype=np.float32)


def test_a_settled_best_chain_is_kept_and_the_runner_up_never_read(ground_as):
    ground_as({"pick_place": True, "cleaning": True})
    seg, best = Segmenter(), Reading(("pick_place",), ("cleaning",))
    read = ground_reading(None, FEATS, best, seg, 3, "v")
    assert read.segmentation is best and read.revised is None and seg.asked == []
    assert unsettled_reason(read.grounding) == ""


def test_the_runner_up_is_taken_when_only_it_is_settled(ground_as):
    ground_as({"pick_place": False, "cleaning": True})
    seg, best = Segmenter(), Reading(("pick_place",), ("cleaning",))
    read = ground_reading(None, FEATS, best, seg, 3, "v")
    assert seg.asked == [("cleaning",)]
    assert read.segmentation.tasks == ("cleaning",) and read.grounding.tasks[0].task == "cleaning"
    assert read.revised["best"] == ["pick_place"] and read.revised["taken"] == ["cleaning"]
    assert "task 0 (pick_place): object not settled: no candidate left" in read.revised["why"]


@pytest.mark.parametrize("runner_up", [("pick_give",), None])
def test_the_best_chains_failure_stands_when_the_runner_up_does_not_settle_or_is_absent(ground_as, runner_up):
    ground_as(dict.fromkeys(TASK_NAMES, False))
    best = Reading(("pick_place",), runner_up)
    read = ground_reading(None, FEATS, best, Segmenter(), 3, "v")
    assert read.segmentation is best and read.revised is None
    assert unsettled_reason(read.grounding) == "task 0 (pick_place): object not settled: no candidate left"


def test_a_runner_up_that_does_not_fit_the_video_keeps_the_best_reading(ground_as):
    ground_as({"pick_place": False, "cleaning": True})

    class TooShort(Segmenter):
        def segment_given_chain(self, *args):
            raise ValueError("too few frames")

    best = Reading(("pick_place",), ("cleaning",))
    read = ground_reading(None, FEATS, best, TooShort(), 3, "v")
    assert read.segmentation is best and read.revised is None


def test_a_choice_the_video_leaves_open_is_no_reason_to_revise(monkeypatch):
    """Several candidates moved for the best chain's object: the runner-up is not read, even if it would settle."""

    def ground(frames, tasks, spans, labels):
        if tasks == ["pick_place"]:
            why = {"object": "several candidates left their places (box, syrup, ...)"}
            return ChainGrounding([TaskGrounding("pick_place", {"object": None}, unsettled=why)], 0.0)
        return ChainGrounding([TaskGrounding(t, {"object": "box"}) for t in tasks], 0.0)

    monkeypatch.setattr(skills.grounding, "ground_chain", ground)
    seg, best = Segmenter(), Reading(("pick_place",), ("pick_give",))
    read = ground_reading(None, FEATS, best, seg, 3, "v")
    assert read.segmentation is best and read.revised is None and seg.asked == []
    assert not read.grounding.tasks[0].contradicted


def test_contradicted_means_every_unsettled_argument_shows_nothing():
    nothing = {"object": "no candidate left its place between frames 0 and 9"}
    assert TaskGrounding("pick_place", {"object": None}, unsettled=nothing).contradicted
    both = {**nothing, "target": "several candidates left their places (a, b, ...)"}
    assert not TaskGrounding("pick_place", {"object": None, "target": None}, unsettled=both).contradicted
    assert not TaskGrounding("pick_place", {"object": "box"}).contradicted


def test_a_contradicted_task_is_re_read_as_the_one_other_task_the_video_settles(ground_as):
    # a second wipe read as a pour (nothing left its place), its runner-up a pick & place: only a wipe settles
    ground_as({"cleaning": True, "pick_pour": False, "pick_place": False, "pick_give": False})
    seg = Segmenter()
    best = Reading(("cleaning", "pick_pour"), ("cleaning", "pick_place"), spans=((0, 5), (5, 10)))
    read = ground_reading(None, FEATS, best, seg, 3, "v")
    assert seg.asked[0] == ("cleaning", "pick_place")
    assert set(seg.asked[1:]) == {("cleaning", "pick_give"), ("cleaning", "cleaning")}
    assert read.segmentation.tasks == ("cleaning", "cleaning")
    assert read.revised["taken"] == ["cleaning", "cleaning"] and "task 1 re-read" in read.revised["why"]


def test_no_re_read_when_several_tasks_settle_in_its_place_or_two_tasks_are_contradicted(ground_as):
    # a pour's frames settle a pick & place and a give as well: the video leaves the choice open
    ground_as({"cleaning": False, "pick_pour": True, "pick_place": True, "pick_give": True})
    best = Reading(("pick_give", "cleaning"), None, spans=((0, 5), (5, 10)))
    read = ground_reading(None, FEATS, best, Segmenter(), 3, "v")
    assert read.segmentation is best and read.revised is None
    ground_as({"cleaning": True, "pick_pour": False, "pick_place": False, "pick_give": False})
    seg = Segmenter()
    best = Reading(("pick_pour", "pick_place"), None, spans=((0, 5), (5, 10)))
    read = ground_reading(None, FEATS, best, seg, 3, "v")
    assert read.segmentation is best and seg.asked == []
