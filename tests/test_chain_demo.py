"""Chain demonstrations: concatenated labels and their task spans, the instances the hand really moved (read
from the simulation), determinism, the demonstration's own layout stream, ``generate --chains`` and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robosubtask_cli.main import main
from robosubtask_env.catalog import get_kind
from robosubtask_env.chain import parse_chain
from robosubtask_env.demonstrator import DatasetConfig
from robosubtask_env.demonstrator.augment import time_warp
from robosubtask_env.demonstrator.chain_demo import record_chain_demonstration
from robosubtask_env.demonstrator.chain_file import (
    chain_record,
    read_chain_file,
    task_spans,
    write_chain_file,
)
from robosubtask_env.subtasks import SUBTASKS, TASK_SEQUENCES
from robosubtask_env.tasks import CHAIN_SCENE
from robosubtask_env.tasks.common import PLACE_RADIUS
from segmenter.data import read_bundle, read_mapping
from segmenter.extract import read_video

W, H = 32, 24
CHAINS = {
    "pour_give": "pick_pour(teal_bottle, yellow_bowl, pink_coaster); pick_give(syrup)",
    "clean_place": "cleaning(dirt_left); pick_place(box, blue_coaster)",
}
#: The hand holds an object at its grasp point (m); a mop pressed onto the table and dragged lags a little more.
HELD = {"pick": 0.01, "wipe": 0.025}
#: An instance no step touches stays this still (m).
STILL = 0.01


@pytest.fixture(scope="module")
def demos():
    """Simulated without images (rendering does not change the simulation), with every object's track."""
    return {
        key: record_chain_demonstration(text, seed=3, width=W, height=H, render=False, track=True)
        for key, text in CHAINS.items()
    }


@pytest.mark.parametrize("key", list(CHAINS))
def test_labels_are_the_tasks_sequences_and_the_chain_file_spans_line_up(demos, key, tmp_path):
    demo = demos[key]
    runs = [demo.labels[0]] + [b for a, b in zip(demo.labels, demo.labels[1:]) if a != b]
    assert tuple(runs) == demo.chain.labels == parse_chain(CHAINS[key], CHAIN_SCENE).labels
    path = tmp_path / "c.json"
    write_chain_file(path, chain_record("v", demo.chain, demo.spans, 30.0))
    read = read_chain_file(path, CHAIN_SCENE)
    assert read.chain == demo.chain and read.fps == 30.0 and read.spans[-1][1] == len(demo.labels)
    assert read.spans[0][0] == 0
    for t, (start, end) in zip(read.chain.tasks, read.spans):
        mine = demo.labels[start:end]
        steps = [mine[0]] + [b for a, b in zip(mine, mine[1:]) if a != b]
        assert tuple(steps) == TASK_SEQUENCES[t.task]


@pytest.mark.parametrize("factor", [0.6, 1.7])
def test_a_speed_copy_keeps_its_task_spans_in_step(demos, factor):
    demo = demos["pour_give"]
    frames = np.zeros((len(demo.labels), 2, 2, 3), dtype=np.uint8)
    _, labels = time_warp(frames, demo.labels, factor)
    spans = task_spans(labels, demo.chain)
    assert spans[-1][1] == len(labels)
    for (a, b), (c, d) in zip(spans, demo.spans):
        assert abs(a - c / factor) <= 1 and abs(b - d / factor) <= 1
    with pytest.raises(ValueError, match="not the chain's sequence"):
        task_spans(labels[: spans[0][1]], demo.chain)


def _moved(tracks: dict, name: str, start: int, end: int) -> float:
    path = tracks[name][start:end]
    return float(np.linalg.norm(path - path[0], axis=1).max())


