"""Figure of a gait study: objective against gait period, one line per move type.

    python -m quadruped_gui sweep examples/studies/trot_run_gaits.json --out gaits.csv
    python benchmarks/plot_study.py gaits.csv docs/study_gaits.png

Reads the sweep's CSV (columns ``presets`` and ``timing.gait_period``); converged rows
are filled markers joined by lines, other solver outcomes hollow markers at the top
edge (one row per move type), invalid rows are left out (they are listed on stdout).
"""

from __future__ import annotations

import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(src: str, dst: str) -> None:
    with open(src, newline="") as fh:
        rows = list(csv.DictReader(fh))
    by_gait: dict[str, list] = {}
    for r in rows:
        name = json.loads(r["presets"])
        name = name if isinstance(name, str) else ", ".join(name)
        by_gait.setdefault(name, []).append(r)
    fig, ax = plt.subplots(figsize=(7.5, 4.5), dpi=110)
    conv_obj = [float(r["objective"]) for r in rows if r["status"] in ("optimal", "acceptable")]
    top = max(conv_obj) * 1.6 if conv_obj else 1.0
    for i, (name, rs) in enumerate(by_gait.items()):
        color = f"C{i}"
        ok = [(float(json.loads(r["timing.gait_period"])), float(r["objective"])) for r in rs
              if r["status"] in ("optimal", "acceptable")]
        bad = [float(json.loads(r["timing.gait_period"])) for r in rs
               if r["status"] not in ("optimal", "acceptable", "invalid")]
        ok.sort()
        if ok:
            ax.plot(*zip(*ok), "o-", color=color, label=name)
        if bad:
            ax.plot(bad, [top * 1.25 ** i] * len(bad), "o", mfc="none", mew=1.5, color=color,
                    label=None if ok else f"{name} (none converged)")
        for r in rs:
            if r["status"] == "invalid":
                print(f"invalid: {name} @ {r['timing.gait_period']} s: {r['message']}")
    ax.set_yscale("log")
    ax.set_xscale("log")
    periods = sorted({float(json.loads(r["timing.gait_period"])) for r in rows if r["status"] != "invalid"})
    ax.set_xticks(periods)
    ax.set_xticklabels([f"{p:g}" for p in periods])
    ax.minorticks_off()
    ax.set_xlabel("gait period (s)")
    ax.set_ylabel("objective (regulariser)")
    ax.set_title("Objective by move type and gait period (hollow, at the top: not converged)", fontsize=10)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(dst)
    print(f"wrote {dst}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
