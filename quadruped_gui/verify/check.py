"""Independent re-evaluation of a result file: constraints and physical fidelity.

Deliberately written apart from ``srbd`` and ``trajopt`` (own quaternion algebra, a
plain loop over knots), so that it can catch their mistakes.  Two things are checked:

* every constraint of the problem (start and goal, the dynamics of the transcription
  the result names: Euler with the exponential quaternion step, or "accurate", exact
  translation and Hermite–Simpson rotation with the file's midpoints; unit
  quaternions, no slip, ground, forces, friction pyramid, foot boxes), each as its
  largest unscaled violation;
* how physical the plan is beyond the Euler model: each step is integrated accurately
  (RK4, ``substeps`` per step, forces held, feet held) from ``x_k``, and compared with
  ``x_{k+1}``; the largest position (m), rotation (degrees) and body-rate (rad/s)
  defects are reported.

A result whose model has legs (a robot of the library or a robot file) is also held
against the robot's joints and motors (``robot_limits``, the check's own leg kinematics):
joint torques, joint ranges, reach, near-singular poses and joint speeds, with a verdict of
its own (``CheckReport.limits``) beside the constraints'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import robot_limits as _rl
from . import terrain_height as _th

DEFAULT_TOL = 1e-6
#: interior points of the segment between consecutive knots of a swing at which a swing
#: foot must be above the surface (docs/problem.md, "Terrain")
SWING_SAMPLES = 4


def _qmul(a, b):
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return np.array([a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
                     a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
                     a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
                     a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0])


def _qrot(q):
    """Rotation matrix of the unit quaternion q (normalised here)."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _qangle_deg(a, b):
    d = abs(float(np.dot(a, b))) / (np.linalg.norm(a) * np.linalg.norm(b))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


def _euler_quat(euler_zyx_deg):
    """q with R = Rx(x)·Ry(y)·Rz(z) for (z, y, x) degrees."""
    z, y, x = (math.radians(a) / 2.0 for a in euler_zyx_deg)
    qx = np.array([math.cos(x), math.sin(x), 0.0, 0.0])
    qy = np.array([math.cos(y), 0.0, math.sin(y), 0.0])
    qz = np.array([math.cos(z), 0.0, 0.0, math.sin(z)])
    return _qmul(_qmul(qx, qy), qz)


def _qexp(phi):
    th = float(np.linalg.norm(phi))
    if th < 1e-12:
        return np.array([1.0, *phi])
    return np.array([math.cos(th), *(math.sin(th) / th * np.asarray(phi))])


@dataclass
class CheckReport:
    violations: dict
    tol: float
    pos_defect: np.ndarray  # (K-1,) m
    rot_defect_deg: np.ndarray  # (K-1,) degrees
    where: dict = field(default_factory=dict)
    rate_defect: np.ndarray | None = None  # (K-1,) rad/s, largest component of ω
    transcription: str = "euler"
    #: the robot limits (``robot_limits.LimitsReport``), None for a model without legs
    limits: object = None

    def limits_lines(self) -> list[str]:
        """The "robot limits" section and its own verdict line; none without legs."""
        if self.limits is None:
            return []
        return self.limits.lines() + [self.limits.verdict()]

    def verdict(self) -> str:
        """The closing line: PASS, or FAIL with the violated groups."""
        if self.passed:
            return f"PASS: every constraint within {self.tol:g}"
        return f"FAIL: violated: {', '.join(self.violated)}"

    @property
    def passed(self) -> bool:
        return all(v <= self.tol for v in self.violations.values())

    @property
    def violated(self) -> list[str]:
        return [k for k, v in self.violations.items() if v > self.tol]

    def lines(self) -> list[str]:
        out = [f"dynamics checked against the {self.transcription} transcription",
               f"{'constraint':<18} {'largest violation':>18}  verdict"]
        for k, v in self.violations.items():
            where = f"  ({self.where[k]})" if k in self.where and v > self.tol else ""
            out.append(f"{k:<18} {v:>18.3e}  {'ok' if v <= self.tol else 'VIOLATED'}{where}")
        kp = int(np.argmax(self.pos_defect))
        kr = int(np.argmax(self.rot_defect_deg))
        out.append(f"fidelity vs RK4: largest position defect {self.pos_defect[kp]:.3e} m (step {kp}), "
                   f"largest rotation defect {self.rot_defect_deg[kr]:.3f}° (step {kr}); "
                   f"medians {np.median(self.pos_defect):.2e} m, {np.median(self.rot_defect_deg):.3f}°")
        if self.rate_defect is not None:
            kw = int(np.argmax(self.rate_defect))
            out.append(f"fidelity vs RK4: largest body-rate defect {self.rate_defect[kw]:.3e} rad/s (step {kw})")
        return out


