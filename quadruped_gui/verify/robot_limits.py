"""What a plan asks of a robot's joints: the check's own leg kinematics (numpy only).

The independent witness of ``check`` for a result whose ``model`` block holds ``legs``
(docs/robots.md, "Keys" and "Conventions"): for every leg and knot it finds the joint
angles by inverse kinematics of the foot, the joint torques that hold the plan's contact
force, and the joint speeds of the foot's knot-to-knot motion, and compares them with the
robot's joint ranges and motor limits.  It is written apart from ``model.kinematics``
(which the solver's joint-limit rows and the window use) and shares no code with it:

* **the foot's centre** is ``foot_radius`` above the state's foot (its contact point) along
  the world's vertical; relative to the hip, in the body frame, it is
  ``Rᵀ (foot + r e_z − p) − hip`` with ``R`` the body's rotation and ``p`` the CoM;
* **inverse kinematics** (ours, knee direction per ``knee``): the leg's plane turns about the
  body's x axis through the hip (``haa``): the foot lies at ``(s·d, w)`` in that plane's
  (y, z), ``w = −√(y² + z² − d²)`` below the abduction axis, and ``cos q1``, ``sin q1`` follow
  from one 2 × 2 rotation; in the plane, with ``(a, b) = (x − ox, w − oz)`` and
  ``ρ = |(a, b)|``, the knee angle is ``±acos((ρ² − l1² − l2²) / (2 l1 l2))`` and the hip
  flexion solves the linear pair ``−a = A sin q2 + B cos q2``, ``−b = A cos q2 − B sin q2``
  (``A = l1 + l2 cos q3``, ``B = l2 sin q3``).  A foot beyond reach (``ρ`` outside
  ``[|l1 − l2|, l1 + l2]``, or nearer the abduction axis than ``d``) is *unreachable* by
  that many metres, and its angles are those of the nearest pose;
* each angle is taken as the turn of it nearest to the joint's range (``range excess`` is
  how far it still lies outside, rad);
* **torques** by virtual work about each joint's axis, ``τ_j = a_j · ((c − o_j) × F)``, with
  ``F = −Rᵀ f`` the foot's push on the ground in the body frame, ``a_j`` the joint's axis
  and ``o_j`` a point of it (the hip, the hip flexion axis's point, the knee): that is
  ``Jᵀ(q) F``.  Torques count in stance only (the legs are massless);
* **speeds** ``|Δq| / dt`` between consecutive knots (the shorter way round);
* **near-singular** poses (``det J = −w'·l1·l2·sin q3``, ``w'`` the foot's height below the
  abduction axis in the leg's plane): a stretched or folded knee (``|sin q3|`` <
  ``STRETCH_TOL``), a foot on the abduction axis (``|w'|`` < ``AXIS_TOL``·(l1 + l2)).

The verdict (``LimitsReport.passed``) fails on an unreachable foot (m over the tolerance), a
torque over its limit (``|τ|/limit − 1`` over the tolerance) or a joint outside its range (rad
over the tolerance), torques and ranges judged only where the foot is within reach; near-singular poses and speeds are reported, never failed on (most
robot files give no speed limit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

LEGS = ("LF", "LH", "RF", "RH")
JOINTS = ("haa", "hfe", "kfe")
SIDE = {"LF": 1.0, "LH": 1.0, "RF": -1.0, "RH": -1.0}
STRETCH_TOL = 0.05
AXIS_TOL = 0.05
REACH_EPS = 1e-9  # m: a foot this close to its workspace's edge is on it (rounding)


@dataclass(frozen=True)
class LegGeometry:
    """One leg as the check reads it from a result's ``model.legs.<name>``."""

    name: str
    hip: np.ndarray  # (3,) body frame from the CoM, m
    ox: float
    oz: float
    d: float
    l1: float
    l2: float
    knee: float  # −1 backward (kfe < 0), +1 forward
    radius: float
    lower: np.ndarray  # (3,) rad
    upper: np.ndarray
    torque: np.ndarray  # (3,) N·m
    speed: np.ndarray  # (3,) rad/s, NaN where none is given

    @property
    def side(self) -> float:
        return SIDE[self.name]


