"""Grounding on rendered chain demonstrations (160 x 120, the size the segmenter and a dataset get): the
arguments read from the pixels are the chain's; two bottles told apart by colour only; the same bottles made one
colour are unsettled; a video without motion settles nothing; bad inputs are refused."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import robosubtask_env.demonstrator.chain_demo as chain_demo
from robosubtask_env.chain import parse_chain
from robosubtask_env.demonstrator.video_writer import write_video
from robosubtask_env.tasks.chain_scene import CHAIN_SCENE
from skills.grounding import ChainGrounding, Evidence, TaskGrounding, VideoFrames, ground_chain

#: Two chains covering every argument; the first moves the teal bottle while the green one stands by.
CHAINS = {
    "teal": ("pick_place(teal_bottle, pink_coaster); cleaning(dirt_left)", 3),
    "pour": ("pick_pour(green_bottle, red_cup, blue_coaster); pick_give(box)", 3),
}


def _ground(demo):
    return ground_chain(list(demo.frames), [t.task for t in demo.chain.tasks], demo.spans, demo.labels)


@pytest.fixture(scope="module")
def demos():
    return {k: chain_demo.record_chain_demonstration(c, seed) for k, (c, seed) in CHAINS.items()}


@pytest.mark.parametrize("name", sorted(CHAINS))
def test_grounding_reads_the_chains_arguments(demos, name):
    demo = demos[name]
    got = _ground(demo)
    assert got.settled, [t.unsettled for t in got.tasks]
    assert got.chain_data() == demo.chain.as_data()
    assert parse_chain(got.chain_data(), CHAIN_SCENE) == demo.chain
    h, w = demo.frames.shape[1:3]
    for t, (s, e) in zip(got.tasks, demo.spans, strict=True):
        for arg, ev in t.evidence.items():
            assert s <= ev.frame < e, (arg, ev)
            assert 0 <= ev.xy[0] < w and 0 <= ev.xy[1] < h
            assert ev.table_xy is not None and all(-0.1 <= v <= 1.1 for v in ev.table_xy)
    json.dumps(got.to_dict())  # JSON-able for report.json


def test_the_teal_bottle_is_not_the_green_one(demos):
    # Both bottles stand on the table, one kind, told apart by colour only: the moved one is named.
    got = _ground(demos["teal"])
    assert got.tasks[0].args["object"] == "teal_bottle"


def test_same_coloured_bottles_are_unsettled(monkeypatch):
    # The teal bottle recoloured green: two green bottles, the catalogue has one green instance.
    green = replace(CHAIN_SCENE, objects={**CHAIN_SCENE.objects, "teal_bottle": "bottle"})
    monkeypatch.setattr(chain_demo, "CHAIN_SCENE", green)
    demo = chain_demo.record_chain_demonstration("pick_place(teal_bottle, white_coaster)", 3)
    got = _ground(demo)
    task = got.tasks[0]
    assert task.args["object"] is None
    assert "candidates of the colour of green_bottle" in task.unsettled["object"]
    assert not got.settled
    with pytest.raises(ValueError, match="not settled"):
        got.chain_data()


def test_a_video_without_motion_settles_nothing(demos):
    demo = demos["pour"]
    still = [demo.frames[0]] * len(demo.frames)
    got = ground_chain(still, [t.task for t in demo.chain.tasks], demo.spans, demo.labels)
    assert not got.settled
    for t in got.tasks:
        assert all(v is None for v in t.args.values()), t.args
        assert set(t.unsettled) == set(t.args)
    assert "left its place" in got.tasks[0].unsettled["source"]


def test_bad_inputs_are_refused(demos):
    demo = demos["pour"]
    frames, tasks, spans, labels = (
        list(demo.frames),
        [t.task for t in demo.chain.tasks],
        demo.spans,
        demo.labels,
    )
    with pytest.raises(ValueError, match="2 tasks but 1 spans"):
        ground_chain(frames, tasks, spans[:1], labels)
    with pytest.raises(ValueError, match="outside the video"):
        ground_chain(frames, tasks[:1], [(0, len(frames) + 5)], labels)
    with pytest.raises(ValueError, match="labels for"):
        ground_chain(frames, tasks, spans, labels[:-1])
    with pytest.raises(ValueError, match="unknown task"):
        ground_chain(frames, ["juggle"], spans[:1], labels)
    grey = [np.zeros((120, 160), np.uint8)] * len(frames)
    with pytest.raises(ValueError, match="frame 0"):
        ground_chain(grey, tasks, spans, labels)


def test_results_say_what_is_unsettled():
    task = TaskGrounding("pick_give", {"object": None}, {}, {"object": "2 candidates"})
    ok = TaskGrounding("cleaning", {"patch": "dirt_left"}, {"patch": Evidence(3, (1.0, 2.0), None)})
    chain = ChainGrounding([ok, task], 0.01)
    assert ok.settled and not task.settled and not chain.settled
    with pytest.raises(ValueError, match=r"task 1 \(pick_give\).*object: 2 candidates"):
        chain.chain_data()
    assert ChainGrounding([ok], 0.0).chain_data() == [{"task": "cleaning", "patch": "dirt_left"}]
    assert chain.to_dict()["tasks"][1]["unsettled"] == {"object": "2 candidates"}


def test_a_video_file_grounds_like_its_frames(demos, tmp_path):
    # The H.264 file (lossy) decoded by VideoFrames, only the frames grounding asks for kept.
    demo = demos["pour"]
    path = tmp_path / "demo.mp4"
    write_video(path, demo.frames)
    frames = VideoFrames(path)
    assert len(frames) == len(demo.frames)
    got = ground_chain(frames, [t.task for t in demo.chain.tasks], demo.spans, demo.labels)
    assert got.chain_data() == demo.chain.as_data()
    assert len(frames._kept) < len(demo.frames) // 20  # a few frames per task, not the video
    assert np.abs(frames[5].astype(int) - demo.frames[5]).mean() < 8
    with pytest.raises(IndexError, match="frames"):
        frames[len(demo.frames) + 3]
    with pytest.raises(FileNotFoundError):
        VideoFrames(tmp_path / "missing.mp4")
