"""The architecture as the imports show it: no cycles, and every floor imports only the floors below.

Floors (a module may import its own floor and those below it):

0. ``walker.types``, ``walker.errors``, ``walker.params``, ``walker.defaults``: plain data
1. ``walker.geometry`` (kernels), ``walker.world``, ``walker.observation``, the YAML reader, the
   geometry checks of files and the environments of world files (``walker.files.yamlfile``,
   ``walker.files.worldcheck``, ``walker.files.envfile``), the plugin protocols (``walker.protocol``)
2. ``walker.geometry.visibility``, ``walker.geometry.visindex``, ``walker.geometry.potential``
3. the plugins: ``walker.paths``, ``walker.resets``, ``walker.controllers`` (controllers never see
   physics or the frame loop)
4. ``walker.files.worldfile`` (it checks settings against the plugins' parameter tables),
   ``walker.files.bundle``, ``walker.files.worldgen``, ``walker.files.bigworlds``,
   ``walker.simulation``
5. ``walker.files.studyfile``, ``walker.files.trace``, ``walker.analysis``, ``walker.pictures``,
   ``walker.live`` (live rooms: a session of the simulation, recorded as traces)
6. ``walker.cli``, ``walker`` (the front door)

Imports inside functions count too: a lazy import hides a cycle from Python, not from a reader.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

FLOORS = [
    ("walker.types", "walker.errors", "walker.params", "walker.defaults", "walker.registry"),
    ("walker.geometry.kernels", "walker.geometry", "walker.world", "walker.observation",
     "walker.files", "walker.files.yamlfile", "walker.files.worldcheck", "walker.files.envfile",
     "walker.files.atomic", "walker.protocol"),
    ("walker.geometry.visibility", "walker.geometry.visindex", "walker.geometry.potential"),
    ("walker.paths", "walker.resets", "walker.controllers"),
    ("walker.files.worldfile", "walker.files.worldgen", "walker.files.bundle",
     "walker.files.bigworlds", "walker.simulation"),
    ("walker.files.studyfile", "walker.files.trace", "walker.analysis", "walker.pictures",
     "walker.live"),
    ("walker.cli", "walker"),
]


def _modules() -> dict[str, Path]:
    mods = {}
    for base, pkg in ((ROOT / "walker", "walker"), (ROOT / "controllers", "walker.controllers")):
        for p in base.rglob("*.py"):
            parts = [pkg, *p.relative_to(base).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if parts[-1] != "__main__":
                mods[".".join(parts)] = p
    return mods


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    graph = {}
    for m, p in mods.items():
        deps = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                deps.add(node.module)
                deps.update(f"{node.module}.{a.name}" for a in node.names)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names)
        graph[m] = {d for d in deps if d in mods and d != m and not m.startswith(d + ".")}
    return graph


def _floor(module: str) -> int:
    best, level = -1, -1
    for i, floor in enumerate(FLOORS):
        for prefix in floor:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, level = len(prefix), i
    assert level >= 0, f"{module} is on no floor: add it to FLOORS"
    return level


def test_no_import_cycles():
    graph = _graph()
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    cycles = []

    def visit(v, stack):
        state[v] = 1
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                cycles.append(stack[stack.index(w):] + [w])
            elif w not in state:
                visit(w, [*stack, w])
        state[v] = 2

    for v in sorted(graph):
        if v not in state:
            visit(v, [v])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_every_module_imports_only_its_floor_and_below():
    bad = [f"{m} (floor {_floor(m)}) imports {d} (floor {_floor(d)})"
           for m, deps in _graph().items() for d in sorted(deps) if _floor(d) > _floor(m)]
    assert not bad, "\n".join(bad)
