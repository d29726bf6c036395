"""The built wheel is the whole system: installed outside the checkout, ``robosubtask run --task pick_give``
succeeds offline with only what the wheel holds (the Gen3 MJCF, the shipped segmenter and frame encoder).

The wheel is built from a copy of what pyproject.toml ships (so the checkout gets no ``build/`` or
``*.egg-info``), with the venv's own setuptools (``--no-build-isolation``) and no index: nothing is
downloaded. It is installed with ``pip --target`` into a folder that is put first on ``PYTHONPATH``; the
venv's editable install of a checkout stays in place, and the run checks that no module of the project was
imported from anywhere but that folder (the editable finder only answers what the path does not find, so a
sub-package missing from the wheel would be caught there).
"""

from __future__ import annotations

import fnmatch
import json
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
SETUPTOOLS = PYPROJECT["tool"]["setuptools"]
TOP_LEVEL = sorted({p.split(".")[0] for p in SETUPTOOLS["packages"]})
#: Package data that the run cannot do without, named here so that a pattern dropped from pyproject.toml
#: fails the test instead of emptying the expected set.
ESSENTIAL = (
    "robosubtask_env/assets/kinova_gen3/gen3.xml",
    "segmenter/weights/default.pt",
    "segmenter/weights/encoder.pt",
)

#: Runs ``python -m robosubtask_cli.main ARGS`` and prints, as the last line, where every module of the
#: project and the installed distribution's metadata came from.
DRIVER = """
import importlib.metadata, json, runpy, sys
tops, args = sys.argv[1].split(","), sys.argv[2:]
sys.argv = ["robosubtask", *args]
try:
    runpy.run_module("robosubtask_cli.main", run_name="__main__", alter_sys=True)
    code = 0
except SystemExit as exc:
    code = exc.code
from segmenter import shipped
from robosubtask_env import gen3
modules = {n: getattr(m, "__file__", None) for n, m in list(sys.modules.items()) if n.split(".")[0] in tops}
print(json.dumps({
    "code": code,
    "modules": modules,
    "data": [str(shipped.DEFAULT_CHECKPOINT), str(shipped.DEFAULT_ENCODER), str(gen3.GEN3_XML)],
    "dist": str(importlib.metadata.distribution("robosubtask").locate_file("")),
}))
"""


def _source_dir(package: str) -> Path:
    mapped = SETUPTOOLS.get("package-dir", {})
    return ROOT / mapped.get(package, package.replace(".", "/"))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel of this checkout (about 5 s)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for folder in {_source_dir(p).relative_to(ROOT).parts[0] for p in SETUPTOOLS["packages"]}:
        shutil.copytree(ROOT / folder, src / folder, ignore=shutil.ignore_patterns("__pycache__"))
    pip = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index", "-q"]
    built = subprocess.run([*pip, "-w", str(tmp / "dist"), str(src)], capture_output=True, text=True)
    assert built.returncode == 0, built.stdout + built.stderr
    (path,) = (tmp / "dist").glob("robosubtask-*.whl")
    return path


def test_the_wheel_holds_every_package_and_its_data(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    for package in SETUPTOOLS["packages"]:
        assert f"{package.replace('.', '/')}/__init__.py" in names, package
    for package, patterns in SETUPTOOLS["package-data"].items():
        src, dest = _source_dir(package), package.replace(".", "/")
        shipped = {
            f"{dest}/{p.relative_to(src).as_posix()}"
            for pattern in patterns
            for p in src.glob(pattern)
            if p.is_file()
        }
        assert shipped and shipped <= names, (package, sorted(shipped - names))
    assert set(ESSENTIAL) <= names
    # only the project's packages (and its metadata) at the top: no tests, docs or stray folders
    assert {n.split("/")[0] for n in names if not fnmatch.fnmatch(n.split("/")[0], "*.dist-info")} == set(
        TOP_LEVEL
    )


@pytest.mark.slow
def test_robosubtask_run_from_the_installed_wheel_outside_the_checkout(wheel: Path, tmp_path: Path) -> None:
    """One pick & give episode, default seed (about 25 s of CPU on the 2-core VM)."""
    site = tmp_path / "site"
    install = [sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "-q", "--target", str(site)]
    installed = subprocess.run([*install, str(wheel)], capture_output=True, text=True)
    assert installed.returncode == 0, installed.stdout + installed.stderr
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env.update(PYTHONPATH=str(site), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"), PYTHONNOUSERSITE="1")
    argv = ["run", "--task", "pick_give", "--out", str(tmp_path / "out"), "--quiet"]
    done = subprocess.run(
        [sys.executable, "-c", DRIVER, ",".join(TOP_LEVEL), *argv],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.stdout.strip(), done.stderr
    found = json.loads(done.stdout.strip().splitlines()[-1])
    assert found["code"] == 0, done.stdout + done.stderr
    modules = {n: Path(f).resolve() for n, f in found["modules"].items() if f is not None}
    outside = {n: str(f) for n, f in modules.items() if not f.is_relative_to(site.resolve())}
    assert not outside, f"imported from outside the installed wheel: {outside}"
    assert {"robosubtask_env", "segmenter", "skills", "robosubtask.pipeline"} <= set(found["modules"])
    site = site.resolve()
    assert all(Path(p).resolve().is_relative_to(site) and Path(p).is_file() for p in found["data"]), found
    assert Path(found["dist"]).resolve() == site  # the wheel's metadata, not the editable's
    report = json.loads((tmp_path / "out" / "pick_give" / "report.json").read_text())
    assert report["success"] is True and report["failure"] is None
    assert report["plan"] == report["demonstrated_plan"]
