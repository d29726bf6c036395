"""The product for chains: ``run --chain``, ``run --video`` on a chain video, ``benchmark --chain``.

Everything is real: the simulated chain demonstration and its mp4, the shipped segmenter's chain decoding, the
grounding on the video's frames, the chain plan, the skills with camera perception and the chain judge.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robosubtask_cli.main import main

#: report.json's chain fields (issue 21) besides the single-task ones.
CHAIN_KEYS = {
    "chain",
    "chain_length",
    "task_spans",
    "chain_margin",
    "chain_margin_per_frame",
    "runner_up",
    "low_confidence",
    "grounding",
    "task_verdicts",
    "side_effects",
    "demonstrated_chain",
    "demonstrated_spans",
    "reading",
}
CHAIN_TIMINGS = {
    "demonstration",
    "features",
    "segmentation",
    "parse",
    "grounding",
    "plan",
    "execution",
    "total",
}


def chain_dataset_video(folder: Path, chain: str | int, seed: int, vid: str = "chain1_0000") -> Path:
    """A chain dataset's video: ``videos/<vid>.mp4``, ``chains/<vid>.json`` and ``groundTruth/<vid>.txt``."""
    from robosubtask_env.demonstrator import record_chain_demonstration, write_video
    from robosubtask_env.demonstrator.chain_file import chain_record, write_chain_file
    from robosubtask_env.demonstrator.demonstrate import FPS

    demo = record_chain_demonstration(chain, seed)
    for sub in ("videos", "chains", "groundTruth"):
        (folder / sub).mkdir(parents=True, exist_ok=True)
    video = folder / "videos" / f"{vid}.mp4"
    write_video(video, demo.frames, FPS)
    write_chain_file(folder / "chains" / f"{vid}.json", chain_record(vid, demo.chain, demo.spans, FPS))
    (folder / "groundTruth" / f"{vid}.txt").write_text("".join(f"{x}\n" for x in demo.labels))
    return video


