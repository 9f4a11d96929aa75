"""Start-up to a visible window, two source trees alternately in one run (so that the
shared machine's load falls on both alike).

    python benchmarks/bench_gui_startup.py TREE_A TREE_B [--runs 4]

Each run is ``python -m quadruped_gui`` with the tree as working directory (so its
package comes first on sys.path), timed until xdotool sees the window; on a virtual X
server started here.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # xdisplay.py
from bench_gui import wait_for_window  # noqa: E402  (this folder is first on sys.path)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trees", nargs=2)
    ap.add_argument("--runs", type=int, default=4)
    args = ap.parse_args()
    from xdisplay import VirtualDisplay

    res: dict[str, list[float]] = {t: [] for t in args.trees}
    vd = VirtualDisplay(1366, 768)
    vd.start()
    try:
        for _ in range(args.runs):
            for tree in args.trees:
                t0 = time.perf_counter()
                p = subprocess.Popen([sys.executable, "-m", "quadruped_gui"], cwd=tree,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                try:
                    wait_for_window()
                    res[tree].append(time.perf_counter() - t0)
                finally:
                    p.terminate()
                    p.wait(10)
    finally:
        vd.stop()
    print(f"{'tree':40s} {'median':>8s}  runs")
    for tree, v in res.items():
        print(f"{tree:40s} {statistics.median(v):7.2f} s  " + " ".join(f"{x:.2f}" for x in v))
    return 0


if __name__ == "__main__":
    sys.exit(main())
