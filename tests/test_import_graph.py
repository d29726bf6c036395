"""No import circles among the project's modules, function-level and ``TYPE_CHECKING`` imports included."""

from __future__ import annotations

from pathlib import Path

from import_graph import describe, find_cycle, import_graph, project_modules


def test_project_has_no_import_cycle() -> None:
    graph = import_graph()
    assert len(graph) > 50 and "skills.primitives.grasping" in graph
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle:\n" + describe(cycle, graph, project_modules())


def _package(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_cycle_through_a_function_level_import_is_found(tmp_path: Path) -> None:
    _package(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/a.py": "from pkg import b\n",
            "pkg/b.py": "def f():\n    from pkg.a import x  # noqa\n",
        },
    )
    graph = import_graph(tmp_path, ["pkg"])
    assert graph["pkg.a"] == {"pkg.b": 1} and graph["pkg.b"] == {"pkg.a": 2}
    cycle = find_cycle(graph)
    assert cycle == ["pkg.a", "pkg.b", "pkg.a"]
    assert "pkg/b.py:2" in describe(cycle, graph, project_modules(tmp_path, ["pkg"]), tmp_path)


def test_type_checking_and_relative_imports_count(tmp_path: Path) -> None:
    _package(
        tmp_path,
        {
            "pkg/__init__.py": "from pkg.sub.c import C\n",
            "pkg/sub/__init__.py": "",
            "pkg/sub/c.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..d import D\n",
            "pkg/d.py": "import numpy\nfrom .sub import c\nfrom . import sub, D0\n",
        },
    )
    graph = import_graph(tmp_path, ["pkg"])
    assert graph["pkg.sub.c"] == {"typing": 1, "pkg.d": 3}
    assert graph["pkg.d"] == {"numpy": 1, "pkg.sub.c": 2, "pkg.sub": 3, "pkg": 3}
    assert find_cycle(graph) == ["pkg", "pkg.sub.c", "pkg.d", "pkg"]  # D0 comes from pkg itself


def test_a_package_re_exporting_its_modules_is_no_cycle(tmp_path: Path) -> None:
    _package(
        tmp_path,
        {
            "pkg/__init__.py": "from pkg.a import A\nfrom pkg.b import B\n",
            "pkg/a.py": "from pkg.b import B\n",
            "pkg/b.py": "B = 1\n",
        },
    )
    assert find_cycle(import_graph(tmp_path, ["pkg"])) is None
