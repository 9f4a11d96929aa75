"""The package's layers (docs/architecture.md): what each may import, read from the sources
(imports inside functions count) and seen in a fresh interpreter."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "quadruped_gui"

# Layers from the bottom up; a module may import its own layer's modules and those of the
# layers below it, never those above.  ``cli`` sits on top (it starts the window lazily).
LAYERS = [
    ["errors"],
    ["srbd"],
    ["model", "terrain"],
    ["schedule"],
    ["files"],
    ["verify", "nlp", "trajopt", "scene"],
    ["outputs", "studies"],
    ["gui", "canvas3d", "gait_grid", "app"],
    ["cli", "__main__"],
]
LAYER_OF = {name: i for i, names in enumerate(LAYERS) for name in names}


def modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = modules()


def imports_of(name: str) -> set[str]:
    """The package's modules that module ``name`` imports anywhere in its source (inside
    functions too): ``from .x import y`` counts as ``x.y`` where that is a module, else ``x``."""
    path = MODULES[name]
    here = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = here[:len(here) - node.level + 1] if node.level else []
            target = ".".join(base + ([node.module] if node.module else []))
            for a in node.names:
                sub = f"{target}.{a.name}"
                out.add(sub if sub in MODULES else target)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m in MODULES and m != name}


def layer(name: str) -> int | None:
    parts = name.split(".")
    return LAYER_OF.get(parts[1]) if len(parts) > 1 else None


def test_every_module_has_a_layer():
    assert not [m for m in MODULES if m != "quadruped_gui" and layer(m) is None]


def test_no_module_imports_a_layer_above_its_own():
    upward = [(m, d) for m in MODULES for d in imports_of(m)
              if layer(m) is not None and layer(d) is not None and layer(d) > layer(m)]
    assert not upward, "imports against the layers: " + ", ".join(f"{m} -> {d}" for m, d in upward)


def test_no_import_cycles_counting_imports_inside_functions():
    graph = {m: imports_of(m) for m in MODULES}
    # the package's own __init__ files are faces, not dependencies of their children
    graph = {m: {d for d in deps if not m.startswith(d + ".")} for m, deps in graph.items()}
    cycles, state = [], {}

    def visit(m, stack):
        state[m] = 1
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d, stack)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_verifier_imports_nothing_else_of_ours():
    # (check reads the terrain with the verifier's own height function, never the optimiser's,
    # and a robot's joints with its own leg kinematics, never model.kinematics)
    assert imports_of("quadruped_gui.verify.check") <= {"quadruped_gui", "quadruped_gui.verify",
                                                       "quadruped_gui.verify.terrain_height",
                                                       "quadruped_gui.verify.robot_limits"}
    assert imports_of("quadruped_gui.verify.terrain_height") <= {"quadruped_gui", "quadruped_gui.verify"}
    assert imports_of("quadruped_gui.verify.robot_limits") <= {"quadruped_gui", "quadruped_gui.verify"}


def loaded_after(statement: str) -> set[str]:
    """The modules in ``sys.modules`` after ``statement`` in a fresh interpreter."""
    code = f"import sys, json\n{statement}\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def ours(mods: set[str]) -> set[str]:
    return {m for m in mods if m.startswith("quadruped_gui")}


DISPLAY = {"tkinter", "matplotlib", "PIL"}
NLP = {"quadruped_gui.nlp", "quadruped_gui.trajopt", "cyipopt", "numba"}

# (what is imported, what must not be loaded by it)
FORBIDDEN = [
    ("import quadruped_gui.trajopt", DISPLAY),
    ("import quadruped_gui.nlp.solve", DISPLAY),
    ("import quadruped_gui.studies.batch", DISPLAY),
    ("import quadruped_gui.verify.check", DISPLAY | NLP | {"scipy"}),
    ("import quadruped_gui.verify.terrain_height", DISPLAY | NLP | {"scipy"}),
    ("import quadruped_gui.verify.robot_limits", DISPLAY | NLP | {"scipy"}),
    ("import quadruped_gui.gui.document", NLP | {"quadruped_gui.studies"}),
    ("import quadruped_gui.gait_grid", NLP | {"quadruped_gui.studies"}),
    ("import quadruped_gui.scene.scene3d", DISPLAY | NLP),
    # the plan's outputs load their drawing libraries where they draw, the sampler none
    ("import quadruped_gui.scene.sampler", DISPLAY | NLP),
    ("import quadruped_gui.outputs.export", DISPLAY | NLP),
    ("import quadruped_gui.outputs.timeline", DISPLAY | NLP),
    ("import quadruped_gui.outputs.animate", DISPLAY | NLP),
    # the window's first frame needs no matplotlib: the timeline loads it (preload_matplotlib)
    ("import quadruped_gui.app", {"matplotlib"}),
    # the command line imports a command's module when that command runs
    ("import quadruped_gui.cli", DISPLAY | NLP | {"numpy", "quadruped_gui.outputs", "quadruped_gui.studies"}),
]


@pytest.mark.parametrize("statement, forbidden", FORBIDDEN, ids=[s for s, _ in FORBIDDEN])
def test_a_layer_loads_no_module_it_must_not(statement, forbidden):
    loaded = loaded_after(statement)
    bad = sorted(m for m in loaded if any(m == f or m.startswith(f + ".") for f in forbidden))
    assert not bad, f"{statement} loads {bad}"


def test_the_verifier_loads_nothing_else_of_ours_in_a_fresh_interpreter():
    assert ours(loaded_after("import quadruped_gui.verify.check")) == {
        "quadruped_gui", "quadruped_gui.verify", "quadruped_gui.verify.check", "quadruped_gui.verify.terrain_height",
        "quadruped_gui.verify.robot_limits"}
    assert ours(loaded_after("import quadruped_gui.verify.robot_limits")) == {
        "quadruped_gui", "quadruped_gui.verify", "quadruped_gui.verify.robot_limits"}
    assert ours(loaded_after("import quadruped_gui.verify.terrain_height")) == {
        "quadruped_gui", "quadruped_gui.verify", "quadruped_gui.verify.terrain_height"}
