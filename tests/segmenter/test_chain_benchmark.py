"""bench-chain-decode and its measurements: timing rows, synthetic readings scored against their truth, the
threshold sweep, and real-video readings from a dataset folder with chain files."""

import argparse
import json

import numpy as np
import pytest
from segtest_helpers import LABELS, TASKS, tiny_payload

from robosubtask_cli import chain_decode_bench
from segmenter.chain_benchmark import real_readings, summarise, synthetic_readings, threshold_sweep
from segmenter.checkpoint import save_checkpoint
from segmenter.inference import Segmenter

SEQS = {task: [LABELS.index(s) for s in seq] for task, seq in TASKS.items()}


def test_synthetic_readings_are_right_when_clean_and_the_sweep_is_monotone():
    dur = np.full(len(LABELS), 4)
    clean = synthetic_readings(SEQS, dur, 0.3, 0, 6, seed=1)
    assert all(r["right"] and r["frame_accuracy"] > 0.95 for r in clean)
    assert 1 <= min(len(r["truth"]) for r in clean) and max(len(r["truth"]) for r in clean) <= 4
    noisy = synthetic_readings(SEQS, dur, 8.0, 2, 6, seed=1, burst_frames=6)
    assert summarise(noisy)["chain_accuracy"] < summarise(clean)["chain_accuracy"] == 1.0
    sweep = threshold_sweep(clean + noisy, [0.0, 0.05, 1e9])
    assert (
        sweep[0]["flagged_right"] == 0.0 and sweep[-1]["flagged_right"] == sweep[-1]["flagged_wrong"] == 1.0
    )
    assert [s["flagged_right"] for s in sweep] == sorted(s["flagged_right"] for s in sweep)


def fake_chain_dataset(root, rng):
    """Two 'videos' (random 6-channel features) with their frame labels and chain files."""
    for name, chain in (("chain1_0000", ["cleaning"]), ("chain2_0000", ["pick_give", "cleaning"])):
        labels = [x for task in chain for s in TASKS[task] for x in [s] * 12]
        for sub in ("features", "groundTruth", "chains"):
            (root / sub).mkdir(parents=True, exist_ok=True)
        np.save(root / "features" / f"{name}.npy", rng.normal(size=(6, len(labels))).astype(np.float32))
        (root / "groundTruth" / f"{name}.txt").write_text("\n".join(labels) + "\n")
        (root / "chains" / f"{name}.json").write_text(json.dumps({"tasks": [{"task": t} for t in chain]}))


def test_real_readings_compare_each_video_with_its_chain_file(tmp_path):
    fake_chain_dataset(tmp_path, np.random.default_rng(0))
    rows = real_readings(Segmenter(tiny_payload(True)), tmp_path, tmp_path / "chains")
    assert [r["video"] for r in rows] == ["chain1_0000", "chain2_0000"]
    assert rows[1]["truth"] == ["pick_give", "cleaning"] and rows[1]["right"] == (
        rows[1]["tasks"] == rows[1]["truth"]
    )
    assert all(0.0 <= r["frame_accuracy"] <= 1.0 and r["margin_per_frame"] >= 0 for r in rows)
    with pytest.raises(FileNotFoundError, match="no video of"):
        real_readings(Segmenter(tiny_payload(True)), tmp_path / "features", tmp_path / "chains")


def test_bench_chain_decode_prints_tables_and_writes_json(tmp_path, capsys):
    fake_chain_dataset(tmp_path / "data", np.random.default_rng(1))
    ck = save_checkpoint(tmp_path / "m.pt", tiny_payload(True))
    parser = argparse.ArgumentParser()
    chain_decode_bench.register(parser.add_subparsers(dest="command", required=True))
    argv = ["bench-chain-decode", "--checkpoint", ck, "--frames", "40", "--repeats", "1", "--noise", "1"]
    argv += [
        "--chains",
        "3",
        "--burst-frames",
        "3",
        "--data",
        tmp_path / "data",
        "--json",
        tmp_path / "b.json",
    ]
    args = parser.parse_args([str(a) for a in argv])
    args.chains_dir = str(tmp_path / "data" / "chains")
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "| frames | max_tasks |" in out and "Real chain videos" in out
    report = json.loads((tmp_path / "b.json").read_text())
    assert [r["max_tasks"] for r in report["timing"]] == [1, 2, 3, 4]
    assert report["synthetic"][0]["readings"] == 3 and len(report["real"]) == 2
    assert "real_sweep" in report and report["threads"] == 1
    args.frames, args.noise = [], []  # the real videos alone
    assert args.func(args) == 0
    report = json.loads((tmp_path / "b.json").read_text())
    assert report["timing"] == [] and "synthetic" not in report and len(report["real"]) == 2
    with pytest.raises(ValueError, match="--burst-frames and --threads must be >= 1"):
        args.burst_frames = 0
        args.func(args)
