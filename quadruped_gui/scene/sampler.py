"""The one sampler of a plan: a result between its knots by its own step rule.

The replay (``gui.logic.Trajectory``), the overlays, the timeline, the CSV export and the
GIF all sample a plan here.  ``sample_plan(result, times)`` evaluates a result the way the
plan itself steps (the transcription named in the result, ``"euler"`` when absent), with
``τ = t − t_k`` inside the step ``[t_k, t_{k+1})`` and the step's forces ``f_k`` held:

=========  ===================================  ===========================================
quantity   euler                                accurate (Hermite–Simpson, ``σ = τ/dt``)
=========  ===================================  ===========================================
p          p_k + τ v_k                          p_k + τ v_k + ½ τ² a_k
v          v_k + τ a_k                          v_k + τ a_k
q          q_k ⊗ exp(½ ω_k τ)                   q_k ⊗ exp(½ τ [ω̄(σ) + (2σ−1) dt/24 ω_k × ω_{k+1}])
ω          ω_k + τ ω̇(x_k, f_k)                  quadratic through ω_k, ω_m, ω_{k+1} at σ = 0, ½, 1
feet       from knot k to knot k+1: linear, or on a plan solved with a swing height the
           shape-preserving arc of ``schedule.swing.swing_arc`` (planted feet stay still)
=========  ===================================  ===========================================

``a_k = Σf/m + g`` is constant over the step.  In an accurate plan ``ω_m`` is the
step's midpoint rate (the result's ``mid``) and ``ω̄(σ)`` the mean of the quadratic rate
over ``[0, τ]``, so the sample is the plan's own midpoint quaternion ``q_m`` at σ = ½
and lands on ``q_{k+1}`` by the transcription's Simpson-plus-commutator step at σ = 1
(see ``nlp/accurate.py``).  At a knot's time the sample is the knot's state and contacts,
bit for bit.  Between knots the contacts and forces are those of the step (``f_k`` acts
over ``[t_k, t_{k+1})`` for the legs in contact at knot k, as in the NLP); the final knot
takes the last step's forces.  Euler angles are the project's ZYX ``(z, y, x)`` = (yaw,
pitch, roll) degrees with ``R = Rx·Ry·Rz``, unwrapped over time.

A plan that is not a full result (knots without forces or model: ``sample_knots``)
is sampled for its pose only, by the Euler rule, the one its knots alone determine.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..files.solver_settings import TRANSCRIPTIONS
from ..schedule.contacts import planted_feet
from ..schedule.swing import swing_arc
from ..srbd import FEET, N_LEGS, P, Q, V, W, Model, dynamics, quat_conj, quat_exp, quat_log, quat_mul, quat_to_euler_zyx
from .scene3d import Foothold, OverlayState, RobotPose

TIME_TOL = 1e-9  # s: a sample this close to a knot is that knot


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


def swing_height_of(result: dict | None) -> float:
    """The swing height (m) a result was solved with: its resolved ``model`` or its
    scenario's model; 0 when it says none."""
    if not isinstance(result, dict):
        return 0.0
    for model in (result.get("model"), (result.get("scenario") or {}).get("model")):
        if isinstance(model, dict) and isinstance(model.get("swing_height"), (int, float)):
            return float(model["swing_height"])
    return 0.0


@dataclass
class PlanSamples:
    """A plan at times ``t`` (N,) s: ``p``, ``v`` (N, 3) world m, m/s; ``q`` (N, 4) scalar
    first, body→world; ``w`` (N, 3) body rad/s; ``feet`` (N, 4, 3) world m; ``forces``
    (N, 4, 3) world N; ``contact`` (N, 4) bool; ``euler_zyx_deg`` (N, 3) (yaw, pitch, roll)
    unwrapped; ``interval`` (N,) index of the step each sample falls in (K−2 at the end);
    ``knot`` (N,) the knot index where the sample is a knot, else −1.  From
    ``sample_knots`` (no forces), ``v``, ``w`` and ``forces`` are None."""

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray | None
    q: np.ndarray
    w: np.ndarray | None
    feet: np.ndarray
    forces: np.ndarray | None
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
    return {"a": rate[:, V], "wdot": rate[:, W], "wbar": wbar, "h": h, "knot_euler": _knot_euler(x)}


