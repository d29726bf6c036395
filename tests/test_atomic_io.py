"""The one atomic writer (robosubtask_io): all or nothing, umask permissions, no heavy imports, and the folder
lock that `robosubtask features` now shares with `generate`."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from robosubtask_cli.main import main
from robosubtask_env.demonstrator.video_writer import write_video
from robosubtask_io import (
    LOCK_NAME,
    FolderInUseError,
    atomic_path,
    folder_lock,
    save_npy,
    write_bytes,
    write_json,
    write_text,
)
from segmenter.extract.pipeline import extract_dataset


class Boom(Exception):
    pass


def _names(folder):
    return sorted(p.name for p in folder.iterdir())


def test_every_writer_round_trips(tmp_path):
    write_text(tmp_path / "a.txt", "héllo\n")
    write_bytes(tmp_path / "b.bin", b"\x00\x01")
    write_json(tmp_path / "deeper" / "c.json", {"a": [1, 2]}, indent=1)
    save_npy(tmp_path / "d.npy", np.arange(6.0).reshape(2, 3))
    assert (tmp_path / "a.txt").read_text(encoding="utf-8") == "héllo\n"
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert (tmp_path / "deeper" / "c.json").read_text() == json.dumps({"a": [1, 2]}, indent=1)
    assert np.array_equal(np.load(tmp_path / "d.npy"), np.arange(6.0).reshape(2, 3))
    assert _names(tmp_path) == ["a.txt", "b.bin", "d.npy", "deeper"]


def test_a_failing_write_leaves_neither_target_nor_temporary_file(tmp_path):
    with pytest.raises(TypeError):
        write_json(tmp_path / "r.json", {"bad": object()})
    with pytest.raises(Boom):
        with atomic_path(tmp_path / "plot.png") as tmp:
            tmp.write_bytes(b"half a png")
            assert tmp.parent == tmp_path and tmp.suffix == ".png" and tmp.name.startswith(".")
            raise Boom
    assert _names(tmp_path) == []


def test_overwrite_keeps_the_old_content_when_the_new_write_fails(tmp_path):
    target = tmp_path / "r.json"
    write_json(target, {"a": 3})
    with pytest.raises(TypeError):
        write_json(target, {"bad": object()})
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as tmp:
            tmp.write_text("{")
            raise KeyboardInterrupt
    assert json.loads(target.read_text()) == {"a": 3}
    assert _names(tmp_path) == ["r.json"]


def test_missing_parent_folder_is_an_error_only_when_asked(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_json(tmp_path / "missing" / "r.json", {}, make_parents=False)
    assert not (tmp_path / "missing").exists()


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o077])
def test_files_get_the_permissions_of_a_plain_open(tmp_path, umask):
    old = os.umask(umask)
    try:
        paths = [
            write_text(tmp_path / "t.txt", "x"),
            write_json(tmp_path / "j.json", {}),
            save_npy(tmp_path / "n.npy", np.zeros(2)),
        ]
        with atomic_path(tmp_path / "p.bin") as tmp:
            tmp.write_bytes(b"x")
        paths.append(tmp_path / "p.bin")
    finally:
        os.umask(old)
    for path in paths:
        assert path.stat().st_mode & 0o777 == 0o666 & ~umask, path


def test_importing_robosubtask_io_pulls_in_neither_mujoco_nor_torch():
    code = "import sys, robosubtask_io; print(sorted(m for m in ('mujoco', 'torch') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def _dataset(root):
    (root / "videos").mkdir(parents=True)
    (root / "groundTruth").mkdir()
    rng = np.random.default_rng(0)
    write_video(root / "videos" / "v0.mp4", rng.integers(0, 255, (6, 24, 32, 3), dtype=np.uint8))
    (root / "groundTruth" / "v0.txt").write_text("reach\n" * 6)


def test_features_refuses_a_second_run_into_a_locked_folder_and_clears_stale_partials(tmp_path, capsys):
    root = tmp_path / "data"
    _dataset(root)
    stale = [
        root / "features" / ".v0.partial-4242-0badf00d.npy",
        root / ".features.partial-4242-0badf00d.json",
    ]
    stale[0].parent.mkdir()
    for path in stale:
        path.write_bytes(b"left by a killed run")
    with folder_lock(root):  # another run is writing this folder
        with pytest.raises(FolderInUseError, match=f"being written by .* pid {os.getpid()}"):
            extract_dataset(root, extractor="grid", progress=False)
        assert main(["features", "--data", str(root), "--quiet"]) == 2
        assert f"{root} is being written" in capsys.readouterr().err
        assert not (root / "features" / "v0.npy").exists()
        assert all(path.exists() for path in stale)  # the holder's files are not touched
    report = extract_dataset(root, extractor="grid", progress=False)
    assert report.written == ["v0"] and np.load(root / "features" / "v0.npy").shape[1] == 6
    assert not any(path.exists() for path in stale)
    assert (root / LOCK_NAME).read_text() == ""  # released
