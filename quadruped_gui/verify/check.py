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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

DEFAULT_TOL = 1e-6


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
        feet[:, 2] = 0.0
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
            if contact[k, i]:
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
            note("ground", max(0.0, -foot[2]), f"knot {k} leg {i}: below ground")
            if contact[k, i]:
                note("ground", abs(foot[2]), f"knot {k} leg {i}: not on the ground in contact")
            rel = r.T @ (foot - xk[0:3])
            note("kinematics", max(0.0, (lo[i] - rel).max(), (rel - hi[i]).max()), f"knot {k} leg {i}")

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
                    top = max(x[j, 13 + 3 * i + 2] for j in free)
                    note("swing height", max(0.0, swing_height - top), f"leg {i} swing from knot {free[0]}")
                k = e + 1

    nxt = np.array(states_next)
    pos_def = np.linalg.norm(nxt[:, 0:3] - x[1:, 0:3], axis=1)
    rot_def = np.array([_qangle_deg(nxt[k, 6:10], x[k + 1, 6:10]) for k in range(K - 1)])
    rate_def = np.abs(nxt[:, 10:13] - x[1:, 10:13]).max(axis=1)
    return CheckReport(viol, tol, pos_def, rot_def, where, rate_def, transcription)


def step_defects(d: dict, substeps: int = 20) -> dict:
    """Per-step fidelity of a validated result against RK4, each (K−1,): ``position`` m,
    ``rotation_deg`` degrees, ``rate`` largest body-rate component rad/s (step k runs from knot k to k+1)."""
    r = check_result(d, substeps=substeps)
    return {"position": r.pos_defect, "rotation_deg": r.rot_defect_deg, "rate": r.rate_defect}
