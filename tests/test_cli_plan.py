"""The ``robosubtask plan`` command, in-process and once as a subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from robosubtask_cli.main import main

ROOT = Path(__file__).resolve().parents[1]
POUR_FRAMES = ["Reach"] * 4 + ["grasp"] * 3 + ["move"] * 5 + ["Tilt"] * 6 + ["move"] * 2 + ["place"] * 3
POUR_FRAMES += ["Withdraw"] * 4
POUR_STEPS = ["reach", "pick", "move", "pour", "move", "place", "retract"]


@pytest.fixture()
def pour_file(tmp_path) -> Path:
    path = tmp_path / "pour.txt"
    path.write_text("\n".join(POUR_FRAMES) + "\n", encoding="utf-8")
    return path


def test_plan_prints_canonical_json(pour_file, capsys):
    assert main(["plan", str(pour_file)]) == 0
    out = capsys.readouterr()
    data = json.loads(out.out)
    assert data["task"] == "pick_pour" and data["steps"] == POUR_STEPS
    assert [s["start"] for s in data["segments"]] == [0, 4, 7, 12, 18, 20, 23]
    assert out.err == ""
    assert main(["plan", str(pour_file), "--task", "pick_pour"]) == 0


def test_task_mismatch_exits_2_with_message_on_stderr(pour_file, capsys):
    assert main(["plan", str(pour_file), "--task", "pick_place"]) == 2
    out = capsys.readouterr()
    assert out.out == ""
    assert "transition move -> pour at frame 12" in out.err


def test_missing_file_and_bad_median_exit_2(tmp_path, pour_file, capsys):
    assert main(["plan", str(tmp_path / "nothing.txt")]) == 2
    assert "labels file not found" in capsys.readouterr().err
    assert main(["plan", str(pour_file), "--median", "4"]) == 2
    assert "positive odd integer" in capsys.readouterr().err
    assert main(["plan", str(pour_file), "--task", "juggling"]) == 2
    assert "unknown task" in capsys.readouterr().err


def test_median_option_repairs_a_glitch(tmp_path, capsys):
    frames = list(POUR_FRAMES)
    frames[9] = "pick"  # one wrong frame inside the first move
    path = tmp_path / "glitch.txt"
    path.write_text("\n".join(frames), encoding="utf-8")
    assert main(["plan", str(path)]) == 2
    assert "frame 9" in capsys.readouterr().err
    assert main(["plan", str(path), "--median", "3"]) == 0
    assert json.loads(capsys.readouterr().out)["steps"] == POUR_STEPS


def test_plan_as_subprocess(pour_file):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run(
        [sys.executable, "-m", "robosubtask_cli.main", "plan", str(pour_file), "--task", "pick-pour"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert set(data) == {"task", "steps", "segments"}
    assert data["task"] == "pick_pour" and data["steps"] == POUR_STEPS
