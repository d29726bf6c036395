"""Label parsing, filtering, collapsing and grammar validation of sub-task plans."""

from __future__ import annotations

import numpy as np
import pytest

from robosubtask_env.subtasks import TASK_SEQUENCES
from skills.plan import (
    Plan,
    PlanError,
    canonical_task,
    collapse,
    make_plan,
    median_filter,
    plan_from_file,
    read_labels,
)

SPELLINGS = {"retract": ["Withdraw", "RETRACT"], "pour": ["Tilt", "pour"], "pick": ["Grasp", "Pick"]}


def frames_for(steps, seed: int, min_len: int = 3, max_len: int = 12) -> tuple[list[str], list[int]]:
    """Frame labels with a random run length per step and random spellings; also each step's first frame."""
    rng = np.random.default_rng(seed)
    labels: list[str] = []
    starts: list[int] = []
    for step in steps:
        starts.append(len(labels))
        names = SPELLINGS.get(step, [step, step.upper(), step.title()])
        labels += [str(rng.choice(names)) for _ in range(int(rng.integers(min_len, max_len + 1)))]
    return labels, starts


@pytest.mark.parametrize("task", sorted(TASK_SEQUENCES))
def test_each_task_is_inferred_from_frame_labels(task):
    labels, starts = frames_for(TASK_SEQUENCES[task], seed=len(task))
    plan = make_plan(labels)
    assert isinstance(plan, Plan)
    assert plan.task == task
    assert plan.steps == TASK_SEQUENCES[task]
    assert [s.start for s in plan.segments] == starts
    assert plan.segments[-1].end == len(labels)
    assert all(a.end == b.start for a, b in zip(plan.segments[:-1], plan.segments[1:], strict=True))
    assert make_plan(labels, task=task.upper().replace("_", "-")).task == task


def test_step_list_with_aliases_and_whitespace():
    plan = make_plan([" approach", "grasp", "transport ", "Tilt", "move", "place", "withdraw"])
    assert plan.to_dict()["task"] == "pick_pour"
    assert plan.to_dict()["steps"] == ["reach", "pick", "move", "pour", "move", "place", "retract"]


def test_unknown_label_names_label_and_frame():
    labels, starts = frames_for(TASK_SEQUENCES["pick_place"], seed=1)
    bad_frame = starts[2] + 1
    labels[bad_frame] = "juggle"
    with pytest.raises(PlanError, match=rf"frame {bad_frame}: unknown sub-task label 'juggle'") as info:
        make_plan(labels)
    assert info.value.frame == bad_frame and info.value.label == "juggle"
    assert isinstance(info.value, ValueError)


def test_impossible_transition_names_the_first_one():
    labels, starts = frames_for(["reach", "place", "pick", "give"], seed=2)
    with pytest.raises(
        PlanError, match=rf"impossible transition reach -> place at frame {starts[1]}"
    ) as info:
        make_plan(labels)
    assert info.value.frame == starts[1]


def test_given_task_mismatch_names_transition_and_expected_step():
    labels, starts = frames_for(TASK_SEQUENCES["pick_pour"], seed=3)
    with pytest.raises(PlanError, match=rf"task pick_place: transition move -> pour at frame {starts[3]}, "):
        make_plan(labels, task="pick_place")
    with pytest.raises(PlanError, match="expected move -> place"):
        make_plan(labels, task="pick_place")


def test_grammar_mismatch_without_task_points_at_the_divergence():
    # every transition exists in some grammar, yet the sequence is no task: a second pour
    steps = ["reach", "pick", "move", "pour", "move", "pour", "move", "place", "retract"]
    labels, starts = frames_for(steps, seed=4)
    with pytest.raises(
        PlanError, match=rf"any task \(closest: pick_pour\).*move -> pour at frame {starts[5]}"
    ):
        make_plan(labels)