@pytest.mark.parametrize("key", list(CHAINS))
def test_the_chain_names_the_instances_the_hand_really_moved(demos, key):
    demo = demos[key]
    tracks, labels = demo.tracks, np.array(demo.labels)
    layout = demo.info["layout"]
    assert demo.outcome["success"] and demo.outcome["side_effects"] == []
    for t, (start, end) in zip(demo.chain.tasks, demo.spans):
        carried = t.moved or "mop"
        # what moved in this task's frames: the named object (or the mop) and nothing else
        moved = {n for n in CHAIN_SCENE.objects if _moved(tracks, n, start, end) > STILL}
        assert moved == {carried}, (t, moved)
        grip = "pick" if t.moved else "wipe"
        frames = np.flatnonzero(labels[start:end] == grip) + start
        held = frames[len(frames) // 2 :]  # the object is attached by then: it moves with the hand
        kind = get_kind(CHAIN_SCENE.objects[carried])
        grasp = tracks[carried][held] + [0.0, 0.0, kind.grasp_height]
        assert np.linalg.norm(grasp - tracks["hand"][held], axis=1).max() < HELD[grip], t
        assert _moved(tracks, carried, held[0], held[-1] + 1) > 0.03, t
        final = tracks[carried][end - 1]
        if t.task in ("pick_place", "pick_pour"):  # released on the named coaster
            coaster = layout[t.arg("target" if t.task == "pick_place" else "place")]
            assert np.hypot(*(final[:2] - coaster[:2])) < PLACE_RADIUS, t
            assert final[2] < 0.01
        elif t.task == "cleaning":  # the mop back where it stood
            assert np.hypot(*(final[:2] - tracks["mop"][start][:2])) < PLACE_RADIUS
    tasks = demo.outcome["tasks"]
    if key == "pour_give":
        assert tasks[0]["fraction_in_target"] >= 0.7 and tasks[1]["held_by_human"]
    else:
        assert tasks[0]["fraction_cleared"] >= 0.9


def test_same_seed_same_video_and_chain_file_and_the_layout_is_its_own_stream():
    a = record_chain_demonstration(1, seed=11, width=W, height=H)
    b = record_chain_demonstration(1, seed=11, width=W, height=H)
    assert a.labels == b.labels and a.spans == b.spans and a.chain == b.chain
    assert np.array_equal(a.frames[0], b.frames[0]) and np.array_equal(a.frames, b.frames)
    assert chain_record("x", a.chain, a.spans, 30.0) == chain_record("x", b.chain, b.spans, 30.0)
    other = record_chain_demonstration(1, seed=12, width=W, height=H, render=False)
    assert other.info["layout"] != a.info["layout"]
    # Another chain from the same seed: the same table (the layout stream does not depend on the chain).
    same_table = record_chain_demonstration("pick_give(box)", seed=11, width=W, height=H, render=False)
    assert same_table.info["layout"] == a.info["layout"]


def test_generate_chains_writes_the_ms_tcn_layout_and_chain_files(tmp_path):
    out = tmp_path / "chains"
    args = ["generate", "--out", str(out), "--chains", "2", "--per-task", "1", "--width", str(W)]
    assert main([*args, "--height", str(H), "--seed", "4", "--quiet"]) == 0
    assert read_mapping(out / "mapping.txt") == list(SUBTASKS)
    train = [n[:-4] for n in read_bundle(out / "splits" / "train.split1.bundle")]
    assert set(train) == {"chain2_0000", *(f"chain2_0000{s}" for s in ("_flip", "_bright", "_view"))}
    for vid in train:
        labels = (out / "groundTruth" / f"{vid}.txt").read_text().split()
        assert len(read_video(out / "videos" / f"{vid}.mp4")) == len(labels)
        chain = read_chain_file(out / "chains" / f"{vid}.json", CHAIN_SCENE)
        assert len(chain.chain) == 2 and chain.spans[-1][1] == len(labels)
        for t, (start, end) in zip(chain.chain.tasks, chain.spans):
            assert labels[start] == "reach" and labels[end - 1] == "retract"
            assert set(labels[start:end]) == set(TASK_SEQUENCES[t.task])
    flip = json.loads((out / "chains" / "chain2_0000_flip.json").read_text())
    assert flip["copy_of"] == "chain2_0000" and flip["mirrored"]
    meta = json.loads((out / "meta" / "chain2_0000.json").read_text())
    assert meta["outcome"]["success"] and parse_chain(meta["chain"], CHAIN_SCENE) == chain.chain
    assert json.loads((out / "dataset.json").read_text())["content"]["chains"] == [2]


@pytest.mark.parametrize("bad", ["0", "5", "two", "3-1"])
def test_bad_chain_lengths_are_refused_before_anything_is_written(tmp_path, capsys, bad):
    out = tmp_path / "never"
    with pytest.raises(SystemExit) as exc:
        main(["generate", "--out", str(out), "--chains", bad, "--per-task", "1", "--quiet"])
    assert exc.value.code == 2 and "--chains" in capsys.readouterr().err and not out.exists()
    with pytest.raises(ValueError, match="1 to 4 tasks"):
        DatasetConfig(out=out, per_task=1, chains=(5,))


def test_a_chain_file_naming_an_unknown_instance_is_refused(tmp_path):
    path = tmp_path / "bad.json"
    record = {
        "fps": 30.0,
        "tasks": [{"task": "pick_give", "args": {"object": "purple_bottle"}, "span": [0, 9]}],
    }
    path.write_text(json.dumps(record))
    with pytest.raises(ValueError, match="purple_bottle"):
        read_chain_file(path, CHAIN_SCENE)
    path.write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        read_chain_file(path, CHAIN_SCENE)


def test_bench_demo_prints_a_row_per_video_and_writes_them(tmp_path, capsys):
    out = tmp_path / "bench.json"
    args = [
        "bench-demo",
        "--chains",
        "1",
        "--seeds",
        "1",
        "--sim-only",
        "--width",
        str(W),
        "--height",
        str(H),
    ]
    assert main([*args, "--json", str(out)]) == 0
    assert "1/1 achieved without side effects" in capsys.readouterr().out
    (row,) = json.loads(out.read_text())["rows"]
    assert row["length"] == 1 and row["frames"] > 90 and row["success"] and row["rendered_cpu_s"] is None