def leg_geometry(name: str, g: dict) -> LegGeometry:
    """A ``LegGeometry`` from a result's (or a robot file's) leg object."""
    j = g["joints"]
    return LegGeometry(
        name=name, hip=np.asarray(g["hip"], float), ox=float(g["hfe_offset"][0]), oz=float(g["hfe_offset"][1]),
        d=float(g["abduction_offset"]), l1=float(g["thigh"]), l2=float(g["shank"]),
        knee=-1.0 if g["knee"] == "backward" else 1.0, radius=float(g["foot_radius"]),
        lower=np.array([float(j[n]["lower"]) for n in JOINTS]),
        upper=np.array([float(j[n]["upper"]) for n in JOINTS]),
        torque=np.array([float(j[n]["torque"]) for n in JOINTS]),
        speed=np.array([np.nan if j[n].get("speed") is None else float(j[n]["speed"]) for n in JOINTS]))


@dataclass(frozen=True)
class LegPose:
    """The inverse kinematics of feet (…): ``q`` (…, 3) rad, ``unreachable`` (…,) m beyond
    the workspace (0 inside), ``range_excess`` (…, 3) rad outside each joint's range,
    ``singular`` (…,) "" or "stretched knee", "folded knee", "foot on the abduction axis"."""

    q: np.ndarray
    unreachable: np.ndarray
    range_excess: np.ndarray
    singular: np.ndarray


