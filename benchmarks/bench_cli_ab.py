"""Two source trees compared from the command line: ``solve`` of every example, interleaved.

    git worktree add ../base <commit>
    python benchmarks/bench_cli_ab.py ../base .                 # 3 pairs per row, about 5 minutes
    python benchmarks/bench_cli_ab.py ../base . --repeats 10 --only pace --paths numba

For each repeat, example, transcription (euler, accurate) and callback path ("numpy":
the command line's default; "numba": ``QUADRUPED_GUI_KERNELS=numba``, the kernels with
their start-up, as the window's and the workers' solves use them), the old tree's
``python -m quadruped_gui solve`` and then the new one's run, each with its own
``PYTHONPATH``.  The order alternates per repeat.  Printed per row: status and
iterations of each tree, the median CPU seconds (user + system of the command: steadier
than wall time on a shared machine), the median of the pairs' new/old ratios, and
whether the two plans (the last repeat's) are the same to the bit, and ``check``'s
verdict on each.  ``--json`` keeps every run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXAMPLES = ("jump", "pace", "run", "trot_run", "walk")
SUMMARY = re.compile(r": (\w+) \(IPOPT (-?\d+)\) in (\d+) iterations")


def run_once(tree: Path, example: str, transcription: str, path: str, out: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), QUADRUPED_GUI_KERNELS=path)
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "quadruped_gui", "solve", str(tree / "examples" / f"{example}.json"),
                        "--transcription", transcription, "--out", str(out), "--quiet"],
                       env=env, cwd=tree, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    m = SUMMARY.search(p.stdout + p.stderr)
    return {"rc": p.returncode, "wall": wall, "cpu": c1.ru_utime - c0.ru_utime + c1.ru_stime - c0.ru_stime,
            "status": m.group(1) if m else None, "iterations": int(m.group(3)) if m else None}


def check(tree: Path, result: Path) -> str:
    """The verdict of ``check`` (its last line's first word and its exit code) on a result file."""
    p = subprocess.run([sys.executable, "-m", "quadruped_gui", "check", str(result)], cwd=tree, capture_output=True,
                       text=True, env=dict(os.environ, PYTHONPATH=str(tree)))
    lines = (p.stdout + p.stderr).strip().splitlines()
    return f"{lines[-1].split(':')[0] if lines else '?'} (exit {p.returncode})"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", nargs="*", default=list(EXAMPLES))
    ap.add_argument("--transcriptions", nargs="*", default=["euler", "accurate"])
    ap.add_argument("--paths", nargs="*", default=["numpy", "numba"])
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    trees = {"old": args.old.resolve(), "new": args.new.resolve()}
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        plans = {}
        for rep in range(args.repeats):
            for ex in args.only:
                for tr in args.transcriptions:
                    for path in args.paths:
                        for tag in (("old", "new") if rep % 2 == 0 else ("new", "old")):
                            out = Path(tmp) / f"{tag}.{ex}.{tr}.{path}.json"
                            r = run_once(trees[tag], ex, tr, path, out)
                            runs.append({"rep": rep, "example": ex, "transcription": tr, "path": path, "tree": tag, **r})
                            if out.exists():
                                plans[tag, ex, tr, path] = json.loads(out.read_text())["x"]
        if args.json:
            args.json.write_text(json.dumps(runs, indent=1))
        print("| example | transcription | path | status old / new | iterations old / new "
              "| CPU s old / new (median) | new / old (median of the pairs) | plans | check old / new |")
        print("|---|---|---|---|---|---|---|---|---|")
        for ex in args.only:
            for tr in args.transcriptions:
                for path in args.paths:
                    rows = [r for r in runs if (r["example"], r["transcription"], r["path"]) == (ex, tr, path)]
                    by = {tag: {r["rep"]: r for r in rows if r["tree"] == tag} for tag in trees}
                    reps = sorted(set(by["old"]) & set(by["new"]))
                    ratio = statistics.median(by["new"][i]["cpu"] / by["old"][i]["cpu"] for i in reps)

                    def col(tag, key):
                        return "/".join(sorted({str(by[tag][i][key]) for i in reps}))

                    same = plans.get(("old", ex, tr, path)) == plans.get(("new", ex, tr, path))
                    print(f"| {ex} | {tr} | {path} | {col('old', 'status')} / {col('new', 'status')} "
                          f"| {col('old', 'iterations')} / {col('new', 'iterations')} "
                          f"| {statistics.median(by['old'][i]['cpu'] for i in reps):.2f} / "
                          f"{statistics.median(by['new'][i]['cpu'] for i in reps):.2f} | {ratio:.3f} "
                          f"| {'identical' if same else 'differ'} "
                          f"| {check(trees['old'], Path(tmp) / f'old.{ex}.{tr}.{path}.json')} / "
                          f"{check(trees['new'], Path(tmp) / f'new.{ex}.{tr}.{path}.json')} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
