"""``robosubtask run`` and ``robosubtask benchmark`` with the shipped checkpoint: files, schema, exit codes.

Everything is real: the simulated demonstration, its mp4, the grid features, the shipped segmenter, the
plan check, the skill library with camera perception and the env's predicates.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robosubtask_cli.main import main
from robosubtask_env.demonstrator.video_writer import write_video
from robosubtask_env.subtasks import TASK_SEQUENCES

REPORT_KEYS = {
    "task",
    "seed",
    "video",
    "labels",
    "plan",
    "demonstrated_plan",
    "steps",
    "success",
    "imitated",
    "failure",
    "timings",
}
TIMINGS = {"demonstration", "features", "segmentation", "plan", "execution", "total"}


def test_run_one_task_writes_a_judged_episode(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "--task", "cleaning", "--seed", "3", "--out", str(out), "--quiet"])
    report = json.loads((out / "cleaning" / "report.json").read_text())
    assert code == (0 if report["success"] else 1)
    assert REPORT_KEYS <= set(report)
    assert TIMINGS <= set(report["timings"])
    assert report["task"] == "cleaning" and report["seed"] == 3 and report["video"] is None
    assert report["demonstrated_plan"] == {"task": "cleaning", "steps": list(TASK_SEQUENCES["cleaning"])}
    assert report["plan"] == report["demonstrated_plan"], (
        "the shipped segmenter misread a fresh demonstration"
    )
    assert report["success"] and report["imitated"] and report["failure"] is None
    assert [s["label"] for s in report["steps"]] == list(TASK_SEQUENCES["cleaning"])
    assert all({"label", "ok", "seconds", "retries"} <= set(s) for s in report["steps"])
    for name in ("demo.mp4", "execution.mp4", "segmentation.png", "side_by_side.mp4"):
        assert (out / "cleaning" / name).stat().st_size > 1000, name
    from segmenter.extract.video import read_video

    assert len(read_video(out / "cleaning" / "demo.mp4")) == len(report["labels"])
    _check_side_by_side(out / "cleaning", report)
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "a temporary folder was left behind"
    assert "cleaning" in capsys.readouterr().out


def _check_side_by_side(folder: Path, report: dict) -> None:
    """side_by_side.mp4: both panels at 360 rows under the label band, as long as the longer timeline (30 fps
    output, demonstration at 30 fps, robot at 20 Hz), and each half of the band changes exactly where its
    label does (the demonstration's decoded label; the robot's executing step)."""
    from robosubtask.side_by_side import BAND_HEIGHT
    from segmenter.extract.video import read_video

    assert report["side_by_side"] == "side_by_side.mp4" and report["timings"]["side_by_side"] > 0
    video = read_video(folder / "side_by_side.mp4").astype(np.int16)
    labels, control_steps = report["labels"], report["control_steps"]
    assert video.shape[1:] == (BAND_HEIGHT + 360, 480 + 480, 3)  # 160x120 demo scaled to the 480x360 render
    assert len(video) == int(np.ceil(max(len(labels) / 30, control_steps / 20) * 30 - 1e-6))
    assert all(s["retries"] == 0 for s in report["steps"]), (
        "a retry adds a '(retry)' label: pick another seed"
    )
    # a new label moves ~5 grey levels on average over its half of the band; the same one < 0.3 (keyframes)
    diff = np.abs(np.diff(video[:, :BAND_HEIGHT], axis=0))
    demo_band, robot_band = diff[:, :, :480].mean(axis=(1, 2, 3)), diff[:, :, 480:].mean(axis=(1, 2, 3))
    demo_changes = {k for k in range(1, len(labels)) if labels[k] != labels[k - 1]}
    step_ends = np.cumsum([s["seconds"] for s in report["steps"]])[:-1]
    robot_changes = {int(np.ceil(t * 30 - 1e-6)) for t in step_ends}
    assert {int(k) + 1 for k in np.flatnonzero(demo_band > 1.0)} == demo_changes
    assert {int(k) + 1 for k in np.flatnonzero(robot_band > 1.0)} == robot_changes


def _grey_video(path: Path, frames: int = 60) -> Path:
    write_video(path, np.full((frames, 120, 160, 3), 128, dtype=np.uint8))
    return path


def _no_demonstration(kind: str, path: Path, frames: int = 450) -> Path:
    """A video as long as a demonstration that shows none: grey, black, noise or one demo frame frozen."""
    rng = np.random.default_rng(0)
    if kind == "noise":
        video = rng.integers(0, 256, (frames, 120, 160, 3), dtype=np.uint8)
    elif kind == "frozen":
        from robosubtask_env.demonstrator import record_demonstration

        first = np.asarray(record_demonstration("pick_place", 4).frames[0])
        video = np.repeat(first[None], frames, axis=0)
    else:
        video = np.full((frames, 120, 160, 3), {"grey": 128, "black": 0}[kind], dtype=np.uint8)
    write_video(path, video)
    return path


@pytest.mark.parametrize(
    "kind, why",
    [
        ("grey", "nothing moves"),
        ("black", "nothing moves"),
        ("frozen", "nothing moves"),
        ("noise", "training video"),
    ],
)
def test_run_says_a_long_non_demonstration_shows_none(tmp_path, kind, why, capsys):
    # Grammar decoding reads every one of these as some task (grey: pick & place, noise: pick & give with a
    # large margin) and its agreement with the model stays high; the input check must refuse them.
    video = _no_demonstration(kind, tmp_path / "in.mp4")
    out = tmp_path / "out"
    assert main(["run", "--video", str(video), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "shows no demonstration" in err and why in err
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("kind", ["text", "empty", "missing", "no_task"])
def test_run_refuses_a_bad_video_and_writes_nothing(tmp_path, kind, capsys):
    video = tmp_path / "in.mp4"
    if kind == "text":
        video.write_text("not a video at all\n")
    elif kind == "empty":
        video.write_bytes(b"")
    elif kind == "no_task":
        _grey_video(video)
    out = tmp_path / "out"
    code = main(["run", "--video", str(video), "--out", str(out), "--quiet"])
    assert code == 2
    assert not out.exists() or not any(out.iterdir())
    assert "error:" in capsys.readouterr().err


def test_run_refuses_an_unknown_task_and_a_bad_checkpoint(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "--task", "juggle", "--out", str(out), "--quiet"]) == 2
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"\x00" * 64)
    assert main(["run", "--task", "cleaning", "--checkpoint", str(bad), "--out", str(out), "--quiet"]) == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert "juggle" in err and "bad.pt" in err


def _rows(path: Path) -> dict:
    table = json.loads(path.read_text())["tasks"]
    keep = ("episodes", "plan_success", "video_success", "imitated", "failures")
    return {t: {k: r[k] for k in keep} for t, r in table.items()}


def test_benchmark_table_is_the_same_for_one_and_two_workers(tmp_path, capsys):
    one, two = tmp_path / "w1.json", tmp_path / "w2.json"
    base = ["benchmark", "--episodes", "2", "--tasks", "cleaning", "--quiet", "--seed", "5"]
    assert main([*base, "--workers", "1", "--json", str(one)]) == 0
    assert main([*base, "--workers", "2", "--json", str(two)]) == 0
    report = json.loads(one.read_text())
    row = report["tasks"]["cleaning"]
    assert {
        "episodes",
        "plan_success",
        "video_success",
        "imitated",
        "failures",
        "seconds_mean",
        "seconds_p95",
    } <= set(row)
    assert row["episodes"] == 2 and all(
        0.0 <= row[k] <= 1.0 for k in ("plan_success", "video_success", "imitated")
    )
    assert report["config"]["episodes"] == 2 and report["config"]["workers"] == 1
    assert _rows(one) == _rows(two)
    strip = [
        {k: v for k, v in e.items() if k not in ("timings", "cpu_seconds", "plan_seconds")}
        for e in report["episodes"]
    ]
    other = json.loads(two.read_text())["episodes"]
    assert strip == [
        {k: v for k, v in e.items() if k not in ("timings", "cpu_seconds", "plan_seconds")} for e in other
    ]
    assert "cleaning" in capsys.readouterr().out


def test_benchmark_floor_fails_the_command(tmp_path, capsys):
    code = main(
        ["benchmark", "--episodes", "1", "--tasks", "cleaning", "--quiet", "--min-video-success", "1.01"]
    )
    assert code == 1
    assert "under the floor" in capsys.readouterr().err


def test_benchmark_refuses_an_unknown_variation_profile(tmp_path, capsys):
    out = tmp_path / "b.json"
    assert main(["benchmark", "--episodes", "1", "--variation", "nosuch", "--json", str(out), "--quiet"]) == 2
    assert not out.exists() and "nosuch" in capsys.readouterr().err


def test_run_refuses_an_unknown_variation_profile_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--task", "cleaning", "--variation", "nosuch", "--out", str(out), "--quiet"]) == 2
    assert not out.exists() and "nosuch" in capsys.readouterr().err
