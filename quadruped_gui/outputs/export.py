"""The CSV export: a result's plan sampled in time (``scene.sampler``, by the plan's own
step rule) at a fixed rate, one row per sample.

Rows run ``0, 1/rate, …`` up to the final time, with the final time as the last row.
Columns (``CSV_COLUMNS``): time, position, velocity, quaternion (scalar first), the
ZYX Euler angles (yaw, pitch, roll, degrees, unwrapped), the body rate, the four feet,
the four forces and the four contacts (0/1); the step rule, contacts and forces between
knots are those of ``scene.sampler``.  A result whose model has legs adds each leg's joint
angles and torques (``joints.column_names``: ``q_LF_haa`` … ``tau_RH_kfe``, by ``joints.plan_joints``).
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..files.atomic import write_text_atomic
from ..errors import InputError
from . import joints
from ..scene.sampler import TIME_TOL, sample_plan, transcription_of, validated
from ..srbd import LEGS, N_LEGS

DEFAULT_RATE = 100.0  # Hz
MAX_ROWS = 5_000_000

CSV_COLUMNS = (["t", "p_x", "p_y", "p_z", "v_x", "v_y", "v_z", "q_w", "q_x", "q_y", "q_z",
                "yaw_deg", "pitch_deg", "roll_deg", "w_x", "w_y", "w_z"]
               + [f"{leg}_{c}" for leg in LEGS for c in "xyz"]
               + [f"f_{leg}_{c}" for leg in LEGS for c in "xyz"]
               + [f"contact_{leg}" for leg in LEGS])


def export_times(t_final: float, rate: float) -> np.ndarray:
    """Row times ``0, 1/rate, 2/rate, …`` up to ``t_final``, and ``t_final`` itself as the
    last row (when it is not on that grid)."""
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise InputError(f"--rate: must be a positive number of Hz, got {rate!r}")
    n = int(math.floor(t_final * rate + 1e-9))
    if n + 2 > MAX_ROWS:
        raise InputError(f"--rate: {rate:g} Hz gives {n + 1} rows over {t_final:g} s; at most {MAX_ROWS} allowed")
    times = np.arange(n + 1) / float(rate)
    if t_final - times[-1] > TIME_TOL:
        times = np.append(times, t_final)
    else:
        times[-1] = t_final
    return times


def csv_table(result: dict, rate: float = DEFAULT_RATE) -> tuple[list[str], np.ndarray]:
    """Header and rows of the plan sampled at ``rate`` Hz: ``CSV_COLUMNS`` (N, 45), and for a
    model with legs the joint angles and torques after them (N, 69)."""
    result = validated(result)
    s = sample_plan(result, export_times(float(result["arrays"]["t"][-1]), rate))
    n = len(s)
    cols = [s.t[:, None], s.p, s.v, s.q, s.euler_zyx_deg, s.w, s.feet.reshape(n, 12),
            s.forces.reshape(n, 12), s.contact.astype(float)]
    header = list(CSV_COLUMNS)
    robot = joints.robot_of(result)
    if robot is not None:
        j = joints.samples_joints(robot, s)
        cols += [j.q.reshape(n, 12), j.tau.reshape(n, 12)]
        header += joints.column_names()
    return header, np.hstack(cols)


def csv_text(result: dict, rate: float = DEFAULT_RATE) -> str:
    """The CSV file's text: floats written in full (shortest round-trip), contacts 0/1."""
    header, rows = csv_table(result, rate)
    first = CSV_COLUMNS.index("contact_LF")
    contacts = range(first, first + N_LEGS)
    lines = [",".join(header)]
    for row in rows:
        lines.append(",".join(str(int(v)) if c in contacts else repr(float(v)) for c, v in enumerate(row)))
    return "\n".join(lines) + "\n"


def write_csv(result: dict, path: str | os.PathLike, rate: float = DEFAULT_RATE) -> int:
    """Write the CSV atomically; returns the number of rows (without the header)."""
    text = csv_text(result, rate)
    write_text_atomic(path, text)
    return text.count("\n") - 1


# --------------------------------------------------------------------------------------
# Command line: ``quadruped-gui export RESULT.json --csv OUT.csv [--rate HZ]``.


def add_arguments(parser) -> None:
    parser.add_argument("result", help="result file (quadruped-gui/result@1)")
    parser.add_argument("--csv", required=True, help="write the sampled plan here (CSV)")
    parser.add_argument("--rate", type=float, default=DEFAULT_RATE,
                        help=f"rows per second (default {DEFAULT_RATE:g} Hz)")


def run(args) -> int:
    from ..files.atomic import check_output_path
    from ..files.results import load_result

    if not (math.isfinite(args.rate) and args.rate > 0):
        raise InputError(f"--rate: must be a positive number of Hz, got {args.rate:g}")
    check_output_path(args.csv, "--csv")
    d = load_result(args.result)
    try:
        transcription_of(d)
    except InputError as e:
        raise InputError(f"{args.result}: {e}") from None
    n = write_csv(d, args.csv, args.rate)
    print(f"{d.get('name', '?')}: wrote {n} rows at {args.rate:g} Hz "
          f"({transcription_of(d)} step rule) to {args.csv}")
    return 0
