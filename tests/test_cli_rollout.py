"""``robosubtask rollout`` and ``robosubtask perception-error``: the scripted-rollout benchmark in small."""

from __future__ import annotations

import json

import pytest

from robosubtask_cli.main import main
from robosubtask_env.subtasks import TASK_SEQUENCES


def test_rollout_all_tasks_with_camera_perception(tmp_path, capsys):
    """The CI floor: one camera-perception episode per task, each must succeed."""
    report = tmp_path / "report.json"
    assert main(["rollout", "--task", "all", "--episodes", "1", "--seed", "7", "--json", str(report)]) == 0
    out = capsys.readouterr().out
    data = json.loads(report.read_text())
    assert data["perception"] == "camera" and data["seed"] == 7
    assert set(data["tasks"]) == set(TASK_SEQUENCES)
    for task, row in data["tasks"].items():
        assert row["episodes"] == 1 and row["successes"] == 1 and row["success_rate"] == 1.0, row["failures"]
        assert row["step_failures"] == {} and row["mean_wall_s"] > 0 and row["mean_cpu_s"] > 0
        episode = row["episodes_detail"][0]
        assert episode["cpu_s"] == row["mean_cpu_s"]
        assert episode["seed"] == 7 and episode["success"] is True
        assert [s["skill"] for s in episode["steps"]] == list(TASK_SEQUENCES[task])
        assert task in out
    assert not list(tmp_path.glob(".*.tmp"))


def test_rollout_ground_truth_and_library_folder(tmp_path, capsys):
    assert main(["skill-library", str(tmp_path / "lib")]) == 0
    assert (tmp_path / "lib" / "library.json").is_file() and (tmp_path / "lib" / "pour.tilt.json").is_file()
    report = tmp_path / "gt.json"
    args = ["rollout", "--task", "cleaning", "--episodes", "2", "--perception", "ground_truth"]
    video = tmp_path / "clean.mp4"
    assert (
        main([*args, "--library", str(tmp_path / "lib"), "--json", str(report), "--video", str(video)]) == 0
    )
    assert video.stat().st_size > 10_000 and not list(tmp_path.glob(".clean*"))
    row = json.loads(report.read_text())["tasks"]["cleaning"]
    assert row["episodes"] == 2 and row["success_rate"] == 1.0
    assert [e["seed"] for e in row["episodes_detail"]] == [0, 1]


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--episodes", "0"], "--episodes must be at least 1"),
        (["--json", "/nonexistent/dir/r.json"], "folder for --json does not exist"),
        (["--library", "/nonexistent/lib"], "no skill library"),
    ],
)
def test_rollout_bad_arguments_exit_2(extra, message, capsys):
    assert main(["rollout", "--task", "pick_place", *extra]) == 2
    assert message in capsys.readouterr().err


def test_perception_error_is_below_a_centimetre(tmp_path, capsys):
    report = tmp_path / "perr.json"
    assert main(["perception-error", "--episodes", "1", "--seed", "2", "--json", str(report)]) == 0
    roles = json.loads(report.read_text())["roles"]
    assert {"pick_place/object", "pick_pour/target", "pick_give/hand"} <= set(roles)
    for key, row in roles.items():
        assert row["missed"] == 0 and row["max_mm"] < 10.0, key
    assert "mean mm" in capsys.readouterr().out