def test_grounding_scores_count_only_the_tasks_decoded_in_place():
    from robosubtask_cli.chain_benchmark import grounding_scores

    shown = [
        {"task": "pick_pour", "source": "green_bottle", "target": "red_cup", "place": "blue_coaster"},
        {"task": "cleaning", "patch": "dirt_left"},
        {"task": "pick_give", "object": "box"},
    ]
    read = [
        {"task": "pick_pour", "source": "green_bottle", "target": "red_cup", "place": "pink_coaster"},
        {"task": "cleaning", "patch": "dirt_left"},
        {"task": "pick_place", "object": "box", "target": "white_coaster"},  # another task: not scored
    ]
    assert grounding_scores(shown, read) == {"objects": [1, 1], "targets": [1, 2]}
    assert grounding_scores(shown, None) == {"objects": [0, 0], "targets": [0, 0]}
    unsettled = [{"task": "pick_give", "object": None}]
    assert grounding_scores([shown[2]], unsettled) == {"objects": [0, 1], "targets": [0, 0]}


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--chain", "5"], "--chain must be 1-4"),
        (["--chain", "2", "--task", "cleaning"], "neither --video nor --task"),
        (["--reading", "oracle"], "--reading oracle is for chains"),
    ],
)
def test_run_refuses_bad_chain_options(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert main(["run", *argv, "--out", str(out), "--quiet"]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_chain_file_naming_an_unknown_instance_is_bad_input(tmp_path, capsys):
    from robosubtask_env.demonstrator.video_writer import write_video

    for sub in ("videos", "chains"):
        (tmp_path / sub).mkdir()
    video = tmp_path / "videos" / "c.mp4"
    write_video(video, np.full((40, 120, 160, 3), 128, dtype=np.uint8))
    record = {
        "id": "c",
        "fps": 30.0,
        "frames": 40,
        "chain": "pick_give(purple_bottle)",
        "tasks": [{"task": "pick_give", "args": {"object": "purple_bottle"}, "span": [0, 40]}],
    }
    (tmp_path / "chains" / "c.json").write_text(json.dumps(record))
    out = tmp_path / "out"
    assert main(["run", "--video", str(video), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "c.json" in err and "unknown instance 'purple_bottle'" in err
    assert not out.exists()
    bench = ["benchmark", "--chain", "0", "--episodes", "1", "--quiet"]
    assert main(bench) == 2 and "--chain lengths must be 1-4" in capsys.readouterr().err


def test_run_chain_oracle_executes_the_demonstrated_chain(tmp_path, capsys):
    """The ORACLE reading (the demonstration's own chain): the execution side alone, judged per task."""
    out = tmp_path / "run"
    argv = ["run", "--chain", "1", "--reading", "oracle", "--seed", "0", "--perception", "ground_truth"]
    code = main([*argv, "--out", str(out), "--quiet"])
    report = json.loads((out / "chain" / "report.json").read_text())
    assert code == (0 if report["success"] else 1)
    assert CHAIN_KEYS <= set(report) and CHAIN_TIMINGS <= set(report["timings"])
    assert report["reading"] == "oracle" and report["chain_length"] == 1
    assert report["chain"] == report["demonstrated_chain"] and len(report["chain"]) == 1
    assert report["plan"]["steps"] == report["demonstrated_plan"]["steps"]
    assert report["success"] and report["imitated"], report["failure"]
    (verdict,) = report["task_verdicts"]
    assert verdict["done"] and verdict["task"] == report["chain"][0]["task"]
    assert report["side_effects"] == []
    assert report["demonstrated_spans"] == [[0, len(report["labels"])]]
    for name in ("demo.mp4", "execution.mp4", "segmentation.png", "side_by_side.mp4"):
        assert (out / "chain" / name).stat().st_size > 1000, name
    assert "1/1 episodes succeeded" in capsys.readouterr().out


def test_a_chain_video_round_trips_through_run_video(tmp_path, capsys):
    """A chain dataset video (its chain file gives the truth) is read as a chain and executed in the chain env:
    the video of ``run --chain 1 --seed 0`` (pick_give(green_bottle), which the shipped segmenter reads)."""
    from robosubtask.pipeline import chain_tag, demo_seed

    video = chain_dataset_video(tmp_path / "data", 1, seed=demo_seed(0, chain_tag(1)))
    out = tmp_path / "run"
    code = main(["run", "--video", str(video), "--out", str(out), "--quiet"])
    report = json.loads((out / "chain" / "report.json").read_text())
    assert report["demonstrated_chain"] == [{"task": "pick_give", "object": "green_bottle"}]
    assert report["chain"] == report["demonstrated_chain"], report["failure"]
    assert code == (0 if report["success"] else 1)
    assert CHAIN_KEYS <= set(report) and CHAIN_TIMINGS <= set(report["timings"])
    assert report["reading"] == "video" and report["video"] == str(video)
    assert report["chain_margin"] is not None and isinstance(report["low_confidence"], bool)
    (task,) = report["grounding"]["tasks"]
    evidence = task["evidence"]["object"]  # the frame and image position the instance was read from
    assert 0 <= evidence["frame"] < len(report["labels"]) and len(evidence["xy"]) == 2
    assert report["task_spans"][0][0] == 0 and report["task_spans"][-1][1] == len(report["labels"])
    assert report["success"] and report["imitated"] and report["task_verdicts"][0]["done"], report["failure"]
    assert (out / "chain" / "segmentation.png").stat().st_size > 1000
    assert "pick_give(green_bottle)" in capsys.readouterr().out


def test_a_chain_scene_video_without_motion_is_refused(tmp_path, capsys):
    from robosubtask.scene_check import shows_chain_scene
    from robosubtask_env.demonstrator import record_chain_demonstration
    from robosubtask_env.demonstrator.video_writer import write_video

    first = np.asarray(record_chain_demonstration(1, 5).frames[0])
    assert shows_chain_scene(first)
    video = tmp_path / "still.mp4"
    write_video(video, np.repeat(first[None], 450, axis=0))
    out = tmp_path / "out"
    assert main(["run", "--video", str(video), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "shows no demonstration" in err and "nothing moves" in err
    assert not out.exists() or not any(out.iterdir())


def test_benchmark_chain_on_one_episode_writes_its_metrics(tmp_path, capsys):
    path = tmp_path / "chain.json"
    argv = ["benchmark", "--chain", "1", "--episodes", "1", "--seed", "2", "--quiet", "--json", str(path)]
    code = main(argv)
    body = json.loads(path.read_text())
    row = body["chains"]["1"]
    keys = {
        "episodes",
        "video_success",
        "sequence_accuracy",
        "object_grounding_accuracy",
        "target_grounding_accuracy",
        "failures",
        "seconds_mean",
        "cpu_seconds_mean",
    }
    assert keys <= set(row) and row["episodes"] == 1 and body["complete"]
    (episode,) = body["episodes"]
    assert code == 0 and episode["cpu_seconds"] > 0
    assert row["video_success"] == float(episode["video_success"])
    assert episode["demonstrated"] and episode["sequence_correct"] == (
        [t["task"] for t in episode["read"] or []] == [t["task"] for t in episode["demonstrated"]]
    )
    assert "chain" in capsys.readouterr().out


def test_a_single_task_video_keeps_the_single_task_path(tmp_path, capsys):
    """Without --task a single-task video decodes as a chain of one task outside the chain scene: run reads it
    as before (the single-task report, in OUT/<task>/)."""
    from robosubtask.pipeline import demo_seed
    from robosubtask.scene_check import shows_chain_scene
    from robosubtask_env.demonstrator import record_demonstration, write_video
    from robosubtask_env.demonstrator.demonstrate import FPS

    demo = record_demonstration("pick_give", demo_seed(0, "pick_give"))
    assert not shows_chain_scene(np.asarray(demo.frames[0]))
    video = tmp_path / "give.mp4"
    write_video(video, demo.frames, FPS)
    out = tmp_path / "run"
    code = main(["run", "--video", str(video), "--out", str(out), "--quiet", "--perception", "ground_truth"])
    report = json.loads((out / "pick_give" / "report.json").read_text())
    assert code == 0 and report["success"] and report["plan"]["task"] == "pick_give"
    assert "chain" not in report and report["decoding"] == "grammar"
    assert not (out / "chain").exists()
