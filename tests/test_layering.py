"""Dependencies point one way: the world never imports torch, the segmenter never imports MuJoCo."""

from __future__ import annotations

import subprocess
import sys

import pytest

CASES = [
    ("import robosubtask_env, robosubtask_env.env, robosubtask_env.demonstrator", "torch"),
    ("import segmenter, segmenter.models, segmenter.train, segmenter.extract.pipeline", "mujoco"),
    ("import segmenter, segmenter.models, segmenter.train, segmenter.extract.pipeline", "robosubtask_env"),
    # The CLI joins the layers and hands its job runner (robosubtask_cli.parallel) down as map_jobs.
    ("import robosubtask_env, robosubtask_env.demonstrator.dataset", "robosubtask_cli"),
    ("import segmenter, segmenter.extract.pipeline", "robosubtask_cli"),
]


@pytest.mark.parametrize(("statement", "forbidden"), CASES)
def test_layer_does_not_import(statement: str, forbidden: str) -> None:
    code = f"import sys; {statement}; print({forbidden!r} in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False", f"{statement!r} pulled in {forbidden}"
