"""Friction a new user met: help texts and defaults, --version, Ctrl-C, plan from `segment --json`,
unreadable checkpoints and cut-off feature files."""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import signal
import subprocess
import sys
import time
from importlib.metadata import version
from pathlib import Path

import pytest

from robosubtask_cli.main import build_parser, main

ROOT = Path(__file__).resolve().parents[1]


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_top_level_help_describes_the_tool_and_version_is_the_package_version(capsys) -> None:
    with pytest.raises(SystemExit) as done:
        main(["--help"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert "Entry point" not in out and "demonstration video" in out and "Kinova Gen3" in out
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"robosubtask {version('robosubtask')}"


def test_every_command_help_shows_every_default() -> None:
    commands = _subcommands()
    assert {"render", "segment", "plan", "imitate", "execute"} <= set(commands)
    for name, sub in commands.items():
        text = " ".join(sub.format_help().split())
        for action in sub._actions:
            default = action.default
            if not action.option_strings or default is None or default is False or default == []:
                continue
            if default == argparse.SUPPRESS:
                continue
            shown = str(default) if not isinstance(default, tuple | list) else str(default[0])
            assert shown in text, f"`robosubtask {name} --help` hides the default of {action.dest}"
        # an option whose help already names its default is not told it twice
        assert "(default: 10) (default" not in text


def test_ctrl_c_in_a_command_is_one_line_and_exit_130(monkeypatch, tmp_path, capsys) -> None:
    def interrupted(self, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("robosubtask_env.env.RoboSubtaskEnv.reset", interrupted)
    assert main(["render", "--task", "cleaning", "--out", str(tmp_path), "--quiet"]) == 130
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == ["interrupted: robosubtask render stopped by Ctrl-C"]
    assert not list(tmp_path.iterdir())


def test_ctrl_c_inside_a_ctypes_call_is_an_interrupt_too(monkeypatch, tmp_path, capsys) -> None:
    # Ctrl-C while ctypes converts an argument (EGL's eglMakeCurrent while a frame renders) reaches Python as
    # an ArgumentError naming KeyboardInterrupt; CI once saw it as a traceback and exit 1
    def interrupted(self, **kwargs):
        raise ctypes.ArgumentError("argument 2: KeyboardInterrupt: ")

    monkeypatch.setattr("robosubtask_env.env.RoboSubtaskEnv.reset", interrupted)
    assert main(["render", "--task", "cleaning", "--out", str(tmp_path), "--quiet"]) == 130
    assert capsys.readouterr().err.strip().splitlines() == [
        "interrupted: robosubtask render stopped by Ctrl-C"
    ]

    def broken(self, **kwargs):
        raise ctypes.ArgumentError("argument 1: TypeError: wrong type")

    monkeypatch.setattr("robosubtask_env.env.RoboSubtaskEnv.reset", broken)
    with pytest.raises(ctypes.ArgumentError):
        main(["render", "--task", "cleaning", "--out", str(tmp_path), "--quiet"])


def test_ctrl_c_as_a_real_signal_in_a_subprocess(tmp_path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    data = tmp_path / "data"
    cmd = [sys.executable, "-m", "robosubtask_cli.main", "generate", "--out", str(data), "--per-task", "5"]
    proc = subprocess.Popen(
        cmd,
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # a shell's background job inherits SIGINT ignored, and Python then never raises KeyboardInterrupt
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 120
        while not (data / "videos").is_dir() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)  # the command made its folders: it is running, demonstrations are rendering
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert err.strip().splitlines()[-1] == "interrupted: robosubtask generate stopped by Ctrl-C"


CLEAN_FRAMES = ["Reach"] * 5 + ["wipe"] * 6 + ["Withdraw"] * 4
GIVE_FRAMES = ["reach"] * 3 + ["pick"] * 3 + ["give"] * 3 + ["retract"] * 3


def _segment_json(path: Path, videos: dict[str, list[str]]) -> Path:
    """The JSON `robosubtask segment --json` writes: {name: {"frame_labels", "sequence"}}."""
    data = {
        name: {"frame_labels": labels, "sequence": sorted(set(labels))} for name, labels in videos.items()
    }
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def test_plan_reads_the_json_of_segment(tmp_path, capsys) -> None:
    one = _segment_json(tmp_path / "seg.json", {"clean_07": CLEAN_FRAMES})
    assert main(["plan", str(one)]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["task"] == "cleaning" and plan["steps"] == ["reach", "wipe", "retract"]
    assert [s["start"] for s in plan["segments"]] == [0, 5, 11]

    several = _segment_json(tmp_path / "two.json", {"clean_07": CLEAN_FRAMES, "give_02": GIVE_FRAMES})
    assert main(["plan", str(several)]) == 2
    err = capsys.readouterr().err
    assert "2 videos" in err and "--video" in err and "give_02" in err
    assert main(["plan", str(several), "--video", "give_02", "--task", "pick_give"]) == 0
    assert json.loads(capsys.readouterr().out)["steps"] == ["reach", "pick", "give", "retract"]
    assert main(["plan", str(several), "--video", "nope"]) == 2
    assert "no video 'nope'" in capsys.readouterr().err

    (tmp_path / "other.json").write_text('{"task": "cleaning"}')
    assert main(["plan", str(tmp_path / "other.json")]) == 2
    assert "segment --json" in capsys.readouterr().err
    (tmp_path / "cut.json").write_text('{"clean_07": {"frame_labels": ["reach", ')
    assert main(["plan", str(tmp_path / "cut.json")]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    text = tmp_path / "labels.txt"
    text.write_text("\n".join(CLEAN_FRAMES))
    assert main(["plan", str(text)]) == 0  # plain label files as before
    capsys.readouterr()
    assert main(["plan", str(text), "--video", "x"]) == 2
    assert "applies to the JSON" in capsys.readouterr().err


def test_execute_runs_a_plan_file_and_reports(tmp_path, capsys) -> None:
    labels = tmp_path / "labels.txt"
    labels.write_text("\n".join(CLEAN_FRAMES))
    assert main(["plan", str(labels)]) == 0
    plan = tmp_path / "plan.json"
    plan.write_text(capsys.readouterr().out)
    report, video = tmp_path / "run.json", tmp_path / "run.mp4"
    argv = ["execute", str(plan), "--seed", "4", "--perception", "ground_truth", "--quiet"]
    assert main([*argv, "--json", str(report), "--video", str(video)]) == 0
    out = capsys.readouterr().out
    assert "cleaning seed 4: success=True" in out
    data = json.loads(report.read_text())
    assert data["success"] is True and data["seed"] == 4 and data["task"] == "cleaning"
    assert [s["skill"] for s in data["steps"]] == ["reach", "wipe", "retract"]
    from segmenter.extract.video import read_video

    frames = read_video(video)
    assert len(frames) == data["control_steps"] + 1 and frames[0].std() > 5


def test_execute_exit_codes_for_a_failed_run_and_bad_input(tmp_path, capsys) -> None:
    from skills.library import default_library
    from skills.primitives import Retract

    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"task": "pick_give", "steps": ["reach", "pick", "give", "retract"]}))
    library = default_library()  # a reach that must finish in 0.1 s cannot: the run fails, exit 1
    reach = library.get("reach")
    library.add(type(reach)(dmps=reach.dmps, params={**reach.params, "timeout_s": 0.1}), replace=True)
    assert isinstance(library.get("retract"), Retract)
    library.save(tmp_path / "lib")
    argv = ["execute", str(plan), "--perception", "ground_truth", "--library", str(tmp_path / "lib")]
    assert main([*argv, "--json", str(tmp_path / "r.json")]) == 1
    assert "success=False" in capsys.readouterr().out
    data = json.loads((tmp_path / "r.json").read_text())
    assert data["success"] is False and data["failed_step"] == "0:reach"

    bad = tmp_path / "bad.json"
    for content, message in (
        ('{"task": "pick_give", "steps": ["reach", "give"]}', "bad.json"),
        ('{"steps": "reach"}', "is not a plan"),
        ("reach\npick\n", "is not a plan"),
    ):
        bad.write_text(content)
        assert main(["execute", str(bad)]) == 2
        assert message in capsys.readouterr().err
    assert main(["execute", str(tmp_path / "missing.json")]) == 2
    assert "plan file not found" in capsys.readouterr().err
    assert main(["execute", str(plan), "--video", str(tmp_path / "no" / "x.mp4")]) == 2
    assert "folder for --video" in capsys.readouterr().err


def test_render_shows_progress_on_a_terminal_only(monkeypatch, tmp_path, capsys) -> None:
    argv = ["render", "--task", "cleaning", "--out", str(tmp_path), "--size", "64", "48"]
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(argv) == 0
    assert "render cleaning (1/1)" in capsys.readouterr().err
    assert main([*argv, "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)  # piped: no bar either
    assert main(argv) == 0
    assert capsys.readouterr().err == ""


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory) -> tuple[Path, Path]:
    """A synthetic feature dataset and a one-epoch, tiny checkpoint trained on it."""
    root = tmp_path_factory.mktemp("synth")
    data, ckpt = root / "data", root / "tiny.pt"
    assert main(["synth-data", "--out", str(data), "--per-task", "3"]) == 0
    argv = [
        "train",
        "--data",
        str(data),
        "--epochs",
        "1",
        "--stages",
        "1",
        "--layers",
        "2",
        "--channels",
        "8",
    ]
    assert main([*argv, "--quiet", "--out", str(ckpt)]) == 0
    return data, ckpt


def _cut(path: Path, keep: float) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


def test_cut_off_feature_files_are_named(tiny_dataset, tmp_path, capsys) -> None:
    import shutil

    data, ckpt = tiny_dataset
    capsys.readouterr()
    copy = tmp_path / "data"
    shutil.copytree(data, copy)
    test_video = (copy / "splits" / "test.split1.bundle").read_text().split()[0].removesuffix(".txt")
    half = copy / "features" / f"{test_video}.npy"
    _cut(half, 0.5)
    assert main(["evaluate", "--data", str(copy), "--checkpoint", str(ckpt)]) == 2
    err = capsys.readouterr().err
    assert str(half) in err and "cut off" in err and len(err.strip().splitlines()) == 1
    assert main(["segment", str(half), "--checkpoint", str(ckpt)]) == 2
    assert str(half) in capsys.readouterr().err
    half.write_bytes(b"")  # an empty file: was an uncaught EOFError
    assert main(["segment", str(half), "--checkpoint", str(ckpt)]) == 2
    assert f"feature file {half} is empty" in capsys.readouterr().err
    train_video = (copy / "splits" / "train.split1.bundle").read_text().split()[0].removesuffix(".txt")
    header_only = copy / "features" / f"{train_video}.npy"
    _cut(header_only, 0.001)
    assert (
        main(["train", "--data", str(copy), "--epochs", "1", "--quiet", "--out", str(tmp_path / "x.pt")]) == 2
    )
    assert str(header_only) in capsys.readouterr().err
    assert not (tmp_path / "x.pt").exists()


def test_a_file_that_is_not_a_checkpoint_is_one_line_without_unsafe_advice(tiny_dataset, tmp_path, capsys):
    import torch

    data, _ = tiny_dataset
    features = next((data / "features").glob("*.npy"))
    notes, empty, other, cut = (tmp_path / n for n in ("notes.pt", "empty.pt", "other.pt", "cut.pt"))
    notes.write_text("hello")
    empty.write_bytes(b"")
    torch.save({"model": argparse.Namespace(x=1)}, other)  # a pickle of arbitrary objects
    cut.write_bytes(tiny_dataset[1].read_bytes()[:2000])
    for path, reason in (
        (notes, "not a PyTorch file"),
        (empty, "empty"),
        (other, "other objects"),
        (cut, "cut-off or corrupt"),
        (features, "NumPy .npy array"),
    ):
        assert main(["segment", str(features), "--checkpoint", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.strip().splitlines() == [err.strip()], err
        assert f"{path} is not a segmenter checkpoint" in err and reason in err
        assert "weights_only" not in err and "allow_pickle" not in err


def test_segment_help_states_the_feature_size_of_the_default_features() -> None:
    from segmenter.extract.default import GridExtractor

    text = " ".join(_subcommands()["segment"].format_help().split())
    assert str(sum(GridExtractor().dims)) in text and "(2048, T)" not in text
