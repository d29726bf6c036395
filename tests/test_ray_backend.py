"""``--backend ray`` on a local Ray with 2 CPUs: the same results as the local process pool, byte for byte."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest

from robosubtask_cli.main import main
from robosubtask_cli.parallel import run_jobs

ray = pytest.importorskip("ray")

GENERATE = ["--per-task", "1", "--width", "32", "--height", "24", "--seed", "5", "--workers", "2", "--quiet"]


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    """One local Ray for the module (run_jobs starts it on first use), shut down after it."""
    with pytest.MonkeyPatch.context() as patch:
        patch.delenv("RAY_ADDRESS", raising=False)
        yield
    ray.shutdown()


def _cube(x: int) -> tuple[int, int]:
    return x, x**3


def _die_once(marker: str) -> int:
    """Kill the worker process the first time (as a crash or an out-of-memory kill would), then succeed."""
    path = Path(marker)
    if not path.exists():
        path.write_text("died once")
        os._exit(1)
    return os.getpid()


def _refuse(x: int) -> int:
    raise ValueError(f"job {x} is bad")


def _digests(folder: Path) -> dict[str, str]:
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir()) if p.is_file()
    }


def test_run_jobs_on_ray_gives_what_the_local_pool_gives():
    jobs = list(range(7))
    local = sorted(run_jobs(_cube, jobs, workers=2))
    on_ray = list(run_jobs(_cube, jobs, workers=2, backend="ray"))
    assert sorted(on_ray) == local == [(i, (i, i**3)) for i in jobs]


def test_ray_reruns_a_job_whose_worker_died(tmp_path):
    marker = tmp_path / "marker"
    [(index, pid)] = list(run_jobs(_die_once, [str(marker)], workers=2, backend="ray"))
    assert index == 0 and marker.read_text() == "died once" and pid != os.getpid()


def test_a_job_error_is_raised_as_its_own_class():
    with pytest.raises(ValueError, match="job 3 is bad"):
        list(run_jobs(_refuse, [3], workers=2, backend="ray"))


def test_generate_and_features_on_ray_match_the_local_backend_and_resume(tmp_path, capsys):
    folders = {}
    for backend in ("local", "ray"):
        out = tmp_path / backend
        assert main(["generate", "--out", str(out), "--backend", backend, *GENERATE]) == 0
        assert main(["features", "--data", str(out), "--backend", backend, "--workers", "2", "--quiet"]) == 0
        folders[backend] = out
    local, on_ray = folders["local"], folders["ray"]
    labels = _digests(local / "groundTruth")
    assert len(labels) == 16  # 4 tasks x (1 demonstration + 3 augmented copies), all for training
    assert _digests(on_ray / "groundTruth") == labels
    for sub in ("splits", "meta", "videos"):
        assert _digests(on_ray / sub) == _digests(local / sub), sub
    # OpenCV's DIS flow differs from run to run in the last float32 bits (on either backend): features agree
    # to rounding only.
    for path in sorted((local / "features").glob("*.npy")):
        assert np.allclose(np.load(on_ray / "features" / path.name), np.load(path), rtol=0, atol=1e-5), (
            path.name
        )
    # A rerun on Ray renders only what is missing, and the same bytes again.
    victim = on_ray / "groundTruth" / "pick_pour_0000.txt"
    victim.unlink()
    capsys.readouterr()
    assert main(["generate", "--out", str(on_ray), "--backend", "ray", *GENERATE]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (summary["rendered"], summary["skipped"]) == (1, 3)
    assert _digests(on_ray / "groundTruth") == labels
    assert not list(on_ray.rglob(".*.partial*"))


def test_benchmark_on_ray_matches_the_local_backend(tmp_path, capsys):
    """One episode per task through the whole from-video benchmark, on a local 2-CPU Ray and on the pool."""
    keep = ("task", "seed", "plan_success", "video_success", "imitated", "failure", "plan", "retried")
    tables = {}
    for backend in ("local", "ray"):
        out = tmp_path / f"{backend}.json"
        argv = [
            "benchmark",
            "--episodes",
            "1",
            "--workers",
            "2",
            "--backend",
            backend,
            "--quiet",
            "--seed",
            "7",
        ]
        assert main([*argv, "--json", str(out)]) in (0, 1)
        report = json.loads(out.read_text())
        tables[backend] = (
            {
                t: {k: v for k, v in r.items() if not k.startswith("seconds") and "seconds" not in k}
                for t, r in report["tasks"].items()
            },
            [{k: e[k] for k in keep} for e in report["episodes"]],
        )
    assert len(tables["local"][1]) == 4
    assert tables["ray"] == tables["local"]


def test_collect_on_ray_records_what_one_process_records(tmp_path):
    """A 2-episode Minari dataset recorded by Ray workers equals the one recorded in this process."""
    minari = pytest.importorskip("minari")
    from robosubtask_cli.minari_dataset import datasets_root

    argv = ["collect", "--task", "pick_give", "--episodes", "2", "--perception", "ground_truth", "--quiet"]
    episodes = {}
    for backend, workers in (("local", "1"), ("ray", "2")):
        root = tmp_path / backend
        assert main([*argv, "--root", str(root), "--backend", backend, "--workers", workers]) == 0
        with datasets_root(root):
            dataset = minari.load_dataset("robosubtask/pick_give/expert-v0")
        episodes[backend] = [
            (e.observations["robot"]["qpos"], e.actions, e.rewards, e.infos["subtask"])
            for e in dataset.iterate_episodes()
        ]
    assert len(episodes["ray"]) == 2
    for mine, theirs in zip(episodes["ray"], episodes["local"], strict=True):
        for a, b in zip(mine, theirs, strict=True):
            np.testing.assert_array_equal(a, b)
