"""Dependencies point one way: the world never imports torch, the segmenter never imports MuJoCo.

Two checks: what importing a layer pulls in at run time, and what any of its files imports anywhere (the
source's import graph, function-level imports included, :mod:`import_graph`).
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from import_graph import import_graph

CASES = [
    ("import robosubtask_env, robosubtask_env.env, robosubtask_env.demonstrator", "torch"),
    ("import segmenter, segmenter.models, segmenter.train, segmenter.extract.pipeline", "mujoco"),
    ("import segmenter, segmenter.models, segmenter.train, segmenter.extract.pipeline", "robosubtask_env"),
    # The CLI joins the layers and hands its job runner (robosubtask_cli.parallel) down as map_jobs.
    ("import robosubtask_env, robosubtask_env.demonstrator.dataset", "robosubtask_cli"),
    ("import segmenter, segmenter.extract.pipeline", "robosubtask_cli"),
    # The product layer (the pipeline a user imports) sits below the command line.
    ("import robosubtask, robosubtask.pipeline, robosubtask.side_by_side", "robosubtask_cli"),
]


@pytest.mark.parametrize(("statement", "forbidden"), CASES)
def test_layer_does_not_import(statement: str, forbidden: str) -> None:
    code = f"import sys; {statement}; print({forbidden!r} in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False", f"{statement!r} pulled in {forbidden}"


#: Layer -> packages that no file of it imports, wherever the import stands.
FORBIDDEN = {
    "segmenter": ("mujoco", "robosubtask_env", "skills", "robosubtask_cli"),
    "robosubtask_env": ("torch", "segmenter", "skills", "robosubtask_cli"),
    "skills": ("torch", "segmenter", "robosubtask_cli"),
    "robosubtask_io": ("mujoco", "torch", "robosubtask_env", "skills", "segmenter", "robosubtask_cli"),
    "robosubtask_vision": ("mujoco", "torch", "robosubtask_env", "skills", "segmenter", "robosubtask_cli"),
    "robosubtask": ("robosubtask_cli",),
}


@pytest.fixture(scope="module")
def graph() -> dict[str, dict[str, int]]:
    return import_graph()


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_layer_source_does_not_import(layer: str, graph: dict[str, dict[str, int]]) -> None:
    files = [m for m in graph if m.split(".")[0] == layer]
    assert files, f"no modules found for {layer}"
    bad = [
        f"{module} imports {target} (line {line})"
        for module in files
        for target, line in graph[module].items()
        if target.split(".")[0] in FORBIDDEN[layer]
    ]
    assert not bad, "\n".join(bad)
