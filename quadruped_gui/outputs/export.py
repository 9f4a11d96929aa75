"""A plan sampled in time by its own step rule, and the CSV export.

``sample_plan(result, times)`` evaluates a result between its knots the way the plan
itself steps (the transcription named in the result, ``"euler"`` when absent), with
``τ = t − t_k`` inside the step ``[t_k, t_{k+1})`` and the step's forces ``f_k`` held:

=========  ===================================  ===========================================
quantity   euler                                accurate (Hermite–Simpson, ``σ = τ/dt``)
=========  ===================================  ===========================================
p          p_k + τ v_k                          p_k + τ v_k + ½ τ² a_k
v          v_k + τ a_k                          v_k + τ a_k
q          q_k ⊗ exp(½ ω_k τ)                   q_k ⊗ exp(½ τ [ω̄(σ) + (2σ−1) dt/24 ω_k × ω_{k+1}])
ω          ω_k + τ ω̇(x_k, f_k)                  quadratic through ω_k, ω_m, ω_{k+1} at σ = 0, ½, 1
feet       linear from knot k to knot k+1       linear from knot k to knot k+1
=========  ===================================  ===========================================

``a_k = Σf/m + g`` is constant over the step.  In an accurate plan ``ω_m`` is the
step's midpoint rate (the result's ``mid``) and ``ω̄(σ)`` the mean of the quadratic rate
over ``[0, τ]``, so the sample is the plan's own midpoint quaternion ``q_m`` at σ = ½
and lands on ``q_{k+1}`` by the transcription's Simpson-plus-commutator step at σ = 1
(see ``nlp/accurate.py``).  At a knot's time the sample is the knot's state, bit for
bit.  Forces and contacts are those of the interval containing t; the final knot takes
the last interval's.  Euler angles are the project's ZYX ``(z, y, x)`` = (yaw, pitch,
roll) degrees with ``R = Rx·Ry·Rz``, unwrapped over time.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..files.atomic import write_text_atomic
from ..errors import InputError
from ..srbd import (FEET, LEGS, N_LEGS, P, Q, V, W, Model, dynamics, quat_conj, quat_exp, quat_log, quat_mul, quat_to_euler_zyx)

TRANSCRIPTIONS = ("euler", "accurate")
DEFAULT_RATE = 100.0  # Hz
MAX_ROWS = 5_000_000
_TIME_TOL = 1e-9  # s: a sample this close to a knot is that knot

CSV_COLUMNS = (["t", "p_x", "p_y", "p_z", "v_x", "v_y", "v_z", "q_w", "q_x", "q_y", "q_z",
                "yaw_deg", "pitch_deg", "roll_deg", "w_x", "w_y", "w_z"]
               + [f"{leg}_{c}" for leg in LEGS for c in "xyz"]
               + [f"f_{leg}_{c}" for leg in LEGS for c in "xyz"]
               + [f"contact_{leg}" for leg in LEGS])


def validated(result: dict) -> dict:
    """A result dict with its ``arrays`` (``results.validate_result``), validating if needed."""
    if isinstance(result, dict) and "arrays" in result:
        return result
    from ..files.results import validate_result
    return validate_result(result)


def transcription_of(result: dict) -> str:
    """The result's ``"transcription"`` (``"euler"`` when absent); ``InputError`` if unknown."""
    tr = result.get("transcription", "euler")
    if tr not in TRANSCRIPTIONS:
        raise InputError(f"transcription: expected one of {', '.join(TRANSCRIPTIONS)}, got {tr!r}")
    return tr


def result_model(result: dict) -> Model:
    """The resolved robot of a validated result (mass, gravity and inertia are what the
    dynamics need)."""
    m = result["model"]
    return Model(mass=m["mass"], gravity=m["gravity"], inertia=result["arrays"]["model.inertia"])


@dataclass
class PlanSamples:
    """A plan at times ``t`` (N,) s: ``p``, ``v`` (N, 3) world m, m/s; ``q`` (N, 4) scalar
    first, body→world; ``w`` (N, 3) body rad/s; ``feet`` (N, 4, 3) world m; ``forces``
    (N, 4, 3) world N; ``contact`` (N, 4) bool; ``euler_zyx_deg`` (N, 3) (yaw, pitch, roll)
    unwrapped; ``interval`` (N,) index of the step each sample falls in (K−2 at the end);
    ``knot`` (N,) the knot index where the sample is a knot, else −1."""

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    q: np.ndarray
    w: np.ndarray
    feet: np.ndarray
    forces: np.ndarray
    contact: np.ndarray
    euler_zyx_deg: np.ndarray
    interval: np.ndarray
    knot: np.ndarray

    def __len__(self) -> int:
        return len(self.t)


