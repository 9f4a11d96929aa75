"""One solve of the 20 s trot at dt 0.01 (K = 2001) in this process, for timing from outside.

    python benchmarks/bench_long.py [SOURCE_TREE]     # default: this checkout
    python benchmarks/bench_long.py --timing          # and IPOPT's timing statistics of the solve

Prints one JSON line: status, iterations, the solve's seconds, the peak resident
memory.  ``SOURCE_TREE`` is a checkout of the package to run (another version, for a
before/after pair under ``hyperfine``, run in turn).
"""

import json
import resource
import sys
import tempfile
import time
from pathlib import Path

TIMING = "--timing" in sys.argv[1:]
ARGS = [a for a in sys.argv[1:] if a != "--timing"]
ROOT = Path(ARGS[0]).resolve() if ARGS else Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from quadruped_gui.files.scenario import scenario_from_dict  # noqa: E402
from quadruped_gui.trajopt import SolveOptions, solve  # noqa: E402

SCENARIO = {"format": "quadruped-gui/scenario@1", "name": "trot_20s_dt0.01",
            "timing": {"total_time": 20.0, "cycle_period": 1.0, "gait_period": 0.5, "dt": 0.01},
            "initial": {"position": [1, 1, 0.42], "euler_zyx_deg": [0, 0, 0]},
            "final": {"position": [3.0, 1, 0.42], "euler_zyx_deg": [0, 0, 0]}, "presets": ["trot"] * 20}

if __name__ == "__main__":
    log = tempfile.NamedTemporaryFile(suffix=".txt", delete=False).name
    extra = {"print_timing_statistics": "yes", "output_file": log, "file_print_level": 3} if TIMING else {}
    t0 = time.perf_counter()
    r = solve(scenario_from_dict(SCENARIO), SolveOptions(extra_ipopt=extra))
    print(json.dumps({"root": str(ROOT), "status": r.status, "iterations": r.iterations,
                      "solve_s": round(r.solve_seconds, 2), "process_s": round(time.perf_counter() - t0, 2),
                      "max_violation": r.max_violation,
                      "peak_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)}), flush=True)
    if TIMING:  # IPOPT's own split of its time
        text = Path(log).read_text()
        print(text[text.index("Timing Statistics"):text.index("EXIT")].rstrip())
    Path(log).unlink()
