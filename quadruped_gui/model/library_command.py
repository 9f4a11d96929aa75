"""``quadruped-gui robots [ID] [--json]``: the robots a scenario can name (numpy only).

Without an id, one line per robot of the library (the seed first).  With an id (or a robot
file's path), its numbers; ``--json`` prints the resolved model as a scenario's ``model``
object: ``robot``, ``mass``, ``inertia`` {xx, yy, zz, xy, xz, yz}, ``stand_height`` and, for a
robot with legs, ``legs`` and the derived kinematic ``boxes`` (each key an override that
equals the robot's own number, so the object can be pasted into a scenario and edited).
"""

from __future__ import annotations

import argparse
import json
import sys

from ..errors import InputError
from ..srbd import LEGS, Model
from .fields import model_to_dict
from .robot import INERTIA_KEYS, library_robot, robot_to_dict
from .robot_model import SEED_ID, resolve_robot, robot_ids, robot_model

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", nargs="?", help="a library id (see the list) or a robot file's path")
    p.add_argument("--json", action="store_true",
                   help="print the resolved model as a scenario's \"model\" object")


def _inertia(I) -> dict:
    idx = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
    return {k: float(I[idx[k]]) for k in INERTIA_KEYS}


def model_object(ref: str) -> dict:
    """The scenario ``model`` object that ``robots REF --json`` prints."""
    if ref == SEED_ID:
        m = Model()
        out = {"robot": SEED_ID, **model_to_dict(m)}
        out["stand_height"] = m.stand_height
        return out
    robot = resolve_robot(ref, None, "robot")
    model = robot_model(robot)
    d = robot_to_dict(robot)
    return {"robot": ref, "mass": d["mass"], "inertia": d["inertia"], "stand_height": d["stand_height"],
            "legs": d["legs"],
            "boxes": {leg: {"lower": model.foot_lower[i].tolist(), "upper": model.foot_upper[i].tolist()}
                      for i, leg in enumerate(LEGS)}}


def _listing() -> str:
    rows = [("id", "name", "mass kg", "stand m", "legs", "source")]
    seed = Model()
    rows.append((SEED_ID, "the original's box robot", f"{seed.mass:.2f}", f"{seed.stand_height:.3f}", "no",
                 "the original report"))
    for rid in robot_ids()[1:]:
        r = library_robot(rid)
        src = r.source.get("model", "") if isinstance(r.source, dict) else ""
        rows.append((rid, r.name, f"{r.mass:.2f}", f"{r.stand_height:.3f}", "yes", src))
    widths = [max(len(row[j]) for row in rows) for j in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in rows)


def _describe(ref: str) -> str:
    obj = model_object(ref)
    lines = []
    if ref == SEED_ID:
        lines.append(f"seed: the original's box robot, mass {obj['mass']:.2f} kg, stand height "
                     f"{obj['stand_height']:.3f} m (feet on one rectangle; no legs)")
    else:
        r = resolve_robot(ref, None, "robot")
        lines.append(f"{ref}: {r.name}, mass {r.mass:.2f} kg, stand height {r.stand_height:.3f} m")
    I = obj["inertia"]
    lines.append("inertia kg·m²: " + ", ".join(f"{k} {I[k]:.4g}" for k in INERTIA_KEYS))
    for leg, g in obj.get("legs", {}).items():
        j = g["joints"]
        box = obj["boxes"][leg]
        lines.append(f"{leg} ({g['maker_name']}): hip ({', '.join(f'{v:.3f}' for v in g['hip'])}) m, "
                     f"foot ({', '.join(f'{v:.3f}' for v in g['foot'])}) m, thigh {g['thigh']:.3f} / shank "
                     f"{g['shank']:.3f} m, knee {g['knee']}")
        lines.append("    joints: " + "; ".join(
            f"{n} [{j[n]['lower']:.2f}, {j[n]['upper']:.2f}] rad, {j[n]['torque']:.1f} N·m" for n in ("haa", "hfe", "kfe")))
        lines.append("    kinematic box: x [{:.3f}, {:.3f}], y [{:.3f}, {:.3f}], z [{:.3f}, {:.3f}] m".format(
            box["lower"][0], box["upper"][0], box["lower"][1], box["upper"][1], box["lower"][2], box["upper"][2]))
    return "\n".join(lines)


def run(args) -> int:
    try:
        if args.robot is None:
            if args.json:
                print(json.dumps({rid: model_object(rid) for rid in robot_ids()}, indent=1))
            else:
                print(_listing())
        elif args.json:
            print(json.dumps(model_object(args.robot), indent=1))
        else:
            print(_describe(args.robot))
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return EXIT_OK
