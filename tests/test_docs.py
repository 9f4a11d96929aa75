"""The docs (README.md, BENCHMARKS.md, docs/**.md) against the code: every shell block runs,
and every file path and every function or class they name exists.

Shell blocks are fenced code blocks whose info string starts with ``sh`` (or ``bash``).
They run in document order, one temporary folder per document (with a copy of
``examples/``), ``quadruped-gui`` standing for ``python -m quadruped_gui`` of this tree.
Markers in the info string, after the language:

- ``no-run (why)``: the block is not run; the reason in parentheses is required (the
  window, an installation, a cluster, a benchmark of minutes);
- ``exit=N``: the block's last command exits with N (default 0).

A block that runs longer than ``TIMEOUT`` seconds fails.

Names checked: a backticked dotted name whose first part is one of the package's modules
(``export.sample_plan``, ``quadruped_gui.trajopt.solve``) or classes
(``QuadrupedNLP.scaling``), and a backticked name beside a backticked ``.py`` path
(`` `quadruped_gui/app.py` `_build` ``, `` `Regulariser` in `quadruped_gui/nlp/groups.py` ``).
"""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest

from quadruped_gui.cli import _commands

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "quadruped_gui"
DOCS = sorted([ROOT / "README.md", ROOT / "BENCHMARKS.md", *(ROOT / "docs").rglob("*.md")])
TIMEOUT = 120
SHELLS = ("sh", "bash")
PREFIXES = ("quadruped_gui", "tests", "benchmarks", "docs", "examples", "tools")
# the file formats' top-level keys: `model.mass`, `timing.dt`, … are keys, not code
FILE_KEYS = {"model", "timing", "initial", "final", "solver", "gait", "presets", "vary", "options",
             "problem", "multipliers", "failure", "scenario"}

FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```", re.M | re.S)
PATH = re.compile(r"(?<![\w/.$-])((?:%s)/[\w./-]*)" % "|".join(PREFIXES))
LINK = re.compile(r"\]\(([^)\s]+)\)")
SPAN = re.compile(r"`([^`\n]+)`")
DOTTED = re.compile(r"^([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+)(?:\(.*)?(?:\s*->.*)?$")
BARE = re.compile(r"^([A-Za-z_]\w*)(?:\(.*\))?$")
# `path.py` `name`, `path.py`'s `name`, `path.py` (`name`  /  `name` in `path.py`
AFTER_PATH = re.compile(r"`([\w/]+\.py)`(?:'s)?\s*\(?`([A-Za-z_]\w*)(?:\([^`]*\))?`")
BEFORE_PATH = re.compile(r"`([A-Za-z_]\w*)(?:\([^`]*\))?` in `([\w/]+\.py)`")


# --------------------------------------------------------------------------------------
# Reading the docs.

def shell_blocks(text: str) -> list[tuple[str, str]]:
    """(info string, body) of every shell block of a markdown text."""
    return [(info.strip(), body) for info, body in FENCE.findall(text)
            if info.strip().split(" ")[0] in SHELLS]


def block_markers(info: str) -> tuple[bool, int]:
    """(run it?, expected exit code) from a shell block's info string; ValueError for a
    ``no-run`` without its reason or an unknown marker."""
    rest = info.split(" ", 1)[1].strip() if " " in info else ""
    run, code = True, 0
    while rest:
        if rest.startswith("no-run"):
            m = re.match(r"no-run \(([^)]+)\)\s*", rest)
            if not m:
                raise ValueError(f"```{info}: no-run needs its reason in parentheses")
            run, rest = False, rest[m.end():]
        elif m := re.match(r"exit=(\d+)\s*", rest):
            code, rest = int(m.group(1)), rest[m.end():]
        else:
            raise ValueError(f"```{info}: unknown marker {rest!r} (no-run (why), exit=N)")
    return run, code


def prose(text: str) -> str:
    """The text outside code blocks."""
    return FENCE.sub("", text)


# --------------------------------------------------------------------------------------
# What the package defines.

def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


@lru_cache(maxsize=None)
def definitions(path: Path) -> dict[str, set[str] | None]:
    """A Python file's top-level names (defined, assigned or imported), each with the
    members of its class (methods, class attributes, ``self.x`` set in methods) or None."""
    out: dict[str, set[str] | None] = {}
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            out[node.name] = None
        elif isinstance(node, ast.ClassDef):
            members = set()
            for sub in ast.walk(node):
                if isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and sub is not node:
                    members.add(sub.name)
                elif isinstance(sub, (ast.Assign, ast.AnnAssign)):
                    for t in (sub.targets if isinstance(sub, ast.Assign) else [sub.target]):
                        if isinstance(t, ast.Name):
                            members.add(t.id)
                        elif isinstance(t, ast.Attribute) and isinstance(t.value, ast.Name) and t.value.id == "self":
                            members.add(t.attr)
            out[node.name] = members
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for t in (node.targets if isinstance(node, ast.Assign) else [node.target]):
                for n in ast.walk(t):
                    if isinstance(n, ast.Name):
                        out[n.id] = None
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            for a in node.names:
                out[(a.asname or a.name).split(".")[0]] = None
    return out


def modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _defines(path: Path, chain: list[str]) -> bool:
    defs = definitions(path)
    if chain[0] not in defs:
        return False
    members = defs[chain[0]]
    return len(chain) == 1 or members is None or chain[1] in members


def name_problem(name: str, mods: dict[str, Path]) -> str | None:
    """Why a dotted name does not exist in the package, or None (it exists, or it is not
    a name of ours)."""
    parts = name.split(".")
    if parts[0] in FILE_KEYS:
        return None
    if ".".join(parts) in mods or "quadruped_gui." + name in mods:
        return None
    for i in range(len(parts) - 1, 0, -1):
        prefix = ".".join(parts[:i])
        found = [p for m, p in mods.items() if m == prefix or m.endswith("." + prefix)]
        if found:
            if any(_defines(p, parts[i:]) for p in found):
                return None
            return f"{name}: {parts[i]} is not defined in {prefix}"
    classes = [p for p in mods.values() if definitions(p).get(parts[0]) is not None]
    if classes and not any(_defines(p, parts) for p in classes):
        return f"{name}: {parts[0]} has no member {parts[1]}"
    return None


def problems(text: str, doc: Path) -> list[str]:
    """Paths and names a markdown text mentions that do not exist."""
    mods = modules()
    out = []
    for m in PATH.finditer(text):
        p = m.group(1).rstrip(".,:;")
        if not (ROOT / p).exists():
            out.append(f"{p}: no such file")
    for m in LINK.finditer(prose(text)):
        target = m.group(1).split("#")[0]
        if target and "://" not in target and not (doc.parent / target).exists():
            out.append(f"{target}: no such file (linked from {doc.name})")
    for m in SPAN.finditer(prose(text)):
        span = m.group(1).strip()
        d = DOTTED.match(span)
        if d and not PATH.fullmatch(span) and not span.endswith((".py", ".md", ".json", ".png")):
            why = name_problem(d.group(1), mods)
            if why:
                out.append(why)
    for pattern, order in ((AFTER_PATH, (0, 1)), (BEFORE_PATH, (1, 0))):
        for m in pattern.finditer(prose(text)):
            path, name = m.group(1 + order[0]), m.group(1 + order[1])
            file = ROOT / path if (ROOT / path).exists() else None
            if file is None:
                hits = [p for p in list(PACKAGE.rglob("*.py")) + list((ROOT / "tests").glob("*.py"))
                        if p.as_posix().endswith("/" + path)]
                file = hits[0] if len(hits) == 1 else None
            if file is not None and name not in definitions(file) and not any(
                    name in (members or ()) for members in definitions(file).values()):
                out.append(f"{path}: defines no {name}")
    return out


# --------------------------------------------------------------------------------------
# The tests.

def _id(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


@pytest.mark.parametrize("doc", DOCS, ids=_id)
def test_every_path_and_name_a_doc_mentions_exists(doc):
    assert not problems(doc.read_text(), doc)


def runnable(doc: Path) -> bool:
    return any(block_markers(info)[0] for info, _ in shell_blocks(doc.read_text()))


@pytest.mark.parametrize("doc", [d for d in DOCS if runnable(d)], ids=_id)
def test_every_shell_block_of_a_doc_runs(doc, tmp_path):
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg", PY=sys.executable,
               QUADRUPED_GUI_CONFIG_DIR=str(tmp_path / "config"))
    prelude = 'quadruped-gui() { "$PY" -m quadruped_gui "$@"; }\npython() { "$PY" "$@"; }\n'
    ran = 0
    for info, body in shell_blocks(doc.read_text()):
        run, code = block_markers(info)
        if not run:
            continue
        try:
            out = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", prelude + body], cwd=tmp_path, env=env,
                                 capture_output=True, text=True, timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{_id(doc)}: took more than {TIMEOUT} s:\n{body}")
        assert out.returncode == code, (f"{_id(doc)}: exit {out.returncode}, expected {code}:\n{body}\n"
                                        f"{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
        assert "Traceback" not in out.stderr, out.stderr
        ran += 1


def test_every_shell_block_is_run_or_says_why_not():
    for doc in DOCS:
        for info, _ in shell_blocks(doc.read_text()):
            block_markers(info)  # raises on a bare no-run or an unknown marker


def test_the_readme_test_command_is_the_one_ci_runs():
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()
          if line.strip() and not line.startswith("#")]
    readme = (ROOT / "README.md").read_text()
    test_block = readme.split("## Test", 1)[1]
    assert shell_blocks(test_block)[0][1].strip() == ci[-1] == "python -m pytest -q"


def test_the_readme_stays_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 150


def test_the_checker_finds_a_missing_file_a_missing_name_and_a_missing_link(tmp_path):
    doc = tmp_path / "page.md"
    text = ("See `quadruped_gui/nlp/nothing_here.py`, `export.no_such_sampler`, `QuadrupedNLP.no_member`,\n"
            "`quadruped_gui/app.py` `_no_such_builder` and [a page](missing.md); but `export.sample_plan`,\n"
            "`model.mass`, `doc.plan` and `quadruped_gui/app.py` `_build` are fine.\n")
    found = problems(text, doc)
    assert found == ["quadruped_gui/nlp/nothing_here.py: no such file",
                     "missing.md: no such file (linked from page.md)",
                     "export.no_such_sampler: no_such_sampler is not defined in export",
                     "QuadrupedNLP.no_member: QuadrupedNLP has no member no_member",
                     "quadruped_gui/app.py: defines no _no_such_builder"]


def test_block_markers():
    assert block_markers("sh") == (True, 0)
    assert block_markers("sh exit=1") == (True, 1)
    assert block_markers("sh no-run (opens the window)") == (False, 0)
    with pytest.raises(ValueError):
        block_markers("sh no-run")
    with pytest.raises(ValueError):
        block_markers("sh quick")


COMMANDS = tuple(_commands())  # every command the program has


def test_the_command_line_page_names_every_command_and_flag_and_no_other():
    code = ("import contextlib, io, sys\nfrom quadruped_gui.cli import main\n"
            f"for c in {COMMANDS!r}:\n"
            "    out = io.StringIO()\n"
            "    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):\n"
            "        main([c, '--help'])\n"
            "    print('@@', c, out.getvalue().replace(chr(10), ' '))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=TIMEOUT).stdout
    page = (ROOT / "docs" / "cli.md").read_text()
    sections = dict(re.findall(r"^## ([^\n]+)\n(.*?)(?=^## |\Z)", page, re.M | re.S))
    ours = "\n".join(line for line in page.splitlines() if not line.lstrip().startswith("dask "))
    documented = set(re.findall(r"--[a-z][\w-]*", ours)) - {"--help", "--version"}
    for line in out.split("@@ ")[1:]:
        command, helptext = line.split(" ", 1)
        flags = set(re.findall(r"(?<![\w-])--[a-z][\w-]*", helptext)) - {"--help"}
        where = sections.get(command, "") + sections.get("export, plot, animate", "")
        assert command in sections or command in ("export", "plot", "animate"), f"docs/cli.md: no section {command}"
        missing = sorted(f for f in flags if f not in where)
        assert not missing, f"docs/cli.md, {command}: flags not described: {missing}"
        documented -= flags
    assert not documented, f"docs/cli.md names flags no command has: {sorted(documented)}"
