"""Every ``examples/*.py`` runs as a user would run it and writes its files (convention: examples/README.md).

Each script gets ``OUT_DIR`` as its only argument and runs from another working folder; it must exit 0 within
the time limit and leave readable output in ``OUT_DIR``. New examples are picked up by the glob.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import imageio.v2 as imageio
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
#: Seconds a single example may take here (each is meant to finish in under a minute on 2 cores).
TIME_LIMIT = 180


def _check_output(path: Path) -> None:
    assert path.stat().st_size > 0, f"{path} is empty"
    if path.suffix == ".png":
        assert imageio.imread(path).std() > 5, f"{path} is a blank picture"
    elif path.suffix == ".json":
        json.loads(path.read_text())
    elif path.suffix == ".mp4":
        from segmenter.extract.video import read_video

        assert len(read_video(path, max_width=64)) > 1, f"{path} has no motion"


def test_the_examples_are_found() -> None:
    names = {p.name for p in EXAMPLES}
    assert {"env_basics.py", "plan_with_skills.py", "custom_skill.py", "vector_envs.py"} <= names
    assert (ROOT / "examples" / "README.md").is_file()


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs_and_writes_its_files(script: Path, tmp_path: Path) -> None:
    work = tmp_path / "work"
    work.mkdir()
    out = work / "out"  # also where a script that writes to ./out would put its files
    env = {
        **os.environ,
        "MUJOCO_GL": "egl",
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    done = subprocess.run(
        [sys.executable, str(script), str(out)],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIME_LIMIT,
        check=False,
    )
    assert done.returncode == 0, (
        f"{script.name} exited {done.returncode}:\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
    )
    files = [p for p in out.rglob("*") if p.is_file()] if out.is_dir() else []
    assert files, f"{script.name} wrote nothing into its output folder"
    for path in files:
        _check_output(path)
    assert sorted(p.name for p in work.iterdir()) == ["out"], "the example wrote outside its output folder"