def step_rates(result: dict) -> dict:
    """Per-step constants of the plan's step rule, (K−1, 3) each: ``a`` world m/s², ``wdot``
    body rad/s² (at x_k, f_k), ``wbar`` the constant rate that carries q_k onto q_{k+1} by
    the exponential step (body rad/s), ``h`` (K−1,) s."""
    a = result["arrays"]
    x, u = a["x"], a["u"]
    model = result_model(result)
    rate = dynamics(model, x[:-1], u)
    h = np.diff(a["t"])
    q0, q1 = x[:-1, Q], x[1:, Q]
    q0 = q0 / np.linalg.norm(q0, axis=1, keepdims=True)
    q1 = q1 / np.linalg.norm(q1, axis=1, keepdims=True)
    rel = quat_mul(quat_conj(q0), q1)
    rel *= np.where(rel[:, :1] < 0.0, -1.0, 1.0)  # the shorter way round
    wbar = 2.0 * quat_log(rel) / h[:, None]
    return {"a": rate[:, V], "wdot": rate[:, W], "wbar": wbar, "h": h}


def _step_rates_of(result: dict) -> dict:
    """``step_rates`` of a validated result, kept in its ``arrays`` while ``x`` and ``u``
    are the same arrays (a replay samples one plan at every frame)."""
    a = result["arrays"]
    cached = a.get("_step_rates")
    if cached is not None and cached[0] is a["x"] and cached[1] is a["u"]:
        return cached[2]
    r = step_rates(result)
    a["_step_rates"] = (a["x"], a["u"], r)
    return r


