"""Mutation testing by hand-picked mutations: does the fast test subset notice when the
code it guards is broken?  Not run by CI.

Each mutation in ``MUTATIONS`` is one small change to the package: (name, file,
exact source snippet, replacement, the tests to run).  For each, the working tree is
copied to a temporary folder (never changed in place), the snippet is replaced there
(it must occur exactly once), and the named tests run in the copy with
``pytest -x -q -m "not slow and not gui"`` and ``PYTHONPATH`` set to it.  A mutation is

* killed: the tests fail;
* survived: they pass (the mutation went unnoticed);
* stale: the snippet is no longer in the file (the code moved on: update the table);
* error: pytest could not run the tests (not counted as killed).

The table and the score (killed / listed) are printed; ``--markdown`` prints the table
as markdown.  Usage::

    python benchmarks/mutate.py                 # all mutations
    python benchmarks/mutate.py -k friction     # the ones whose name contains "friction"
    python benchmarks/mutate.py --all-tests     # each against the whole fast subset (slow)
    python benchmarks/mutate.py --list          # the table of mutations, nothing run
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FAST = 'not slow and not gui'


@dataclass(frozen=True)
class Mutation:
    name: str
    file: str  # relative to the package folder quadruped_gui/
    snippet: str
    replacement: str
    tests: tuple  # test files (or node ids) under tests/


def M(name, file, snippet, replacement, *tests):
    return Mutation(name, file, snippet, replacement, tuple(tests))


T_VALUES = "test_groups_values.py"
T_TAMPER = "test_check_tamper.py"
T_WARM = "test_warmstart_mapping.py"
T_DOC = "test_document_merge.py"

#: The mutations.  The four named in issue 18 come first.
MUTATIONS = [
    # --- the four of the issue ---
    M("friction: μ doubled on the +x face", "nlp/groups.py",
      "self.M = np.array([[1.0, 0.0, -mu], [-1.0, 0.0, -mu],",
      "self.M = np.array([[1.0, 0.0, -2.0 * mu], [-1.0, 0.0, -mu],", T_VALUES),
    M("warm start: net force no longer shared over the legs down", "nlp/warmstart.py",
      "f[changed] = np.where(c[changed][:, :, None], share[:, None, :], 0.0)",
      "f[changed] = np.where(c[changed][:, :, None], f[changed], 0.0)", T_WARM, "test_warmstart.py"),
    M("check: friction test twice as loose", "verify/check.py",
      "max(abs(fi[0]) - mu * fi[2], abs(fi[1]) - mu * fi[2], 0.0)",
      "max(abs(fi[0]) - 2 * mu * fi[2], abs(fi[1]) - 2 * mu * fi[2], 0.0)", T_TAMPER),
    M("document: redo restores only the first cell of a merged paint", "gui/document.py",
      "self._undo[-1].after = after", "pass", T_DOC, "test_document.py"),
    # --- constraint groups ---
    M("dynamics: gravity pushes up", "nlp/kernels.py",
      "                acc -= gravity\n            out[o + V0 + i] = x1[V0 + i] - x0[V0 + i] - dt * acc",
      "                acc += gravity\n            out[o + V0 + i] = x1[V0 + i] - x0[V0 + i] - dt * acc", T_VALUES),
    M("model: Rᵀw computed as Rw (torque in the body frame)", "srbd.py",
      'return np.einsum("...ji,...j->...i", quat_to_rot(q), w)',
      'return np.einsum("...ij,...j->...i", quat_to_rot(q), w)', T_VALUES),
    M("no slip: rows for feet that lift at the next knot", "nlp/groups.py",
      "k, i = np.nonzero(contact[:-1] & contact[1:])", "k, i = np.nonzero(contact[:-1])", T_VALUES),
    M("final orientation: q_goal instead of its inverse", "nlp/groups.py",
      "srbd.quat_left(srbd.quat_conj(q_goal))[1:, :]", "srbd.quat_left(q_goal)[1:, :]", T_VALUES),
    M("unit quaternion: a row for the fixed first knot too", "nlp/groups.py",
      "self.k = np.arange(1, lay.K)", "self.k = np.arange(0, lay.K)", T_VALUES),
    M("regulariser: force effort without dt", "nlp/groups.py",
      "w_force * dt * sf, w_rate * sf)", "w_force * sf, w_rate * sf)", T_VALUES),
    M("accurate: ω_m row weight of g_1 with the wrong sign", "nlp/kernels.py",
      "(h / 8.0, 0.0, -h / 8.0)", "(h / 8.0, 0.0, h / 8.0)", T_VALUES),
    # --- the compiled kernels ---
    M("kernel dynamics: ω row with + dt ω̇", "nlp/kernels.py",
      "out[o + W0 + i] = x1[W0 + i] - x0[W0 + i] - dt * wdot[i]",
      "out[o + W0 + i] = x1[W0 + i] - x0[W0 + i] + dt * wdot[i]", T_VALUES),
    M("kernel kinematics: R instead of Rᵀ", "nlp/kernels.py",
      "out[3 * N_LEGS * k + 3 * leg + i] = r[0, i] * r0 + r[1, i] * r1 + r[2, i] * r2",
      "out[3 * N_LEGS * k + 3 * leg + i] = r[i, 0] * r0 + r[i, 1] * r1 + r[i, 2] * r2", T_VALUES),
    # --- the checker ---
    M("check: no slip compares y only", "verify/check.py",
      "mu * fi[2], 0.0), f\"step {k} leg {i}\")\n                if contact[k + 1, i]:\n"
      "                    note(\"no slip\", np.abs(xn[13 + 3 * i:15 + 3 * i] - xk[13 + 3 * i:15 + 3 * i]).max()",
      "mu * fi[2], 0.0), f\"step {k} leg {i}\")\n                if contact[k + 1, i]:\n"
      "                    note(\"no slip\", np.abs(xn[14 + 3 * i:15 + 3 * i] - xk[14 + 3 * i:15 + 3 * i]).max()",
      T_TAMPER),
    M("check: unit norm error squared", "verify/check.py",
      'note("unit quaternion", abs(float(np.dot(xk[6:10], xk[6:10])) - 1.0)',
      'note("unit quaternion", abs(float(np.dot(xk[6:10], xk[6:10])) - 1.0) ** 2', T_TAMPER),
    M("check: foot box in the world frame", "verify/check.py",
      "rel = r.T @ (foot - xk[0:3])", "rel = r @ (foot - xk[0:3])", T_TAMPER),
    M("check: force in swing not counted", "verify/check.py",
      'note("forces", np.abs(fi).max(), f"step {k} leg {i}: force in swing")',
      'note("forces", 0.0, f"step {k} leg {i}: force in swing")', T_TAMPER),
    M("check: force limit twice as high", "verify/check.py",
      "max(0.0, np.abs(fi).max() - flim)", "max(0.0, np.abs(fi).max() - 2 * flim)", T_TAMPER),
    M("check: goal feet not compared", "verify/check.py",
      'note(name, np.abs(xk[13:25].reshape(4, 3) - feet).max(), f"{key} feet")',
      'note(name, 0.0 * np.abs(xk[13:25].reshape(4, 3) - feet).max(), f"{key} feet")', T_TAMPER),
    M("check: initial body rate not compared", "verify/check.py",
      "if k == 0:\n            note(name, np.abs(xk[10:13]).max()",
      "if k == -1:\n            note(name, np.abs(xk[10:13]).max()", T_TAMPER),
    M("check: a foot in contact may float", "verify/check.py",
      'note("ground", abs(foot[2]), f"knot {k} leg {i}: not on the ground in contact")',
      'note("ground", max(0.0, -foot[2]), f"knot {k} leg {i}: not on the ground in contact")', T_TAMPER),
    M("check: half the swing height is enough", "verify/check.py",
      'note("swing height", max(0.0, swing_height - top)', 'note("swing height", max(0.0, 0.5 * swing_height - top)',
      T_TAMPER),
    M("check: Euler quaternion step with the next knot's rate", "verify/check.py",
      "euler[6:10] = _qmul(xk[6:10], _qexp(0.5 * dt * xk[10:13]))",
      "euler[6:10] = _qmul(xk[6:10], _qexp(0.5 * dt * xn[10:13]))", T_TAMPER),
    M("check: accurate midpoint rotation rule", "verify/check.py",
      "psim = (5.0 * w + 8.0 * wm - w1) / 24.0", "psim = (5.0 * w + 8.0 * wm + w1) / 24.0", T_TAMPER),
    # --- the warm start ---
    M("warm start: forces from the interval before a shared knot time", "nlp/warmstart.py",
      'np.searchsorted(s_old[:-1], s_new[:-1] + SAME_TIME, side="right") - 1',
      'np.searchsorted(s_old[:-1], s_new[:-1], side="left") - 1', T_WARM, "test_warmstart.py"),
    M("warm start: a foot down on the new grid keeps its old height", "nlp/warmstart.py",
      "feet[:, :, 2] = np.where(contact_new, 0.0, np.maximum(feet[:, :, 2], 0.0))",
      "feet[:, :, 2] = np.maximum(feet[:, :, 2], 0.0)", T_WARM, "test_warmstart.py"),
    M("warm start: velocities not rescaled with the total time", "nlp/warmstart.py",
      "x[:, V0:V0 + 3] *= scale", "x[:, V0:V0 + 3] *= 1.0", T_WARM, "test_warmstart.py"),
    M("warm start: unchanged intervals lose their exact forces", "nlp/warmstart.py",
      "u[keep] = u_old[keep]", "u[keep] = u[keep]", T_WARM, "test_warmstart.py"),
    # --- the document ---
    M("document: undo lands on the state after", "gui/document.py",
      "self._move_to(step.after, step.before)", "self._move_to(step.after, step.after)", T_DOC, "test_document.py"),
    M("document: unmerged edits join one step", "gui/document.py",
      "if merge is not None and merge == self._open_merge", "if merge == self._open_merge", T_DOC,
      "test_document.py"),
    M("document: a new edit keeps the redo steps", "gui/document.py",
      "self._open_merge = merge\n        self._redo.clear()", "self._open_merge = merge", T_DOC, "test_document.py"),
    # --- schedule and files ---
    M("schedule: the last knot in the slot before", "schedule/gait.py",
      "np.minimum(k // self.steps_per_slot, self.n_slots - 1)",
      "np.minimum(k // self.steps_per_slot, self.n_slots - 2)", "test_gait.py"),
    M("schedule: swings may start at the fixed first knot", "schedule/swing.py",
      "runs = ((i, max(k, 1), min(e, K - 2))", "runs = ((i, max(k, 0), min(e, K - 2))", "test_swing.py"),
    M("files: a CoM below the ground accepted", "files/scenario.py",
      "if terrain.is_flat and pose.position[2] <= 0.0:", "if terrain.is_flat and pose.position[2] <= -1.0:",
      "test_scenario.py"),
    M("files: a failed atomic write leaves its temporary file", "files/atomic.py",
      "        try:\n            os.unlink(tmp)", "        try:\n            pass", "test_scenario.py"),
    # --- the terrain ---
    M("check: terrain friction twice as loose", "verify/check.py",
      "max(abs(float(fi @ t1)) - mu * fn, abs(float(fi @ t2)) - mu * fn, 0.0)",
      "max(abs(float(fi @ t1)) - 2 * mu * fn, abs(float(fi @ t2)) - 2 * mu * fn, 0.0)", "test_terrain_rows.py"),
    M("check: swing clearance between knots not sampled", "verify/check.py",
      "s = np.arange(1, SWING_SAMPLES + 1) / (SWING_SAMPLES + 1)", "s = np.arange(0) / 1.0",
      "test_terrain_rows.py"),
    M("terrain rows: segment samples at the knots only", "nlp/terrain_groups.py",
      "                seg.append((k, i, j / (N_SAMPLES + 1), c))", "                seg.append((k, i, 0.0, c))",
      "test_terrain_rows.py"),
]


def copy_tree(dest: Path) -> None:
    """The package, its tests and what they read (examples, pyproject), with the
    compiled kernels' cache (so that an unchanged kernels.py is not compiled again)."""
    for name in ("quadruped_gui", "tests", "examples", "docs"):
        if (ROOT / name).exists():
            shutil.copytree(ROOT / name, dest / name, copy_function=shutil.copy2,
                            ignore=shutil.ignore_patterns(".pytest_cache"))
    for name in ("pyproject.toml", "README.md", "BENCHMARKS.md"):
        if (ROOT / name).exists():
            shutil.copy2(ROOT / name, dest / name)


