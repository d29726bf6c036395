"""The project's module import graph, read from the source with ``ast`` (no module is imported).

Every ``import`` and ``from ... import`` counts, wherever it stands: at module level, under
``if TYPE_CHECKING:`` or inside a function. ``from package import name`` is an edge to ``package.name`` when
that is a module of the project, else to ``package`` itself. An import of a module does not count as an
import of its parent packages (Python runs their ``__init__`` too, but a package importing its own
submodules is how a package re-exports, not a circle).
"""

from __future__ import annotations

import ast
from collections.abc import Iterable
from pathlib import Path

#: The project's packages, whose modules are the graph's nodes.
PACKAGES = (
    "robosubtask_env",
    "skills",
    "segmenter",
    "robosubtask",
    "robosubtask_cli",
    "robosubtask_io",
    "robosubtask_vision",
)
ROOT = Path(__file__).resolve().parent.parent


def project_modules(root: Path = ROOT, packages: Iterable[str] = PACKAGES) -> dict[str, Path]:
    """Dotted module name -> its file, for every ``.py`` file of ``packages`` under ``root``."""
    modules: dict[str, Path] = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = path
    return modules


def _imported(node: ast.Import | ast.ImportFrom, module: str, is_package: bool) -> list[str]:
    """Dotted names ``node`` imports (``from a import b`` gives ``a.b`` and ``a``; the caller keeps the
    ones that exist)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    base = node.module or ""
    if node.level:  # relative: from the importing module's package, one level up per extra dot
        package = module.split(".") if is_package else module.split(".")[:-1]
        package = package[: len(package) - (node.level - 1)]
        base = ".".join([*package, base] if base else package)
    return [f"{base}.{alias.name}" for alias in node.names] + [base]


def import_graph(root: Path = ROOT, packages: Iterable[str] = PACKAGES) -> dict[str, dict[str, int]]:
    """Module -> {project module it imports: line of the first such import}; and, under the key of each
    module, external top-level packages too (``"torch"``, ``"mujoco"`` ...), so layering rules can use it."""
    modules = project_modules(root, packages)
    graph: dict[str, dict[str, int]] = {}
    for module, path in modules.items():
        edges: dict[str, int] = {}
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Import | ast.ImportFrom):
                continue
            names = _imported(node, module, path.name == "__init__.py")
            if isinstance(node, ast.ImportFrom):  # `from a import b`: the module a.b if it is one, else a
                targets = [n for n in names[:-1] if n in modules]
                if len(targets) < len(names) - 1:
                    targets.append(names[-1])
            else:
                targets = names
            for name in targets:
                target = name if name in modules else name.split(".")[0]  # a project module, else a package
                if target and target != module:
                    edges.setdefault(target, node.lineno)
        graph[module] = edges
    return graph


def find_cycle(graph: dict[str, dict[str, int]]) -> list[str] | None:
    """One import cycle among the project's modules (``[a, b, ..., a]``), or ``None`` if there is none."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(module: str) -> list[str] | None:
        state[module] = 1
        path.append(module)
        for target in sorted(graph.get(module, {})):
            if target not in graph:
                continue  # an external package
            if state.get(target) == 1:
                return path[path.index(target) :] + [target]
            if target not in state:
                found = visit(target)
                if found:
                    return found
        state[module] = 2
        path.pop()
        return None

    for module in sorted(graph):
        if module not in state:
            found = visit(module)
            if found:
                return found
    return None


def describe(
    cycle: list[str], graph: dict[str, dict[str, int]], modules: dict[str, Path], root: Path = ROOT
) -> str:
    """The cycle, one edge a line, with the file and line of each import."""
    lines = []
    for a, b in zip(cycle, cycle[1:], strict=False):
        lines.append(f"  {a} -> {b}   ({modules[a].relative_to(root)}:{graph[a][b]})")
    return "\n".join(lines)
