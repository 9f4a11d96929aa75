"""How the window's modules depend on each other (read from their sources)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "quadruped_gui"
# the panels of the window, as paths under the package (the gait-grid editor sits at the top)
PANELS = ["gui/model_form", "gui/motion_form", "gui/solve_panel", "gui/replay_bar", "gait_grid", "gui/view_panel",
          "gui/timeline_panel", "gui/report_panel", "gui/export_menu"]


def imports(module: str) -> set[str]:
    """The absolute names of the package's modules that ``module`` (a path such as
    ``gui/document``) imports, inside functions too."""
    path = PACKAGE / f"{module}.py"
    here = ["quadruped_gui", *module.split("/")[:-1]]
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = here[:len(here) - node.level + 1] if node.level else []
            target = ".".join(base + ([node.module] if node.module else []))
            out.add(target)
            out.update(f"{target}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def dotted(module: str) -> str:
    return "quadruped_gui." + module.replace("/", ".")


@pytest.mark.parametrize("panel", PANELS)
def test_a_panel_knows_the_document_never_the_shell_or_another_panel(panel):
    deps = imports(panel)
    assert "quadruped_gui.gui.document" in deps
    assert not deps & {"quadruped_gui.app", *(dotted(p) for p in PANELS if p != panel)}


@pytest.mark.parametrize("module", ["gui/document", "gui/recent"])
def test_the_document_and_settings_are_display_free(module):
    assert not {d for d in imports(module) if d.startswith("tkinter")}
