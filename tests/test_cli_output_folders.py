"""Every command that writes a report checks the report's folder before its long run, with one message."""

import time

import pytest

from robosubtask_cli.main import main

MISSING = "/nonexistent/dir"


@pytest.mark.parametrize(
    "argv, what",
    [
        (["rollout", "--task", "pick_place", "--episodes", "50", "--json", f"{MISSING}/r.json"], "--json"),
        (["rollout", "--task", "pick_place", "--video", f"{MISSING}/r.mp4"], "--video"),
        (["perception-error", "--episodes", "50", "--json", f"{MISSING}/r.json"], "--json"),
        (["bench-perception", "--layouts", "50", "--json", f"{MISSING}/r.json"], "--json"),
        (["bench-grasp", "--seeds", "0-29", "--json", f"{MISSING}/r.json"], "--json"),
        (["imitate", "no_such_video.mp4", "--json", f"{MISSING}/r.json"], "--json"),
        (["skill-library", f"{MISSING}/lib"], "the library"),
    ],
)
def test_missing_report_folder_fails_at_once(argv, what, capsys):
    t0 = time.perf_counter()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"folder for {what} does not exist: {MISSING}" in err
    assert time.perf_counter() - t0 < 30  # before any episode: 50 rollouts would take minutes


def test_execute_checks_its_report_folder_before_the_plan(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    plan.write_text('{"task": "pick_place", "steps": ["reach", "pick", "move", "place", "retract"]}')
    assert main(["execute", str(plan), "--json", f"{MISSING}/r.json"]) == 2
    assert f"folder for --json does not exist: {MISSING}" in capsys.readouterr().err