def _knot_euler(x: np.ndarray) -> np.ndarray:
    """The knots' ZYX Euler angles (K, 3) deg, unwrapped along the knots."""
    return np.unwrap(quat_to_euler_zyx(x[:, Q]), period=360.0, axis=0)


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
    a = result["arrays"]
    return _sample(a["t"], a["x"], a["contact"], times, transcription_of(result), a["u"], a.get("mid"),
                   _step_rates_of(result), swing_height_of(result) > 0.0)


def sample_knots(t, x, contact, times, swing_arcs: bool = False) -> PlanSamples:
    """The pose of a plan given by its knots only — times ``t`` (K,) s, states ``x``
    (K, 25), contacts (K, 4) — at ``times``, by the Euler rule (no forces: ``v``, ``w``
    and ``forces`` None); ``swing_arcs``: feet on ``swing.swing_arc``."""
    return _sample(np.asarray(t, float), np.asarray(x, float), np.asarray(contact, bool), times, "euler",
                   None, None, None, swing_arcs)


def _sample(tk, x, contact, times, tr, u, mid, r, swing_arcs) -> PlanSamples:
    K = len(tk)
    times = np.clip(np.asarray(times, dtype=float).reshape(-1), tk[0], tk[-1])
    k = np.clip(np.searchsorted(tk, times + TIME_TOL, side="right") - 1, 0, K - 1)
    tau = times - tk[k]
    on_knot = np.abs(tau) <= TIME_TOL
    tau = np.where(on_knot, 0.0, tau)
    iv = np.minimum(k, K - 2)  # the step each sample is in (the final knot: the last one)
    nxt = np.minimum(k + 1, K - 1)
    h = np.diff(tk) if r is None else r["h"]
    ta = tau[:, None]
    xk = x[k]
    v = w = forces = None
    if tr == "accurate":
        acc = r["a"][iv]
        p = xk[:, P] + ta * xk[:, V] + 0.5 * ta * ta * acc
        sg = np.where(k < K - 1, tau / h[iv], 0.0)[:, None]
        w0, wm, w1 = x[iv, W], mid[iv, 4:7], x[iv + 1, W]
        w = (2 * sg * sg - 3 * sg + 1) * w0 + (4 * sg - 4 * sg * sg) * wm + (2 * sg * sg - sg) * w1
        mean = ((2 * sg * sg / 3 - 1.5 * sg + 1) * w0 + (2 * sg - 4 * sg * sg / 3) * wm
                + (2 * sg * sg / 3 - 0.5 * sg) * w1)
        psi = mean + (2 * sg - 1) * (h[iv, None] / 24.0) * np.cross(w0, w1)
        q = quat_mul(xk[:, Q], quat_exp(0.5 * ta * psi))
    else:
        p = xk[:, P] + ta * xk[:, V]
        q = quat_mul(xk[:, Q], quat_exp(0.5 * ta * xk[:, W]))
        if r is not None:
            w = xk[:, W] + ta * r["wdot"][iv]
    if r is not None:
        v = xk[:, V] + ta * r["a"][iv]
        forces = u[iv].reshape(-1, N_LEGS, 3)
    if swing_arcs:
        feet = swing_arc({"t": tk, "x": x}, times).reshape(-1, 3 * N_LEGS)
    else:
        frac = np.where(k < K - 1, tau / h[iv], 0.0)[:, None]
        feet = xk[:, FEET] + frac * (x[nxt, FEET] - xk[:, FEET])
    # Knots are the knots' states exactly.
    kn = np.flatnonzero(on_knot)
    p[kn], q[kn], feet[kn] = x[k[kn], P], x[k[kn], Q], x[k[kn], FEET]
    if v is not None:
        v[kn], w[kn] = x[k[kn], V], x[k[kn], W]
    # Euler angles, unwrapped along the knots, then each sample by whole turns next to its step's start.
    knot_euler = _knot_euler(x) if r is None else r["knot_euler"]
    euler = _unwrap_like(quat_to_euler_zyx(q), knot_euler[k])
    return PlanSamples(t=times, p=p, v=v, q=q, w=w, feet=feet.reshape(-1, N_LEGS, 3), forces=forces,
                       contact=contact[k].copy(), euler_zyx_deg=euler, interval=iv, knot=np.where(on_knot, k, -1))


