"""Timeline and replay-rendering benchmark, display-free (Agg canvas, Pillow).

    python benchmarks/bench_timeline.py             # solves the trot_run example first (about 1 s)
    python benchmarks/bench_timeline.py --result R.json --repeats 500

Prints, for the timeline figure at 1000×300 px (the size of a panel under the 3D view)
and at 1000×800 px: the full draw, and moving the replay cursor by blitting
(``Timeline.set_cursor`` + ``Timeline.blit``: restore the background, draw one line per
strip, copy the columns it touched), median and 95th percentile over many cursor
positions; then the time to render one GIF frame with and without overlays.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def ms(values, q=None) -> str:
    v = np.asarray(values) * 1000.0
    return f"{(np.median(v) if q is None else np.percentile(v, q)):.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--result", help="result file (default: solve examples/trot_run.json)")
    ap.add_argument("--repeats", type=int, default=300)
    args = ap.parse_args()

    from quadruped_gui.outputs.animate import Replay
    from quadruped_gui.files.results import load_result
    from quadruped_gui.scene.scene3d import OVERLAYS
    from quadruped_gui.outputs.timeline import DEFAULT_STRIPS, Timeline

    path = args.result
    if path is None:
        path = str(Path(tempfile.mkdtemp()) / "trot_run.result.json")
        subprocess.run([sys.executable, "-m", "quadruped_gui", "solve", str(ROOT / "examples" / "trot_run.json"),
                        "--out", path, "--quiet"], check=True, cwd=ROOT, capture_output=True)
    d = load_result(path)
    t_f = float(d["arrays"]["t"][-1])
    print(f"result: {d.get('name')} ({len(d['arrays']['t'])} knots, {t_f:g} s)\n")
    print("| figure | strips | full draw ms (median of 5) | cursor blit ms median | p95 | max fps by blit |")
    print("|---|---|---|---|---|---|")
    fidelity = None
    for size in ((1000, 300), (1000, 800)):
        for strips in (("contact", "force", "angles"), DEFAULT_STRIPS):
            tl = Timeline(d, strips, size_px=size, fidelity=fidelity)
            fidelity = tl.data.fidelity
            canvas = tl.figure.canvas
            full = []
            for _ in range(5):
                t0 = time.perf_counter()
                canvas.draw()
                full.append(time.perf_counter() - t0)
            blits = []
            for i in range(args.repeats):
                tl.set_cursor(t_f * (i % 200) / 200.0)
                t0 = time.perf_counter()
                tl.blit()
                blits.append(time.perf_counter() - t0)
            print(f"| {size[0]}×{size[1]} | {len(strips)} | {ms(full)} | {ms(blits)} | {ms(blits, 95)} | "
                  f"{1.0 / statistics.median(blits):.0f} |")

    print("\n| GIF frame 640×480 | ms per frame (median of 20) |")
    print("|---|---|")
    for name, overlays in (("no overlays", ()), ("all overlays", tuple(o for o in OVERLAYS if o != "ghost"))):
        r = Replay(d, overlays)
        times = []
        for i in range(20):
            t0 = time.perf_counter()
            r.frame(t_f * i / 19)
            times.append(time.perf_counter() - t0)
        print(f"| {name} | {ms(times)} |")


if __name__ == "__main__":
    main()