def _unwrap_like(raw: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """``raw`` angles (deg) shifted by whole turns to lie nearest ``ref``."""
    return raw + 360.0 * np.round((ref - raw) / 360.0)


def sample_plan(result: dict, times) -> PlanSamples:
    """The plan at ``times`` (N,) s, clamped to ``[t_0, t_f]``, by its own step rule (see
    the module docstring)."""
    result = validated(result)
    tr = transcription_of(result)
    a = result["arrays"]
    tk, x, u, contact = a["t"], a["x"], a["u"], a["contact"]
    K = len(tk)
    times = np.clip(np.asarray(times, dtype=float).reshape(-1), tk[0], tk[-1])
    k = np.clip(np.searchsorted(tk, times + _TIME_TOL, side="right") - 1, 0, K - 1)
    tau = times - tk[k]
    on_knot = np.abs(tau) <= _TIME_TOL
    tau = np.where(on_knot, 0.0, tau)
    iv = np.minimum(k, K - 2)  # the step each sample is in (the final knot: the last one)
    nxt = np.minimum(k + 1, K - 1)
    r = _step_rates_of(result)
    ta = tau[:, None]
    xk = x[k]
    acc = r["a"][iv]
    if tr == "accurate":
        p = xk[:, P] + ta * xk[:, V] + 0.5 * ta * ta * acc
        sg = np.where(k < K - 1, tau / r["h"][iv], 0.0)[:, None]
        w0, wm, w1 = x[iv, W], a["mid"][iv, 4:7], x[iv + 1, W]
        w = (2 * sg * sg - 3 * sg + 1) * w0 + (4 * sg - 4 * sg * sg) * wm + (2 * sg * sg - sg) * w1
        mean = ((2 * sg * sg / 3 - 1.5 * sg + 1) * w0 + (2 * sg - 4 * sg * sg / 3) * wm
                + (2 * sg * sg / 3 - 0.5 * sg) * w1)
        psi = mean + (2 * sg - 1) * (r["h"][iv, None] / 24.0) * np.cross(w0, w1)
        q = quat_mul(xk[:, Q], quat_exp(0.5 * ta * psi))
    else:
        p = xk[:, P] + ta * xk[:, V]
        w = xk[:, W] + ta * r["wdot"][iv]
        q = quat_mul(xk[:, Q], quat_exp(0.5 * ta * xk[:, W]))
    v = xk[:, V] + ta * acc
    frac = np.where(k < K - 1, tau / r["h"][iv], 0.0)[:, None]
    feet = xk[:, FEET] + frac * (x[nxt, FEET] - xk[:, FEET])
    # Knots are the knots' states exactly.
    kn = np.flatnonzero(on_knot)
    p[kn], v[kn], q[kn], w[kn], feet[kn] = x[k[kn], P], x[k[kn], V], x[k[kn], Q], x[k[kn], W], x[k[kn], FEET]
    # Euler angles, unwrapped along the knots, then each sample by whole turns next to its step's start.
    knot_euler = np.unwrap(quat_to_euler_zyx(x[:, Q]), period=360.0, axis=0)
    euler = _unwrap_like(quat_to_euler_zyx(q), knot_euler[k])
    return PlanSamples(t=times, p=p, v=v, q=q, w=w, feet=feet.reshape(-1, N_LEGS, 3),
                       forces=u[iv].reshape(-1, N_LEGS, 3), contact=contact[iv].copy(),
                       euler_zyx_deg=euler, interval=iv, knot=np.where(on_knot, k, -1))


def robot_pose_at(result: dict, t: float, ghost: bool = False):
    """The robot to draw at ``t`` s (``scene3d.RobotPose``), by the plan's step rule."""
    from ..scene.scene3d import RobotPose

    s = sample_plan(result, [t])
    return RobotPose(tuple(s.p[0]), tuple(s.q[0]), tuple(map(tuple, s.feet[0])),
                     None if ghost else tuple(bool(c) for c in s.contact[0]), ghost)


def overlay_state_at(result: dict, t: float, ghost: dict | None = None):
    """What ``scene3d.overlay_scene`` draws at ``t`` s (``scene3d.OverlayState``): this
    plan's CoM, feet, forces and contacts at t, its knots for the swing paths, and
    ``ghost`` (another result) at the same time with its CoM path."""
    from ..scene.scene3d import OverlayState

    result = validated(result)
    s = sample_plan(result, [t])
    a = result["arrays"]
    g_pose = g_path = None
    if ghost is not None:
        ghost = validated(ghost)
        g_pose = robot_pose_at(ghost, t, ghost=True)
        g_path = ghost["arrays"]["x"][:, P]
    return OverlayState(position=tuple(s.p[0]), feet=tuple(map(tuple, s.feet[0])),
                        forces=tuple(map(tuple, s.forces[0])), contact=tuple(bool(c) for c in s.contact[0]),
                        plan_x=a["x"], plan_contact=a["contact"], ghost=g_pose, ghost_path=g_path)


def export_times(t_final: float, rate: float) -> np.ndarray:
    """Row times ``0, 1/rate, 2/rate, …`` up to ``t_final``, and ``t_final`` itself as the
    last row (when it is not on that grid)."""
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise InputError(f"--rate: must be a positive number of Hz, got {rate!r}")
    n = int(math.floor(t_final * rate + 1e-9))
    if n + 2 > MAX_ROWS:
        raise InputError(f"--rate: {rate:g} Hz gives {n + 1} rows over {t_final:g} s; at most {MAX_ROWS} allowed")
    times = np.arange(n + 1) / float(rate)
    if t_final - times[-1] > _TIME_TOL:
        times = np.append(times, t_final)
    else:
        times[-1] = t_final
    return times


def csv_table(result: dict, rate: float = DEFAULT_RATE) -> tuple[list[str], np.ndarray]:
    """Header (``CSV_COLUMNS``) and rows (N, 45) of the plan sampled at ``rate`` Hz."""
    result = validated(result)
    s = sample_plan(result, export_times(float(result["arrays"]["t"][-1]), rate))
    n = len(s)
    rows = np.hstack([s.t[:, None], s.p, s.v, s.q, s.euler_zyx_deg, s.w, s.feet.reshape(n, 12),
                      s.forces.reshape(n, 12), s.contact.astype(float)])
    return list(CSV_COLUMNS), rows


def csv_text(result: dict, rate: float = DEFAULT_RATE) -> str:
    """The CSV file's text: floats written in full (shortest round-trip), contacts 0/1."""
    header, rows = csv_table(result, rate)
    nc = N_LEGS
    lines = [",".join(header)]
    for row in rows:
        lines.append(",".join([repr(float(v)) for v in row[:-nc]] + [str(int(c)) for c in row[-nc:]]))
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
