"""How the window's modules depend on each other (read from their sources)."""

import ast
from pathlib import Path

import pytest

GUI = Path(__file__).resolve().parents[1] / "quadruped_gui" / "gui"
PANELS = ["model_form", "motion_form", "solve_panel", "replay_bar", "grid_panel", "view_panel", "timeline_panel",
          "report_panel", "export_menu"]


def imports(module: str) -> set[str]:
    tree = ast.parse((GUI / f"{module}.py").read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            out.add("." * node.level + (node.module or ""))
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


@pytest.mark.parametrize("panel", PANELS)
def test_a_panel_knows_the_document_never_the_shell_or_another_panel(panel):
    deps = imports(panel)
    assert ".document" in deps
    assert not deps & {".shell", *(f".{p}" for p in PANELS)}


@pytest.mark.parametrize("module", ["document", "recent"])
def test_the_document_and_settings_are_display_free(module):
    assert not {d for d in imports(module) if d.startswith("tkinter")}