def _cross(a, b):
    """a × b of two 3-vectors (numpy's ``cross`` costs about 40 µs a call: with five
    calls per rate, the check of a 2001-knot plan took 40 s)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _torque(feet, c, f):
    """Σ_i (foot_i − c) × f_i for feet and forces (4, 3)."""
    r = feet - c
    return np.array([np.dot(r[:, 1], f[:, 2]) - np.dot(r[:, 2], f[:, 1]),
                     np.dot(r[:, 2], f[:, 0]) - np.dot(r[:, 0], f[:, 2]),
                     np.dot(r[:, 0], f[:, 1]) - np.dot(r[:, 1], f[:, 0])])


def _body_rate(state, f, feet, mass, grav, inertia, inv):
    """Continuous SRBD derivative of the 13 body states [p v q ω] (feet and forces held)."""
    p, v, q, w = state[0:3], state[3:6], state[6:10], state[10:13]
    acc = f.sum(axis=0) / mass + np.array([0.0, 0.0, -grav])
    qd = 0.5 * _qmul(q, np.array([0.0, *w]))
    tau = _torque(feet, p, f)
    r = _qrot(q)
    wd = inv @ (r.T @ tau - _cross(w, inertia @ w))
    return np.concatenate([v, acc, qd, wd])


def _accurate_residual(xk, xn, mid, f, feet, dt, mass, grav, inertia, inv):
    """Residual (20,) of the accurate transcription over one step (see nlp/accurate.py):
    exact translation under the held forces, Hermite–Simpson for (q, ω) with the
    torque about the CoM where it is at 0, dt/2 and dt."""
    p, v, q, w = xk[0:3], xk[3:6], xk[6:10], xk[10:13]
    acc = f.sum(axis=0) / mass + np.array([0.0, 0.0, -grav])
    qm, wm = mid[0:4], mid[4:7]
    q1, w1 = xn[6:10], xn[10:13]

    def rate(t, qq, ww):
        c = p + v * t + 0.5 * acc * t * t
        tau = _torque(feet, c, f)
        r = _qrot(qq) * float(np.dot(qq, qq))  # the NLP's quadratic form for a non-unit q
        return inv @ (r.T @ tau - _cross(ww, inertia @ ww))

    g0, gm, g1 = rate(0.0, q, w), rate(0.5 * dt, qm, wm), rate(dt, q1, w1)
    psi1 = (w + 4.0 * wm + w1) / 6.0 + dt / 24.0 * _cross(w, w1)
    psim = (5.0 * w + 8.0 * wm - w1) / 24.0
    return np.concatenate([
        xn[0:3] - (p + v * dt + 0.5 * acc * dt * dt),
        xn[3:6] - (v + acc * dt),
        q1 - _qmul(q, _qexp(0.5 * dt * psi1)),
        w1 - w - dt / 6.0 * (g0 + 4.0 * gm + g1),
        wm - 0.5 * (w + w1) - dt / 8.0 * (g0 - g1),
        qm - _qmul(q, _qexp(0.5 * dt * psim))])


def check_result(d: dict, tol: float = DEFAULT_TOL, substeps: int = 20) -> CheckReport:
    """Re-evaluate a validated result (``results.validate_result``)."""
    a = d["arrays"]
    x, u, contact = a["x"], a["u"], a["contact"]
    m = d["model"]
    mass, grav, mu, flim = float(m["mass"]), float(m["gravity"]), float(m["friction"]), float(m["force_limit"])
    inertia = a["model.inertia"]
    inv = np.linalg.inv(inertia)
    nom, lo, hi = a["model.nominal_feet"], a["model.foot_lower"], a["model.foot_upper"]
    dt = float(d["dt"])
    K = x.shape[0]
    transcription = d.get("transcription", "euler")
    mid = a.get("mid")
    viol: dict[str, float] = {}
    where: dict[str, str] = {}

    def note(name, value, loc):
        if value > viol.get(name, 0.0):
            viol[name] = float(value)
            where[name] = loc
        else:
            viol.setdefault(name, 0.0)

    for name in ("initial state", "final state", "dynamics", "unit quaternion", "no slip",
                 "ground", "forces", "friction", "kinematics"):
        viol[name] = 0.0
    swing_height = float(m.get("swing_height", 0.0) or 0.0)
    if swing_height > 0.0:
        viol["swing height"] = 0.0
    terrain = (d.get("scenario") or {}).get("terrain")
    on_terrain = bool(terrain and terrain.get("features"))
    if on_terrain:
        for name in ("terrain contact", "terrain slope", "terrain gap",
                     "swing clearance", "terrain friction"):
            viol[name] = 0.0

    # Start and goal.
    for key, k, name in (("initial", 0, "initial state"), ("final", K - 1, "final state")):
        pose = d[key]
        pos = np.asarray(pose["position"], float)
        q_exp = _euler_quat(pose["euler_zyx_deg"])
        r = _qrot(q_exp)
        xk = x[k]
        note(name, np.abs(xk[0:3] - pos).max(), f"{key} position")
        note(name, np.abs(xk[3:6]).max(), f"{key} velocity")
        note(name, math.radians(_qangle_deg(xk[6:10], q_exp)), f"{key} orientation (rad)")
        if k == 0:
            note(name, np.abs(xk[10:13]).max(), "initial angular velocity")
        feet = pos + nom @ r.T
        feet[:, 2] = _th.height(terrain, feet[:, 0], feet[:, 1]) if on_terrain else 0.0
        note(name, np.abs(xk[13:25].reshape(4, 3) - feet).max(), f"{key} feet")

    states_next = []
    for k in range(K - 1):
        xk, xn = x[k], x[k + 1]
        f = u[k].reshape(4, 3)
        feet = xk[13:25].reshape(4, 3)
        if transcription == "accurate":
            res = _accurate_residual(xk, xn, mid[k], f, feet, dt, mass, grav, inertia, inv)
            note("dynamics", np.abs(res).max(), f"step {k}")
        else:
            rate = _body_rate(xk[0:13], f, feet, mass, grav, inertia, inv)
            euler = xk[0:13] + dt * rate
            euler[6:10] = _qmul(xk[6:10], _qexp(0.5 * dt * xk[10:13]))
            note("dynamics", np.abs(xn[0:13] - euler).max(), f"step {k}")
        # RK4 of the continuous dynamics over the step.
        s = xk[0:13].copy()
        h = dt / substeps
        for _ in range(substeps):
            k1 = _body_rate(s, f, feet, mass, grav, inertia, inv)
            k2 = _body_rate(s + 0.5 * h * k1, f, feet, mass, grav, inertia, inv)
            k3 = _body_rate(s + 0.5 * h * k2, f, feet, mass, grav, inertia, inv)
            k4 = _body_rate(s + h * k3, f, feet, mass, grav, inertia, inv)
            s = s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            s[6:10] /= np.linalg.norm(s[6:10])
        states_next.append(s)
        for i in range(4):
            fi = f[i]
            if contact[k, i] and on_terrain:  # the pyramid on the normal, towr's tangents
                pi = feet[i]
                n = _th.normal(terrain, pi[0], pi[1])
                _, grad = _th.height_and_gradient(terrain, pi[0], pi[1])
                t1 = np.array([1.0, 0.0, grad[0]]) / math.sqrt(1.0 + grad[0] ** 2)
                t2 = np.array([0.0, 1.0, grad[1]]) / math.sqrt(1.0 + grad[1] ** 2)
                fn = float(fi @ n)
                note("forces", max(0.0, -fn), f"step {k} leg {i}: pulling (f·n < 0)")
                note("forces", max(0.0, fn - flim), f"step {k} leg {i}: f·n above the force limit")
                note("terrain friction", max(abs(float(fi @ t1)) - mu * fn, abs(float(fi @ t2)) - mu * fn, 0.0),
                     f"step {k} leg {i}")
                if contact[k + 1, i]:
                    note("no slip", np.abs(xn[13 + 3 * i:15 + 3 * i] - xk[13 + 3 * i:15 + 3 * i]).max(),
                         f"step {k} leg {i}")
            elif contact[k, i]:
                note("forces", max(0.0, -fi[2]), f"step {k} leg {i}: pulling")
                note("friction", max(abs(fi[0]) - mu * fi[2], abs(fi[1]) - mu * fi[2], 0.0), f"step {k} leg {i}")
                if contact[k + 1, i]:
                    note("no slip", np.abs(xn[13 + 3 * i:15 + 3 * i] - xk[13 + 3 * i:15 + 3 * i]).max(),
                         f"step {k} leg {i}")
            else:
                note("forces", np.abs(fi).max(), f"step {k} leg {i}: force in swing")
            note("forces", max(0.0, np.abs(fi).max() - flim), f"step {k} leg {i}: above the force limit")

    for k in range(K):
        xk = x[k]
        note("unit quaternion", abs(float(np.dot(xk[6:10], xk[6:10])) - 1.0), f"knot {k}")
        r = _qrot(xk[6:10])
        for i in range(4):
            foot = xk[13 + 3 * i:16 + 3 * i]
            if on_terrain:
                pass  # the terrain rows below
            else:
                note("ground", max(0.0, -foot[2]), f"knot {k} leg {i}: below ground")
            if contact[k, i] and not on_terrain:
                note("ground", abs(foot[2]), f"knot {k} leg {i}: not on the ground in contact")
            rel = r.T @ (foot - xk[0:3])
            note("kinematics", max(0.0, (lo[i] - rel).max(), (rel - hi[i]).max()), f"knot {k} leg {i}")

    if on_terrain:
        _terrain_rows(terrain, x, contact, m, note)

    if swing_height > 0.0:  # every swing with a free knot lifts its foot that high at some knot
        for i in range(4):
            k = 0
            while k < K:
                if contact[k, i]:
                    k += 1
                    continue
                e = k
                while e + 1 < K and not contact[e + 1, i]:
                    e += 1
                free = range(max(k, 1), min(e, K - 2) + 1)
                if len(free):
                    top = max(x[j, 13 + 3 * i + 2] - (float(_th.height(terrain, x[j, 13 + 3 * i], x[j, 14 + 3 * i]))
                                                      if on_terrain else 0.0) for j in free)
                    note("swing height", max(0.0, swing_height - top), f"leg {i} swing from knot {free[0]}")
                k = e + 1

    nxt = np.array(states_next)
    pos_def = np.linalg.norm(nxt[:, 0:3] - x[1:, 0:3], axis=1)
    rot_def = np.array([_qangle_deg(nxt[k, 6:10], x[k + 1, 6:10]) for k in range(K - 1)])
    rate_def = np.abs(nxt[:, 10:13] - x[1:, 10:13]).max(axis=1)
    return CheckReport(viol, tol, pos_def, rot_def, where, rate_def, transcription,
                       limits=_rl.robot_limits(d, tol))


def _terrain_rows(terrain, x, contact, m, note) -> None:
    """The terrain's rows, re-evaluated with ``terrain_height`` (docs/problem.md, "Terrain"):
    stance feet on the surface, on ground within the slope limit and in no gap; swing feet
    at least the clearance above it at the knots and at ``SWING_SAMPLES`` interior points of
    each segment between consecutive knots (the clearance between two free swing knots,
    the surface itself from or to a stance knot or the fixed start or goal feet)."""
    K = len(x)
    clearance = float(m.get("swing_clearance", 0.0) or 0.0)
    slope_limit = float(m.get("max_stance_slope_deg", 30.0))
    feet = x[:, 13:25].reshape(K, 4, 3)
    h = _th.height(terrain, feet[:, :, 0], feet[:, :, 1])
    slope = _th.slope_deg(terrain, feet[:, :, 0], feet[:, :, 1])
    gap = _th.in_gap(terrain, feet[:, :, 0], feet[:, :, 1])
    for k in range(K):
        for i in range(4):
            above = float(feet[k, i, 2] - h[k, i])
            if contact[k, i] or k in (0, K - 1):
                note("terrain contact", abs(above), f"knot {k} leg {i}: {above:+.3g} m off the surface")
            if contact[k, i]:
                note("terrain slope", max(0.0, float(slope[k, i]) - slope_limit),
                     f"knot {k} leg {i}: ground sloping {slope[k, i]:.1f}° (degrees over the limit)")
                note("terrain gap", 1.0 if gap[k, i] else 0.0, f"knot {k} leg {i} stands in a gap")
            elif 0 < k < K - 1:
                note("swing clearance", max(0.0, clearance - above),
                     f"knot {k} leg {i}: {above:.3g} m above the surface")
    s = np.arange(1, SWING_SAMPLES + 1) / (SWING_SAMPLES + 1)
    for k in range(K - 1):
        for i in range(4):
            if contact[k, i] and contact[k + 1, i]:
                continue
            both = not contact[k, i] and not contact[k + 1, i] and k > 0 and k + 1 < K - 1
            need = clearance if both else 0.0
            pts = (1.0 - s)[:, None] * feet[k, i] + s[:, None] * feet[k + 1, i]
            gap_h = _th.height(terrain, pts[:, 0], pts[:, 1])
            worst = float(np.max(need - (pts[:, 2] - gap_h)))
            note("swing clearance", max(0.0, worst), f"between knots {k} and {k + 1}, leg {i}: "
                 f"{-worst + need:.3g} m above the surface")


def step_defects(d: dict, substeps: int = 20) -> dict:
    """Per-step fidelity of a validated result against RK4, each (K−1,): ``position`` m,
    ``rotation_deg`` degrees, ``rate`` largest body-rate component rad/s (step k runs from knot k to k+1)."""
    r = check_result(d, substeps=substeps)
    return {"position": r.pos_defect, "rotation_deg": r.rot_defect_deg, "rate": r.rate_defect}
