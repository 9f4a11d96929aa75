"""Does a solve in a worker thread let the main thread run?  (IPOPT's C interface vs cyipopt)

    python benchmarks/bench_gil.py [example]          # default: pace

A solve of the example runs in a thread while the main thread sleeps 1 ms at a time;
the table gives how late the main thread wakes (p50 / p99 / max).  Through ctypes the
GIL is released while IPOPT works, so the main thread (the window's Tk loop) runs
between callbacks; cyipopt holds it for whole factorisations.
"""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from quadruped_gui.nlp import ipopt_c  # noqa: E402
from quadruped_gui.files.scenario import load_scenario  # noqa: E402
from quadruped_gui.trajopt import solve  # noqa: E402


def gaps_during_solve(scn) -> list[float]:
    done = threading.Event()
    th = threading.Thread(target=lambda: (solve(scn), done.set()))
    gaps, last = [], time.perf_counter()
    th.start()
    while not done.is_set():
        time.sleep(0.001)
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    th.join()
    return sorted(gaps)


def main():
    name = sys.argv[1] if len(sys.argv) > 1 else "pace"
    scn = load_scenario(ROOT / "examples" / f"{name}.json")
    c_available = ipopt_c.available
    print(f"| {name}: interface | main-thread wake-ups | late by p50 / p99 / max (ms) |")
    print("|---|---|---|")
    for label, avail in (("IPOPT's C interface (ctypes)", c_available), ("cyipopt", lambda: False)):
        ipopt_c.available = avail
        solve(scn)  # warm-up
        g = gaps_during_solve(scn)
        print(f"| {label} | {len(g)} | {1000 * g[len(g) // 2]:.1f} / {1000 * g[int(0.99 * len(g))]:.1f} / "
              f"{1000 * g[-1]:.1f} |", flush=True)
    ipopt_c.available = c_available


if __name__ == "__main__":
    main()