def apply(m: Mutation, dest: Path) -> bool:
    """Replace the snippet in the copy; False when it is not there (stale)."""
    path = dest / "quadruped_gui" / m.file
    text = path.read_text(encoding="utf-8")
    count = text.count(m.snippet)
    if count == 0:
        return False
    if count > 1:
        raise SystemExit(f"{m.name}: the snippet occurs {count} times in {m.file}; make it unique")
    path.write_text(text.replace(m.snippet, m.replacement), encoding="utf-8")
    return True


def run(m: Mutation, all_tests: bool, timeout: float) -> tuple[str, float, str]:
    with tempfile.TemporaryDirectory(prefix="mutate-") as tmp:
        dest = Path(tmp)
        copy_tree(dest)
        if not apply(m, dest):
            return "stale", 0.0, ""
        tests = [] if all_tests else [f"tests/{t}" for t in m.tests]
        env = dict(os.environ, PYTHONPATH=str(dest), PYTHONDONTWRITEBYTECODE="1")
        cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-m", FAST, *tests]
        t0 = time.perf_counter()
        try:
            p = subprocess.run(cmd, cwd=dest, env=env, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return "error", time.perf_counter() - t0, "timed out"
        seconds = time.perf_counter() - t0
        lines = [ln for ln in p.stdout.splitlines() if ln.strip()]
        last = lines[-1] if lines else p.stderr.strip().splitlines()[-1:]
        if p.returncode == 0:
            return "survived", seconds, str(last)
        if p.returncode == 1:
            failed = [ln.split(" - ")[0].replace("FAILED ", "") for ln in lines if ln.startswith("FAILED ")]
            return "killed", seconds, failed[0] if failed else str(last)
        return "error", seconds, str(last)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-k", default="", help="only mutations whose name contains this")
    ap.add_argument("--all-tests", action="store_true", help="run the whole fast subset for each")
    ap.add_argument("--list", action="store_true", help="list the mutations and stop")
    ap.add_argument("--markdown", action="store_true", help="print the table as markdown")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per mutation")
    args = ap.parse_args(argv)
    chosen = [m for m in MUTATIONS if args.k.lower() in m.name.lower()]
    if args.list:
        for m in chosen:
            print(f"{m.name:<62} {m.file:<22} {', '.join(m.tests)}")
        return 0
    rows = []
    for n, m in enumerate(chosen, 1):
        verdict, seconds, detail = run(m, args.all_tests, args.timeout)
        rows.append((m, verdict, seconds, detail))
        print(f"[{n:>2}/{len(chosen)}] {verdict:<8} {seconds:6.1f} s  {m.name}  ({detail})", flush=True)
    killed = sum(v == "killed" for _, v, _, _ in rows)
    print()
    if args.markdown:
        print("| # | mutation | file | verdict | caught by |")
        print("|---|---|---|---|---|")
        for n, (m, v, _, d) in enumerate(rows, 1):
            print(f"| {n} | {m.name} | `{m.file}` | {v} | {d if v == 'killed' else ''} |")
    else:
        for n, (m, v, s, _) in enumerate(rows, 1):
            print(f"{n:>3}  {v:<8} {m.file:<22} {m.name}")
    print(f"\nscore: {killed} of {len(rows)} killed ({100.0 * killed / max(len(rows), 1):.0f} %); "
          f"survived {sum(v == 'survived' for _, v, _, _ in rows)}, stale {sum(v == 'stale' for _, v, _, _ in rows)}, "
          f"error {sum(v == 'error' for _, v, _, _ in rows)}")
    return 0 if killed == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