def test_incomplete_and_overlong_plans():
    labels, starts = frames_for(["reach", "pick", "move"], seed=5)
    with pytest.raises(PlanError, match=rf"incomplete plan.*ends after move \(frame {starts[2]}\)"):
        make_plan(labels, task="pick_place")
    labels, starts = frames_for(["reach", "wipe", "retract", "reach"], seed=6)
    with pytest.raises(PlanError, match=rf"impossible transition retract -> reach at frame {starts[3]}"):
        make_plan(labels, task="cleaning")
    with pytest.raises(PlanError, match="starts with pick"):
        make_plan(["pick", "move", "place", "retract"], task="pick_place", from_frames=False)


def test_median_filter_removes_a_one_frame_glitch():
    labels, starts = frames_for(TASK_SEQUENCES["pick_give"], seed=7, min_len=4)
    glitch = starts[2] + 2
    labels[glitch] = "reach"  # give, give, REACH, give ...
    with pytest.raises(PlanError, match=rf"give -> reach at frame {glitch}"):
        make_plan(labels)
    plan = make_plan(labels, median=3)
    assert plan.task == "pick_give" and plan.segments[2].start == starts[2]


def test_median_filter_semantics():
    assert median_filter(["a", "b", "a", "a"], 1) == ["a", "b", "a", "a"]
    assert median_filter(["a", "b", "a", "c", "c"], 3) == ["a", "a", "a", "c", "c"]
    assert median_filter(["a", "b", "c"], 3) == ["a", "b", "c"]  # all tied: each keeps its own label
    assert median_filter(["a", "a", "b", "b", "b"], 5)[0] == "a"  # shrunk edge window, tie keeps centre
    for width in (0, 2, -3, 1.0):
        with pytest.raises(ValueError, match="positive odd integer"):
            median_filter(["a"], width)  # type: ignore[arg-type]


def test_collapse_keeps_frame_ranges():
    segs = collapse(["a", "a", "b", "a"])
    assert [(s.label, s.start, s.end, s.n_frames) for s in segs] == [
        ("a", 0, 2, 2),
        ("b", 2, 3, 1),
        ("a", 3, 4, 1),
    ]
    assert collapse([]) == []


def test_task_names_and_empty_input():
    assert canonical_task("Pick & Pour") == "pick_pour"
    with pytest.raises(PlanError, match="unknown task 'juggling'; known tasks: pick_place"):
        make_plan(["reach", "wipe", "retract"], task="juggling")
    with pytest.raises(PlanError, match="no labels"):
        make_plan([])
    with pytest.raises(PlanError, match="not one string"):
        make_plan("reach")  # type: ignore[arg-type]


def test_labels_file_reading(tmp_path):
    labels, _ = frames_for(TASK_SEQUENCES["cleaning"], seed=8)
    good = tmp_path / "video_01.txt"
    good.write_text("\n".join(labels) + "\n\n\n", encoding="utf-8")
    assert read_labels(good) == labels
    assert plan_from_file(good).task == "cleaning"
    holey = tmp_path / "holey.txt"
    holey.write_text("reach\nreach\n\nwipe\nretract\n", encoding="utf-8")
    with pytest.raises(PlanError, match="empty label on line 3"):
        read_labels(holey)
    empty = tmp_path / "empty.txt"
    empty.write_text("\n", encoding="utf-8")
    with pytest.raises(PlanError, match="empty"):
        plan_from_file(empty)
    with pytest.raises(FileNotFoundError, match="labels file not found"):
        read_labels(tmp_path / "absent.txt")
    with pytest.raises(FileNotFoundError, match="not a file"):
        read_labels(tmp_path)


def test_first_offence_wins_over_a_later_impossible_transition():
    # pick_place diverges at "pour" (frame starts[3]); "give -> wipe" later would be impossible anywhere
    labels, starts = frames_for(["reach", "pick", "move", "pour", "give", "wipe"], seed=9)
    with pytest.raises(PlanError, match=rf"transition move -> pour at frame {starts[3]}"):
        make_plan(labels, task="pick_place")
    with pytest.raises(PlanError, match=rf"impossible transition pour -> give at frame {starts[4]}"):
        make_plan(labels)