def robot_pose_at(result: dict, t: float, ghost: bool = False):
    """The robot to draw at ``t`` s (``scene3d.RobotPose``), by the plan's step rule."""
    s = sample_plan(result, [t])
    return RobotPose(tuple(s.p[0]), tuple(s.q[0]), tuple(map(tuple, s.feet[0])),
                     None if ghost else tuple(bool(c) for c in s.contact[0]), ghost)


def result_terrain(result: dict):
    """The terrain a validated result was solved on (its scenario's), None when flat."""
    terrain = getattr(result.get("scenario_obj"), "terrain", None)
    return None if terrain is None or terrain.is_flat else terrain


def plan_footholds(result: dict) -> tuple[tuple, np.ndarray]:
    """Every foothold of a plan (``scene3d.Foothold``, by leg then time): one per contact
    run of its knots' contacts, where the plan holds the foot (``contacts.planted_feet``),
    with the terrain feature under it; and the body's yaw (rad) at each one's planted
    knot. Kept with the validated result's arrays (a replay asks at every frame)."""
    result = validated(result)
    a = result["arrays"]
    cached = a.get("_footholds")
    if cached is not None and cached[0] is a["x"] and cached[1] is a["contact"]:
        return cached[2]
    x, t = a["x"], a["t"]
    terrain = result_terrain(result)
    out, knots = [], []
    for i, first, last, k, pos in planted_feet(x[:, FEET].reshape(-1, N_LEGS, 3), a["contact"]):
        feature = int(terrain.feature_at(pos[0], pos[1])) if terrain is not None else -1
        kind = terrain.features[feature].kind if feature >= 0 else ""
        out.append(Foothold(i, first, last, float(t[first]), float(t[last]), tuple(float(v) for v in pos),
                            feature, kind))
        knots.append(k)
    yaws = np.radians(_knot_euler(x)[knots, 0]) if knots else np.zeros(0)
    value = (tuple(out), yaws)
    a["_footholds"] = (a["x"], a["contact"], value)
    return value


def overlay_state_at(result: dict, t: float, ghost: dict | None = None):
    """What ``scene3d.overlay_scene`` draws at ``t`` s (``scene3d.OverlayState``): this
    plan's CoM, feet, forces and contacts at t, its knots for the swing paths, its
    footholds (``plan_footholds``) and terrain, and ``ghost`` (another result) at the
    same time with its CoM path."""
    result = validated(result)
    s = sample_plan(result, [t])
    a = result["arrays"]
    footholds, yaws = plan_footholds(result)
    g_pose = g_path = None
    if ghost is not None:
        ghost = validated(ghost)
        g_pose = robot_pose_at(ghost, t, ghost=True)
        g_path = ghost["arrays"]["x"][:, P]
    return OverlayState(position=tuple(s.p[0]), feet=tuple(map(tuple, s.feet[0])),
                        forces=tuple(map(tuple, s.forces[0])), contact=tuple(bool(c) for c in s.contact[0]),
                        plan_x=a["x"], plan_contact=a["contact"], ghost=g_pose, ghost_path=g_path,
                        footholds=footholds, foothold_yaws=yaws,
                        terrain=result_terrain(result))
