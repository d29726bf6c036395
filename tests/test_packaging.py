"""Packaging: every sub-package ships, and the Gen3 MJCF is package data."""

from __future__ import annotations

import tomllib
from pathlib import Path

from setuptools import find_packages

from robosubtask_env import gen3

ROOT = Path(__file__).resolve().parent.parent


def test_every_package_is_listed_in_pyproject() -> None:
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = set(
        find_packages(
            ROOT,
            include=[
                "robosubtask_env*",
                "skills*",
                "segmenter*",
                "robosubtask",
                "robosubtask.*",
                "robosubtask_cli*",
                "robosubtask_io*",
                "robosubtask_vision*",
            ],
        )
    )
    assert found <= listed, f"add to pyproject.toml [tool.setuptools] packages: {sorted(found - listed)}"


def test_gen3_mjcf_is_found_as_package_data() -> None:
    assert gen3.GEN3_XML.is_file() and gen3.GEN3_XML.name == "gen3.xml"
