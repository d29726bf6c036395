"""The benchmarks that were scripts in benchmarks/ as commands: bench-mjcf, bench-reachability, bench-scale-out,
each run at a tiny size (a table on stdout, the JSON report), and refusing bad input before any work."""

from __future__ import annotations

import json

import pytest

from robosubtask_cli.main import main


def test_bench_mjcf_times_both_ways_and_reports_mjcf_limits(tmp_path, capsys):
    pytest.importorskip("dm_control")
    out = tmp_path / "mjcf.json"
    assert main(["bench-mjcf", "--repeats", "1", "--json", str(out)]) == 0
    assert "median ms" in capsys.readouterr().out
    report = json.loads(out.read_text())
    rows = report["median_ms"]
    assert [k for k in rows if k.startswith("compile_scene")] == [
        f"compile_scene {t} (MjSpec)" for t in ("pick_place", "pick_pour", "pick_give", "cleaning")
    ]
    assert all(ms > 0 for ms in rows.values())
    facts = report["mjcf_behaviour"]
    assert facts["attached joint name"] == "kinova_gen3/joint_1"
    assert facts["attach a scene part with mocap markers"].startswith("fails")


def test_bench_reachability_finds_every_sampled_goal_and_refuses_the_unreachable(tmp_path, capsys):
    out = tmp_path / "reach.json"
    assert main(["bench-reachability", "--samples", "4", "--json", str(out)]) == 0
    assert "unreachable goal" in capsys.readouterr().out
    report = json.loads(out.read_text())
    assert [c["reachable"] for c in report["checks"].values()] == [4, 4]  # all reachable by construction
    assert len(report["unreachable"]) == 5
    assert all(r["check_reason"] and r["final_error_mm"] > 20 for r in report["unreachable"])
    assert report["reachable_baseline"]["final_error_mm"] < 5 and not report["reachable_baseline"]["failure"]


def test_bench_scale_out_runs_generate_and_features(tmp_path, capsys):
    out = tmp_path / "scale.json"
    args = ["--per-task", "1", "--tasks", "pick_place", "--workers", "1", "--backends", "local"]
    assert main(["bench-scale-out", *args, "--size", "32", "24", "--json", str(out)]) == 0
    assert "demos/min" in capsys.readouterr().out
    (row,) = json.loads(out.read_text())["rows"]
    assert row["backend"] == "local" and row["demos"] == 1 and row["videos"] >= 1
    assert row["demos_per_min"] > 0 and row["features_videos_per_min"] > 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["bench-mjcf", "--repeats", "0"], "--repeats must be at least 1"),
        (["bench-reachability", "--json", "/nonexistent/dir/r.json"], "folder for --json does not exist"),
        (["bench-scale-out", "--per-task", "0"], "--per-task must be at least 1"),
    ],
)
def test_bad_input_is_refused_before_any_work(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_bench_particles_splits_the_pour_physics_and_reports_the_margins(tmp_path, capsys):
    out = tmp_path / "particles.json"
    assert (
        main(["bench-particles", "--episodes", "1", "--perception", "ground_truth", "--json", str(out)]) == 0
    )
    assert "no particle contacts" in capsys.readouterr().out
    report = json.loads(out.read_text())
    demo, execution = report["phases"]["demonstration"], report["phases"]["execution"]
    for phase in (demo, execution):
        assert phase["steps"] > 1000 and phase["particle_particle"] > 0 and phase["particle_other"] > 0
        assert 0 < phase["physics_cpu_s"] < phase["cpu_s"]
        # The particles' contacts cost time: the same states step faster without them.
        assert phase["probe_us no particle contacts"] < phase["probe_us as is"]
    assert demo["awake_particles"] < 20  # asleep in the resting bottle for part of the demonstration
    margins = report["margins"]["execution"]
    assert margins["needs_in"] == 0.7 and margins["min_in_target"] >= 0.7 and report["successes"] == 1


def test_bench_particles_refuses_zero_episodes(capsys):
    assert main(["bench-particles", "--episodes", "0"]) == 2
    assert "--episodes must be at least 1" in capsys.readouterr().err