def _into_range(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The turn of each angle nearest to its joint's range, and how far it lies outside (rad)."""
    best = q.copy()
    best_ex = np.maximum(np.maximum(lo - q, q - hi), 0.0)
    for k in (1, -1, 2, -2):
        cand = q + 2.0 * math.pi * k
        ex = np.maximum(np.maximum(lo - cand, cand - hi), 0.0)
        better = ex < best_ex - 1e-12
        best = np.where(better, cand, best)
        best_ex = np.where(better, ex, best_ex)
    return best, best_ex


def solve_leg(leg: LegGeometry, c) -> LegPose:
    """Joint angles for the foot's centre ``c`` (…, 3) relative to the hip, body frame, m."""
    c = np.asarray(c, float)
    x, y, z = c[..., 0], c[..., 1], c[..., 2]
    sd = leg.side * leg.d
    r2 = y * y + z * z
    lateral = np.maximum(leg.d - np.sqrt(r2), 0.0)
    w = -np.sqrt(np.maximum(r2 - leg.d * leg.d, 0.0))
    # (y, z) = Rx(q1) (sd, w): cos q1 (sd² + w²) = sd y + w z, sin q1 (sd² + w²) = sd z − w y
    q1 = np.arctan2(sd * z - w * y, sd * y + w * z)
    a, b = x - leg.ox, w - leg.oz
    rho = np.sqrt(a * a + b * b)
    l1, l2 = leg.l1, leg.l2
    far = np.maximum(rho - (l1 + l2), 0.0)
    near = np.maximum(abs(l1 - l2) - rho, 0.0)
    cos3 = np.clip((rho * rho - l1 * l1 - l2 * l2) / (2.0 * l1 * l2), -1.0, 1.0)
    q3 = leg.knee * np.arccos(cos3)
    A, B = l1 + l2 * np.cos(q3), l2 * np.sin(q3)
    # −a = A sin q2 + B cos q2, −b = A cos q2 − B sin q2
    q2 = np.arctan2(-A * a + B * b, -A * b - B * a)
    q, excess = _into_range(np.stack([q1, q2, q3], axis=-1), leg.lower, leg.upper)
    unreachable = lateral + far + near
    unreachable = np.where(unreachable > REACH_EPS, unreachable, 0.0)
    return LegPose(q=q, unreachable=unreachable, range_excess=excess, singular=singular_pose(leg, q))


def singular_pose(leg: LegGeometry, q) -> np.ndarray:
    """(…,) the near-singularity of each pose, "" when regular."""
    q = np.asarray(q, float)
    s3 = np.sin(q[..., 2])
    below = leg.oz - leg.l1 * np.cos(q[..., 1]) - leg.l2 * np.cos(q[..., 1] + q[..., 2])
    out = np.full(q.shape[:-1], "", dtype=object)
    out = np.where(np.abs(below) < AXIS_TOL * (leg.l1 + leg.l2), "foot on the abduction axis", out)
    knee = np.abs(s3) < STRETCH_TOL
    out = np.where(knee & (np.cos(q[..., 2]) > 0.0), "stretched knee", out)
    return np.where(knee & (np.cos(q[..., 2]) < 0.0), "folded knee", out)


def _rot_x(q1, v):
    """Rx(q1) v for angles (…,) and vectors (…, 3)."""
    c, s = np.cos(q1), np.sin(q1)
    return np.stack([v[..., 0], c * v[..., 1] - s * v[..., 2], s * v[..., 1] + c * v[..., 2]], axis=-1)


def joint_points(leg: LegGeometry, q) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(hfe point, knee, foot centre, hfe/kfe axis), each (…, 3), relative to the hip, body frame."""
    q = np.asarray(q, float)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    zero = np.zeros_like(q1)
    plane = lambda px, pz: _rot_x(q1, np.stack([px, leg.side * leg.d + zero, pz], axis=-1))  # noqa: E731
    hfe = plane(leg.ox + zero, leg.oz + zero)
    knee = plane(leg.ox - leg.l1 * np.sin(q2), leg.oz - leg.l1 * np.cos(q2))
    foot = plane(leg.ox - leg.l1 * np.sin(q2) - leg.l2 * np.sin(q2 + q3),
                 leg.oz - leg.l1 * np.cos(q2) - leg.l2 * np.cos(q2 + q3))
    axis = _rot_x(q1, np.stack([zero, zero + 1.0, zero], axis=-1))
    return hfe, knee, foot, axis


def leg_torques(leg: LegGeometry, q, push) -> np.ndarray:
    """(…, 3) joint torques, N·m, of the pose ``q`` (…, 3) when the foot pushes on the ground
    with ``push`` (…, 3) N in the body frame (``−Rᵀ f``): ``τ_j = a_j · ((c − o_j) × F)``."""
    push = np.asarray(push, float)
    hfe, knee, foot, axis = joint_points(leg, q)
    ex = np.zeros_like(foot)
    ex[..., 0] = 1.0
    t_haa = np.einsum("...i,...i->...", ex, np.cross(foot, push))
    t_hfe = np.einsum("...i,...i->...", axis, np.cross(foot - hfe, push))
    t_kfe = np.einsum("...i,...i->...", axis, np.cross(foot - knee, push))
    return np.stack([t_haa, t_hfe, t_kfe], axis=-1)


def _rotations(quat: np.ndarray) -> np.ndarray:
    """(K, 3, 3) body → world of unit quaternions (K, 4), scalar first (normalised here)."""
    q = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)


@dataclass
class Worst:
    """The largest value of one quantity of one leg's joint (or leg), with where it is."""

    value: float = 0.0
    knot: int = -1
    extra: float = 0.0  # the torque (N·m) of a torque ratio, the angle (rad) of a range excess


@dataclass
class LimitsReport:
    """The robot limits of a plan: per leg and joint the worst ``torque`` ratio |τ|/limit,
    ``range`` excess (rad), ``speed`` (rad/s); per leg the worst ``reach`` excess (m) and the
    knots of each near-singular kind."""

    robot: str
    tol: float
    t: np.ndarray
    legs: dict  # name → LegGeometry
    torque: dict = field(default_factory=dict)  # (leg, joint) → Worst (ratio)
    range: dict = field(default_factory=dict)  # (leg, joint) → Worst (rad)
    speed: dict = field(default_factory=dict)  # (leg, joint) → Worst (rad/s, at the step)
    reach: dict = field(default_factory=dict)  # leg → Worst (m)
    unreachable_knots: dict = field(default_factory=dict)  # leg → count
    singular: dict = field(default_factory=dict)  # leg → {kind: [knots]}
    q: np.ndarray | None = None  # (K, 4, 3) rad
    tau: np.ndarray | None = None  # (K, 4, 3) N·m, 0 in swing and at the last knot

    def _time(self, k: int) -> str:
        return f"t = {self.t[k]:.2f} s" if 0 <= k < len(self.t) else "–"

    @property
    def failures(self) -> list[str]:
        """What fails, in words, worst first within each kind."""
        out = [f"{leg} foot unreachable by {w.value * 1000:.1f} mm at {self._time(w.knot)}"
               for leg, w in self.reach.items() if w.value > self.tol]
        over = sorted(((w.value, leg, j, w) for (leg, j), w in self.torque.items() if w.value - 1.0 > self.tol),
                      key=lambda r: -r[0])
        out += [f"{leg} {j} torque {w.value:.2f}× its limit at {self._time(w.knot)}" for _, leg, j, w in over]
        rng = sorted(((w.value, leg, j, w) for (leg, j), w in self.range.items() if w.value > self.tol),
                     key=lambda r: -r[0])
        out += [f"{leg} {j} {math.degrees(w.value):.1f}° outside its range at {self._time(w.knot)}"
                for _, leg, j, w in rng]
        return out

    @property
    def passed(self) -> bool:
        return not self.failures

    def worst_torque(self) -> tuple[str, str, Worst]:
        (leg, j), w = max(self.torque.items(), key=lambda kv: kv[1].value)
        return leg, j, w

    def verdict(self) -> str:
        """``robot limits: PASS …`` or ``robot limits: FAIL …`` naming what exceeds."""
        if self.passed:
            leg, j, w = self.worst_torque()
            sing = sum(len(v) for kinds in self.singular.values() for v in kinds.values())
            tail = f"; {sing} near-singular leg poses" if sing else ""
            return (f"robot limits: PASS: every joint within its range and torque limit, every foot "
                    f"within reach (largest torque {w.value:.2f} of its limit, {leg} {j} at "
                    f"{self._time(w.knot)}{tail})")
        fails = self.failures
        more = f"; and {len(fails) - 3} more" if len(fails) > 3 else ""
        return f"robot limits: FAIL: {'; '.join(fails[:3])}{more}"

    def lines(self) -> list[str]:
        """The section ``check`` prints (the verdict line apart: ``verdict``)."""
        out = [f"robot limits of {self.robot}: joint angles by inverse kinematics of each foot, "
               "torques τ = Jᵀ(−Rᵀf) in stance",
               f"{'leg':<4}{'joint':<6}{'worst |τ| / limit':>21}  {'at':<11}{'range':>9}  {'top speed / limit':>20}"]
        for name in LEGS:
            leg = self.legs[name]
            for jn, j in enumerate(JOINTS):
                tw, rw, sw = self.torque[name, j], self.range[name, j], self.speed[name, j]
                torque = f"{abs(tw.extra):.1f}/{leg.torque[jn]:.1f} N·m = {tw.value:.2f}"
                flag = "  OVER" if tw.value - 1.0 > self.tol else ""
                at = self._time(tw.knot) if tw.knot >= 0 else "(no stance)"
                rng = f"{math.degrees(rw.value):.1f}° out" if rw.value > self.tol else "within"
                lim = leg.speed[jn]
                spd = f"{sw.value:.1f}/{lim:.1f} rad/s" if np.isfinite(lim) else f"{sw.value:.1f} rad/s, no limit"
                out.append(f"{name:<4}{j:<6}{torque:>21}  {at:<11}{rng:>9}  {spd:>20}{flag}")
        far = [(n, w) for n, w in self.reach.items() if w.value > self.tol]
        if far:
            for n, w in far:
                out.append(f"unreachable: {n} foot at {self.unreachable_knots[n]} knot(s), by up to "
                           f"{w.value * 1000:.1f} mm ({self._time(w.knot)})")
        else:
            out.append("reach: every foot within its leg's reach")
        rng = [f"{n} {j} {math.degrees(w.value):.1f}° outside [{math.degrees(self.legs[n].lower[JOINTS.index(j)]):.0f}°, "
               f"{math.degrees(self.legs[n].upper[JOINTS.index(j)]):.0f}°] at {self._time(w.knot)}"
               for (n, j), w in self.range.items() if w.value > self.tol]
        if rng:
            out.append("joint range excess: " + "; ".join(rng))
        sing = []
        for n in LEGS:
            for kind, knots in self.singular.get(n, {}).items():
                sing.append(f"{n} {kind} at {len(knots)} knot(s) (first {self._time(knots[0])})")
        out.append("near-singular: " + ("; ".join(sing) if sing else "none"))
        return out


def robot_limits(d: dict, tol: float = 1e-6) -> LimitsReport | None:
    """The robot limits of a validated result (``results.validate_result``), or None when
    its model has no legs (the seed robot)."""
    m = d["model"]
    if not isinstance(m.get("legs"), dict):
        return None
    a = d["arrays"]
    x, u, contact, t = a["x"], a["u"], a["contact"], a["t"]
    K = len(x)
    legs = {n: leg_geometry(n, m["legs"][n]) for n in LEGS}
    R = _rotations(x[:, 6:10])
    p = x[:, 0:3]
    rep = LimitsReport(robot=str(m.get("robot_name") or m.get("robot_id") or m.get("robot") or "the robot"),
                       tol=tol, t=t, legs=legs)
    q_all = np.zeros((K, 4, 3))
    tau_all = np.zeros((K, 4, 3))
    dt = np.diff(t)
    for i, name in enumerate(LEGS):
        leg = legs[name]
        foot = x[:, 13 + 3 * i:16 + 3 * i] + np.array([0.0, 0.0, leg.radius])
        c = np.einsum("kji,kj->ki", R, foot - p) - leg.hip
        pose = solve_leg(leg, c)
        q_all[:, i] = pose.q
        push = np.zeros((K, 3))
        push[:-1] = -np.einsum("kji,kj->ki", R[:-1], u[:, 3 * i:3 * i + 3])
        stance = np.zeros(K, bool)
        stance[:-1] = contact[:-1, i]
        tau = np.where(stance[:, None], leg_torques(leg, pose.q, push), 0.0)
        tau_all[:, i] = tau
        reached = pose.unreachable <= tol  # an unreachable foot's nearest pose is not judged
        stance &= reached
        ratio = np.abs(tau) / leg.torque
        range_excess = np.where(reached[:, None], pose.range_excess, 0.0)
        dq = np.diff(pose.q, axis=0)
        dq = (dq + math.pi) % (2.0 * math.pi) - math.pi
        speed = np.abs(dq) / dt[:, None] if K > 1 else np.zeros((0, 3))
        for jn, j in enumerate(JOINTS):
            if stance.any():
                k = int(np.argmax(np.where(stance, ratio[:, jn], -1.0)))
                rep.torque[name, j] = Worst(float(ratio[k, jn]), k, float(tau[k, jn]))
            else:
                rep.torque[name, j] = Worst()
            k = int(np.argmax(range_excess[:, jn]))
            rep.range[name, j] = Worst(float(range_excess[k, jn]), k, float(pose.q[k, jn]))
            k = int(np.argmax(speed[:, jn])) if len(speed) else 0
            rep.speed[name, j] = Worst(float(speed[k, jn]) if len(speed) else 0.0, k)
        k = int(np.argmax(pose.unreachable))
        rep.reach[name] = Worst(float(pose.unreachable[k]), k)
        rep.unreachable_knots[name] = int(np.count_nonzero(pose.unreachable > tol))
        kinds: dict = {}
        for kk, kind in enumerate(pose.singular):
            if kind:
                kinds.setdefault(kind, []).append(kk)
        rep.singular[name] = kinds
    rep.q, rep.tau = q_all, tau_all
    return rep
