"""``robosubtask imitate``: video -> features -> segmentation -> plan -> execution, and its bad input.

The segmenter is a stand-in that returns fixed frame labels (a trained checkpoint for the 1536-d grid
features would take minutes to make); everything else is real: feature extraction from an mp4, the plan
check, the skill library in the task's env, the env's success predicate.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robosubtask.side_by_side import BAND_HEIGHT
from robosubtask_cli import imitate_commands
from robosubtask_cli.main import main
from robosubtask_env.demonstrator.video_writer import write_video
from segmenter.extract.video import read_video
from segmenter.inference import Segmentation


class FixedSegmenter:
    """Labels every video with the same frame-level sequence, checking the features it is given."""

    def __init__(self, labels: list[str]) -> None:
        self.labels = labels
        self.calls: list[tuple[int, int]] = []

    def segment(self, features: np.ndarray, median_window: int = 3, name: str = "input") -> Segmentation:
        assert features.ndim == 2 and np.isfinite(features).all()
        self.calls.append(features.shape)
        n = features.shape[1]
        per = np.array_split(np.arange(n), len(self.labels))
        labels = [lab for lab, idx in zip(self.labels, per, strict=True) for _ in idx]
        out = []
        for lab in labels:
            if not out or out[-1] != lab:
                out.append(lab)
        return Segmentation(labels, out)


@pytest.fixture()
def video(tmp_path):
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 255, size=(24, 48, 64, 3), dtype=np.uint8)
    path = tmp_path / "demo.mp4"
    write_video(path, frames)
    return path


def _use(monkeypatch, labels):
    fake = FixedSegmenter(labels)

    def load(cls, path, extractor=None):
        fake.loaded = path
        return fake

    monkeypatch.setattr("segmenter.inference.Segmenter.from_checkpoint", classmethod(load))
    return fake


def test_imitate_executes_the_inferred_plan(monkeypatch, video, tmp_path, capsys):
    fake = _use(monkeypatch, ["reach", "wipe", "retract"])
    report = tmp_path / "imitate.json"
    args = ["imitate", str(video), "--checkpoint", "unused.pt", "--perception", "ground_truth", "--seed", "3"]
    assert main([*args, "--json", str(report)]) == 0
    assert fake.calls and fake.calls[0][1] == 24  # features of every frame of the video
    data = json.loads(report.read_text())
    assert data["videos"] == 1 and data["successes"] == 1
    row = data["rows"][0]
    assert row["task"] == "cleaning" and row["seed"] == 3 and row["success"] is True
    assert [s["label"] for s in row["execution"]["steps"]] == ["reach", "wipe", "retract"]
    assert "1/1 videos executed successfully" in capsys.readouterr().out


def test_imitate_reports_an_invalid_plan_without_executing(monkeypatch, video, tmp_path, capsys):
    _use(monkeypatch, ["reach", "pour", "retract"])  # reach -> pour breaks every task's grammar
    report = tmp_path / "bad.json"
    assert main(["imitate", str(video), "--checkpoint", "x.pt", "--json", str(report)]) == 1
    row = json.loads(report.read_text())["rows"][0]
    assert row["success"] is False and row["task"] is None and "no valid plan" in row["error"]
    assert "execution" not in row
    assert "0/1" in capsys.readouterr().out


def test_imitate_bad_input_is_named(tmp_path, capsys):
    assert main(["imitate", str(tmp_path / "missing.mp4"), "--checkpoint", "x.pt"]) == 2
    assert "missing.mp4" in capsys.readouterr().err
    (tmp_path / "notes.txt").write_text("x")
    assert main(["imitate", str(tmp_path / "notes.txt"), "--checkpoint", "x.pt"]) == 2
    assert "not a video" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["imitate", str(tmp_path / "empty"), "--checkpoint", "x.pt"]) == 2
    assert "no video" in capsys.readouterr().err


def test_imitate_missing_checkpoint_and_folder_input(video, tmp_path, capsys):
    assert imitate_commands.collect_videos([str(video.parent)]) == [video]
    assert main(["imitate", str(video.parent), "--checkpoint", str(tmp_path / "none.pt")]) == 2
    assert "none.pt" in capsys.readouterr().err


def test_imitate_compares_the_plan_with_the_ground_truth_of_a_dataset_video(monkeypatch, tmp_path, capsys):
    rng = np.random.default_rng(1)
    (tmp_path / "videos").mkdir()
    (tmp_path / "groundTruth").mkdir()
    for name in ("clean", "give"):
        write_video(
            tmp_path / "videos" / f"{name}.mp4", rng.integers(0, 255, (24, 48, 64, 3), dtype=np.uint8)
        )
    (tmp_path / "groundTruth" / "clean.txt").write_text(
        "\n".join(["reach"] * 8 + ["wipe"] * 8 + ["retract"] * 8)
    )
    (tmp_path / "groundTruth" / "give.txt").write_text(
        "\n".join(lab for lab in ("reach", "pick", "give", "retract") for _ in range(6))
    )
    _use(monkeypatch, ["reach", "wipe", "retract"])
    report = tmp_path / "r.json"
    argv = ["imitate", str(tmp_path / "videos"), "--checkpoint", "x.pt", "--seed", "3", "--json", str(report)]
    assert main(argv) == 0
    data = json.loads(report.read_text())
    clean, give = data["rows"]
    assert clean["demo_task"] == "cleaning" and clean["imitated"] is True
    # The robot executes a cleaning plan well, but the demonstration was a hand-over: not an imitation.
    assert give["success"] is True and give["demo_task"] == "pick_give" and give["imitated"] is False
    assert data["with_ground_truth"] == 2 and data["imitated"] == 1
    assert "1/2 executed the demonstrated sub-task sequence" in capsys.readouterr().out
    (tmp_path / "groundTruth" / "give.txt").write_text("retract\nreach\n")
    assert main(argv) == 2
    out = capsys.readouterr()
    assert "give.txt" in out.err and "clean.mp4" not in out.out  # refused before anything ran


def test_an_unreadable_video_is_a_row_and_the_batch_goes_on(monkeypatch, video, tmp_path, capsys):
    _use(monkeypatch, ["reach", "wipe", "retract"])
    broken = tmp_path / "broken.mp4"
    broken.write_bytes(b"not really an mp4")
    report = tmp_path / "r.json"
    argv = ["imitate", str(broken), str(video), "--checkpoint", "x.pt", "--perception", "ground_truth"]
    assert main([*argv, "--json", str(report), "--video", str(tmp_path / "rec")]) == 1  # one video failed
    data = json.loads(report.read_text())
    bad, good = data["rows"]
    assert bad["success"] is False and "unreadable video" in bad["error"] and "broken.mp4" in bad["error"]
    assert good["success"] is True and data["complete"] is True and data["successes"] == 1
    # --video DIR: the executed episode was recorded, the unreadable one has no recording
    frames = read_video(good["recording"])
    assert Path(good["recording"]).name == "demo.mp4" and len(frames) == good["execution"]["control_steps"]
    assert frames.shape[1:] == (360, 480, 3) and frames[-1].std() > 5
    recorded = sorted(p.name for p in (tmp_path / "rec").iterdir())
    assert "recording" not in bad and recorded == ["demo.mp4", "demo.side_by_side.mp4"]
    # the 24-frame 64x48 video scaled to the render's 360 rows beside it, as long as the execution
    both = read_video(good["side_by_side"])
    assert both.shape[1:] == (BAND_HEIGHT + 360, 480 + 480, 3)
    assert len(both) == int(np.ceil(good["execution"]["control_steps"] * 30 / 20 - 1e-6))
    assert "1/2 videos executed successfully" in capsys.readouterr().out


def test_the_report_keeps_finished_rows_when_a_batch_is_interrupted(monkeypatch, video, tmp_path, capsys):
    _use(monkeypatch, ["reach", "wipe", "retract"])
    real = imitate_commands.imitate_video
    calls = []

    def second_interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(imitate_commands, "imitate_video", second_interrupted)
    report = tmp_path / "r.json"
    argv = ["imitate", str(video), str(video), "--checkpoint", "x.pt", "--perception", "ground_truth"]
    assert main([*argv, "--json", str(report)]) == 130
    data = json.loads(report.read_text())
    assert data["complete"] is False and data["videos"] == 1 and data["total_videos"] == 2
    assert data["rows"][0]["success"] is True
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary file left


def test_imitate_takes_a_dataset_split(monkeypatch, tmp_path, capsys):
    rng = np.random.default_rng(2)
    for sub in ("videos", "groundTruth", "splits"):
        (tmp_path / sub).mkdir()
    for name in ("a", "b", "c"):
        write_video(
            tmp_path / "videos" / f"{name}.mp4", rng.integers(0, 255, (12, 32, 32, 3), dtype=np.uint8)
        )
        (tmp_path / "groundTruth" / f"{name}.txt").write_text(
            "\n".join(["reach"] * 4 + ["wipe"] * 4 + ["retract"] * 4)
        )
    (tmp_path / "splits" / "test.split1.bundle").write_text("c.txt\na.txt\n")
    fake = _use(monkeypatch, ["reach", "wipe", "retract"])
    report = tmp_path / "r.json"
    argv = ["imitate", "--data", str(tmp_path), "--split", "test", "--checkpoint", "x.pt"]
    assert main([*argv, "--perception", "ground_truth", "--json", str(report)]) == 0
    rows = json.loads(report.read_text())["rows"]
    assert [Path(r["video"]).name for r in rows] == ["c.mp4", "a.mp4"] and len(fake.calls) == 2
    assert all(r["imitated"] for r in rows)
    assert main(["imitate", "--data", str(tmp_path), "--split", "val", "--checkpoint", "x.pt"]) == 2
    assert "val.split1.bundle" in capsys.readouterr().err
    assert main(["imitate", "--checkpoint", "x.pt"]) == 2
    assert "--data DIR" in capsys.readouterr().err


def test_without_checkpoint_imitate_uses_the_shipped_one(monkeypatch, video, tmp_path, capsys):
    shipped = tmp_path / "shipped.pt"
    monkeypatch.setattr("segmenter.shipped.DEFAULT_CHECKPOINT", shipped)
    assert main(["imitate", str(video)]) == 2  # not there: a clear error, nothing run
    assert "shipped segmenter checkpoint is missing" in capsys.readouterr().err
    shipped.write_bytes(b"stand-in")
    fake = _use(monkeypatch, ["reach", "wipe", "retract"])
    assert main(["imitate", str(video), "--perception", "ground_truth"]) == 0
    assert fake.loaded == str(shipped)
