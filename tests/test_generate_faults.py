"""Faults of ``robosubtask generate`` found by probing it: a killed run's workers, two runs into one folder,
temporary files left behind. Each test drives the real command (a subprocess where the fault needs one)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from robosubtask_cli.main import main
from robosubtask_cli.parallel import run_jobs
from robosubtask_io import (
    PARTIAL_GLOB,
    FolderInUseError,
    folder_lock,
    partial_name,
)

SMALL = ["--per-task", "1", "--width", "32", "--height", "24", "--quiet"]
#: Ray's two node agents wait on the dead head's GCS before they exit; they run no job (see docs/scale-out.md).
RAY_AGENTS = ("ray::DashboardAgent", "ray::RuntimeEnvAgent")
#: How long the workers may outlive a kill -9 of the command (the fault was ~12 s of rendering on).
GRACE_S = {"local": 2.0, "ray": 6.0}
#: multiprocessing's resource tracker renders nothing: it exits once its pipe closes, after unlinking what the
#: dead workers left; on a loaded machine that took over 2 s (CI, load ~5), so it gets longer.
RESOURCE_TRACKER, TRACKER_GRACE_S = "multiprocessing.resource_tracker", 15.0


def _stat(pid: int) -> tuple[int, str] | None:
    """(parent pid, state) of a live process, None once it is gone (or a zombie)."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    state, ppid = text[text.rindex(")") + 2 :].split()[:2]
    return None if state in "ZX" else (int(ppid), state)


def _descendants(root: int) -> set[int]:
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (st := _stat(int(entry.name))) is not None:
            parents[int(entry.name)] = st[0]
    found, frontier = set(), {root}
    while frontier:
        frontier = {pid for pid, ppid in parents.items() if ppid in frontier} - found
        found |= frontier
    return found


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except (FileNotFoundError, ProcessLookupError):
        return ""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("backend", ["local", "ray"])
def test_kill_9_of_generate_ends_its_workers_and_a_second_run_is_refused(tmp_path, backend, capsys):
    if backend == "ray":
        pytest.importorskip("ray")
    out = tmp_path / "data"
    command = [sys.executable, "-m", "robosubtask_cli.main", "generate", "--out", str(out), *SMALL]
    env = {**os.environ, "MUJOCO_GL": "egl"}
    env.pop("RAY_ADDRESS", None)  # a local Ray, started by the command itself
    proc = subprocess.Popen(
        [*command, "--workers", "2", "--backend", backend],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 180
        # Once a worker has written (part of) a video, the workers are rendering.
        while not any((out / "videos").glob("*")):
            assert proc.poll() is None, "generate ended before it could be killed"
            assert time.monotonic() < deadline, "generate wrote no video in 180 s"
            time.sleep(0.2)
        # A second run into the folder that the first is writing refuses, naming the holder.
        assert main(["generate", "--out", str(out), *SMALL]) == 2
        assert f"pid {proc.pid}" in capsys.readouterr().err
        workers = _descendants(proc.pid)
        assert len(workers) >= 2
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    watched = {pid for pid in workers if not _cmdline(pid).startswith(RAY_AGENTS)}
    trackers = {pid for pid in watched if RESOURCE_TRACKER in _cmdline(pid)}
    for grace, pids in ((GRACE_S[backend], watched - trackers), (TRACKER_GRACE_S, trackers)):
        deadline = time.monotonic() + grace
        while (alive := {pid for pid in pids if _stat(pid) is not None}) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not alive, f"still running {grace} s after kill -9: {[_cmdline(p)[:80] for p in alive]}"
    with folder_lock(out):  # the kernel released the dead run's lock
        pass


def test_a_rerun_removes_stale_temporary_files_and_finishes(tmp_path):
    out = tmp_path / "data"
    stale = [
        out / "videos" / ".cleaning_0000.partial.mp4",  # the fixed name older versions used
        out / "videos" / ".cleaning_0000.partial-4242-0badf00d.mp4",
        out / "groundTruth" / ".cleaning_0000.txt.partial",
        out / "meta" / ".cleaning_0000.partial-4242-0badf00d.json",
        out / ".dataset.partial-4242-0badf00d.json",
    ]
    for path in stale:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"half a file")
    keep = out / "videos" / ".notes"
    keep.write_text("not ours")
    assert main(["generate", "--out", str(out), "--tasks", "cleaning", "--no-augment", *SMALL]) == 0
    assert not list(out.rglob(PARTIAL_GLOB))
    assert keep.is_file()
    assert (out / "videos" / "cleaning_0000.mp4").stat().st_size > 0
    assert (out / "groundTruth" / "cleaning_0000.txt").read_text().strip()


def test_temporary_names_are_unique_hidden_and_keep_the_suffix(tmp_path):
    target = tmp_path / "cleaning_0000.mp4"
    names = {partial_name(target) for _ in range(50)}
    assert len(names) == 50
    for name in names:
        assert name.parent == tmp_path and name.suffix == ".mp4" and name.name.startswith(".")
        assert name.match(PARTIAL_GLOB)


def test_folder_lock_refuses_a_second_holder_until_released(tmp_path):
    with folder_lock(tmp_path):
        with pytest.raises(FolderInUseError, match=rf"being written by .* pid {os.getpid()}"):
            with folder_lock(tmp_path):
                pass
    with folder_lock(tmp_path):  # free again once the first holder is done
        pass


def test_ray_backend_without_ray_refuses_before_writing(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now raises ImportError, as without the extra
    out = tmp_path / "data"
    assert main(["generate", "--out", str(out), "--backend", "ray", *SMALL]) == 2
    assert "pip install 'robosubtask[ray]'" in capsys.readouterr().err
    assert not out.exists()
    with pytest.raises(ValueError, match=r"pip install 'robosubtask\[ray\]'"):
        list(run_jobs(abs, [1, 2], workers=2, backend="ray"))
