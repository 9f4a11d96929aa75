"""Warm starts: a previous plan, and its multipliers, mapped onto a new problem's knots.

A plan is mapped in normalised time ``s = t / t_f``, so the start stays at the start and
the goal at the end when the total time changes:

* p, v and ω are interpolated linearly (v and ω scaled by ``t_f,old / t_f,new``); forces
  are held through each interval, as the Euler step does: a new interval takes the
  force of the old interval its start falls in;
* the quaternion by slerp between neighbouring knots;
* each foot in contact on the new grid sits on the ground and is held still through
  each contact run at its planted knot's value (``schedule.contacts``, the rule the
  initial guess uses), swing feet stay above the ground;
* swing legs get zero force; where the legs in contact changed, the old net force is
  shared over the legs now down (the momentum step still holds); where there was none
  (a flight before), each leg down gets its share of the weight.

Where a new knot time equals an old one and the contacts are the same, the mapping is
the identity (bit for bit), so a re-solve of an unchanged problem starts at its optimum.

Multipliers come along only when the new problem has the same rows (the same knot
times, contacts and transcription) and the plan's forces lie inside its friction
pyramids (``prepare``): elsewhere IPOPT did better starting its multipliers afresh
from the mapped plan.  On request they are mapped row by row: every constraint row
has a key (its group, a local index inside the knot such as the leg and axis) and
a time; for each key the old values are interpolated onto the new rows with that key
(rows with a key the old problem did not have get 0).  Bound multipliers are mapped
like the plan (linearly), and set to 0 where the new problem has no bound.  Numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import srbd
from ..schedule.contacts import hold_planted
from ..srbd import FEET0, NU, NX, N_LEGS, Q0, V0, W0

#: normalised times that agree to this count as the same knot
SAME_TIME = 1e-12


@dataclass
class WarmStart:
    """A starting point for a solve.  ``x`` (K, 25), ``u`` (K−1, 12); optional
    multipliers: ``lam`` (m,) constraint multipliers, ``z_l``, ``z_u`` (n,) bound
    multipliers (IPOPT's sign convention: both ≥ 0)."""

    x: np.ndarray
    u: np.ndarray
    lam: np.ndarray | None = None
    z_l: np.ndarray | None = None
    z_u: np.ndarray | None = None
    mid: np.ndarray | None = None  # (K−1, 7) midpoints of the accurate transcription, if it has them

    @property
    def z(self) -> np.ndarray:
        parts = [self.x.ravel(), self.u.ravel()] + ([] if self.mid is None else [self.mid.ravel()])
        return np.concatenate(parts)

    @property
    def has_multipliers(self) -> bool:
        return self.lam is not None and self.z_l is not None and self.z_u is not None


def _normalised(t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    return (t - t[0]) / (t[-1] - t[0])


def _locate(s_old: np.ndarray, s_new: np.ndarray):
    """Interval index j (N,) and fraction (N,) of each new time in the old grid, and
    the old index of new times that coincide with an old one (−1 where none)."""
    j = np.clip(np.searchsorted(s_old, s_new, side="right") - 1, 0, len(s_old) - 2)
    frac = np.clip((s_new - s_old[j]) / (s_old[j + 1] - s_old[j]), 0.0, 1.0)
    nearest = np.clip(np.searchsorted(s_old, s_new), 0, len(s_old) - 1)
    left = np.clip(nearest - 1, 0, len(s_old) - 1)
    pick = np.where(np.abs(s_old[left] - s_new) < np.abs(s_old[nearest] - s_new), left, nearest)
    hit = np.where(np.abs(s_old[pick] - s_new) <= SAME_TIME, pick, -1)
    return j, frac, hit


def interpolate(s_old: np.ndarray, values: np.ndarray, s_new: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``values`` (N_old, ...) from times ``s_old`` onto ``s_new``;
    exact old values where the times coincide."""
    values = np.asarray(values, dtype=float)
    if len(s_old) == 1:
        return np.repeat(values, len(s_new), axis=0)
    j, frac, hit = _locate(s_old, s_new)
    f = frac.reshape((-1,) + (1,) * (values.ndim - 1))
    out = (1.0 - f) * values[j] + f * values[j + 1]
    out[hit >= 0] = values[hit[hit >= 0]]
    return out


def slerp_pairs(a: np.ndarray, b: np.ndarray, frac: np.ndarray) -> np.ndarray:
    """Slerp from each unit quaternion ``a[n]`` to ``b[n]`` (N, 4) at fractions (N,)."""
    a = np.asarray(a, dtype=float)
    b = np.where((np.einsum("ni,ni->n", a, b) < 0.0)[:, None], -b, b)
    phi = srbd.quat_log(srbd.quat_mul(srbd.quat_conj(a), b))
    return srbd.quat_mul(a, srbd.quat_exp(frac[:, None] * phi))


def interpolate_quaternions(s_old: np.ndarray, q: np.ndarray, s_new: np.ndarray) -> np.ndarray:
    """Unit quaternions (N_old, 4) at ``s_old`` onto ``s_new`` by slerp of neighbours."""
    j, frac, hit = _locate(s_old, s_new)
    out = slerp_pairs(q[j], q[j + 1], frac)
    out[hit >= 0] = q[hit[hit >= 0]]
    return out


def map_plan(t_old, x_old, u_old, t_new, contact_new, weight: float,
             contact_old=None) -> tuple[np.ndarray, np.ndarray]:
    """A plan ``x_old`` (K_o, 25), ``u_old`` (K_o−1, 12) at knot times ``t_old`` (K_o,)
    onto the knots ``t_new`` (K,) with contacts ``contact_new`` (K, 4): returns
    ``x`` (K, 25), ``u`` (K−1, 12).  ``weight`` is m g (N)."""
    x_old = np.asarray(x_old, dtype=float)
    u_old = np.asarray(u_old, dtype=float)
    contact_new = np.asarray(contact_new, dtype=bool)
    t_old = np.asarray(t_old, dtype=float)
    t_new = np.asarray(t_new, dtype=float)
    s_old, s_new = _normalised(t_old), _normalised(t_new)
    K = len(t_new)
    scale = (t_old[-1] - t_old[0]) / (t_new[-1] - t_new[0])
    x = interpolate(s_old, x_old, s_new)
    if scale != 1.0:
        x[:, V0:V0 + 3] *= scale
        x[:, W0:W0 + 3] *= scale
    x[:, Q0:Q0 + 4] = interpolate_quaternions(s_old, x_old[:, Q0:Q0 + 4], s_new)
    feet = x[:, FEET0:].reshape(K, N_LEGS, 3)
    hold_planted(feet, contact_new)
    feet[:, :, 2] = np.where(contact_new, 0.0, np.maximum(feet[:, :, 2], 0.0))
    # forces are held through each interval (explicit Euler): each new interval takes the
    # force of the old interval its start falls in
    j = np.clip(np.searchsorted(s_old[:-1], s_new[:-1] + SAME_TIME, side="right") - 1, 0, len(u_old) - 1)
    u = u_old[j].copy()
    f = u.reshape(K - 1, N_LEGS, 3)
    c = contact_new[:-1]
    total = f.sum(axis=1)  # (K−1, 3): the old plan's net force, kept where a leg changes
    n_c = np.maximum(c.sum(axis=1), 1)
    weak = c & (f[:, :, 2] < 1e-3 * weight)
    changed = (weak | (~c & np.any(f != 0.0, axis=2))).any(axis=1) & c.any(axis=1)
    f[~c] = 0.0
    share = total[changed] / n_c[changed, None]  # the same net force over the legs now down
    f[changed] = np.where(c[changed][:, :, None], share[:, None, :], 0.0)
    weak = c & (f[:, :, 2] < 1e-3 * weight)  # no net force to share (a flight before)
    f[:, :, 2] = np.where(weak, weight / n_c[:, None], f[:, :, 2])
    if contact_old is not None and scale == 1.0:  # the identity on what did not change
        contact_old = np.asarray(contact_old, dtype=bool)
        _, _, hit = _locate(s_old, s_new)
        on = hit >= 0
        x[on, :FEET0] = x_old[hit[on], :FEET0]
        if len(t_old) == K and np.allclose(s_old, s_new, rtol=0.0, atol=SAME_TIME):
            for i in range(N_LEGS):
                if np.array_equal(contact_old[:, i], contact_new[:, i]):
                    x[:, FEET0 + 3 * i:FEET0 + 3 * i + 3] = x_old[:, FEET0 + 3 * i:FEET0 + 3 * i + 3]
            keep = np.all(contact_old[:-1] == contact_new[:-1], axis=1)  # intervals with the same legs down
            u[keep] = u_old[keep]
    return x, u.reshape(K - 1, NU)


def map_rows(keys_old: np.ndarray, s_old: np.ndarray, values_old: np.ndarray,
             keys_new: np.ndarray, s_new: np.ndarray) -> np.ndarray:
    """Values of rows (``keys`` (N,) int, times ``s`` (N,) normalised) onto new rows:
    per key, linear interpolation in time over the old rows with that key (held
    constant beyond them), 0 for a key the old rows do not have."""
    keys_old = np.asarray(keys_old)
    keys_new = np.asarray(keys_new)
    values_old = np.asarray(values_old, dtype=float)
    out = np.zeros(len(keys_new))
    for key in np.unique(keys_new):
        new = np.nonzero(keys_new == key)[0]
        old = np.nonzero(keys_old == key)[0]
        if len(old) == 0:
            continue
        order = np.argsort(s_old[old], kind="stable")
        so, vo = s_old[old][order], values_old[old][order]
        out[new] = np.interp(s_new[new], so, vo)
        # exact values where the times coincide (np.interp is exact at its nodes, but
        # keep it explicit for repeated times)
        pos = np.clip(np.searchsorted(so, s_new[new]), 0, len(so) - 1)
        exact = np.abs(so[pos] - s_new[new]) <= SAME_TIME
        out[new[exact]] = vo[pos[exact]]
    return out


def map_bound_multipliers(t_old, z_old: np.ndarray, t_new, bound: np.ndarray, inf: float = 1e19) -> np.ndarray:
    """Bound multipliers (n_old,) = [(K_o, 25) per knot, (K_o−1, 12) per interval] onto the
    new knots, 0 where the new problem's bound ``bound`` (n,) is infinite (|b| ≥ inf)."""
    t_old, t_new = np.asarray(t_old, float), np.asarray(t_new, float)
    ko, k = len(t_old), len(t_new)
    s_old, s_new = _normalised(t_old), _normalised(t_new)
    zx = np.asarray(z_old[:NX * ko], float).reshape(ko, NX)
    zu = np.asarray(z_old[NX * ko:], float).reshape(ko - 1, NU)
    out = np.concatenate([interpolate(s_old, zx, s_new).ravel(),
                          interpolate(s_old[:-1], zu, s_new[:-1]).ravel() if ko > 2
                          else np.repeat(zu, k - 1, axis=0).ravel()])
    out[np.abs(np.asarray(bound, float)) >= inf] = 0.0
    return np.maximum(out, 0.0)


# --------------------------------------------------------------------------------------
# From a previous solve or result file onto a problem.


def _source(previous) -> dict:
    """t, x, u, contact, the multipliers (or None) and the rows' keys (or None) of a
    ``SolveResult`` or a result file's dict."""
    if isinstance(previous, dict):
        from ..files.results import validate_result
        d = previous if "arrays" in previous else validate_result(previous)
        a = d["arrays"]
        mult = d.get("multipliers_arrays")
        return {"t": a["t"], "x": a["x"], "u": a["u"], "contact": a["contact"], "multipliers": mult,
                "row_keys": None, "scenario": d["scenario_obj"], "mid": a.get("mid"),
                "transcription": d.get("transcription", "euler")}
    mult = getattr(previous, "multipliers", None)
    return {"t": np.asarray(previous.t, float), "x": np.asarray(previous.x, float),
            "u": np.asarray(previous.u, float), "contact": np.asarray(previous.contact, bool),
            "multipliers": mult, "row_keys": mult.get("row_keys") if mult else None, "scenario": None,
            "mid": getattr(previous, "mid", None), "transcription": getattr(previous, "transcription", "euler")}


def _old_row_keys(src: dict) -> dict:
    if src["row_keys"] is not None:
        return src["row_keys"]
    from .problem import QuadrupedNLP, SolveOptions
    names = src["multipliers"]["constraints"].keys()
    old = QuadrupedNLP(src["scenario"], SolveOptions(unit_quaternion_constraint="unit_quaternion" in names,
                                                     transcription=src["transcription"]))
    return old.row_keys()


#: a mapped plan that violates the new problem by more than this gets its idle contact
#: forces lifted (``lift_weak_forces``); one that still fits is left as it is
LIFT_ABOVE = 1e-6
#: the lift, as a fraction of each leg's share of the weight
LIFT_FRACTION = 0.1


def lift_weak_forces(u: np.ndarray, contact: np.ndarray, weight: float) -> None:
    """In place on ``u`` (K−1, 12): a leg in contact that pushes with less than 1e-3 m g
    gets ``LIFT_FRACTION`` of its share of the weight.  Such a force sits on its bound
    f_z ≥ 0, where IPOPT's warm start can release it only slowly; after an edit it is
    better started inside (docs/decisions/warm-start-multipliers.md)."""
    f = u.reshape(len(u), N_LEGS, 3)
    c = np.asarray(contact, bool)[:-1]
    n_c = np.maximum(c.sum(axis=1), 1)
    weak = c & (f[:, :, 2] < 1e-3 * weight)
    f[:, :, 2] = np.where(weak, LIFT_FRACTION * weight / n_c[:, None], f[:, :, 2])


def friction_violation(nlp, z) -> float:
    """How far (N) the forces of ``z`` (clipped into the variable bounds) are outside
    ``nlp``'s friction pyramids: the largest violation of its friction rows."""
    return nlp.violations(np.clip(z, nlp.lb, nlp.ub)).get("friction", 0.0)


def prepare(previous, nlp, map_multipliers: bool = False) -> WarmStart:
    """The warm start of ``nlp`` (a ``QuadrupedNLP``) from ``previous``: a ``WarmStart``
    already on its knots, a ``SolveResult`` or a result file's dict.  The plan is mapped
    by ``map_plan``.  When the mapped plan does not fit the new problem (an edit), idle
    contact forces are lifted off their bound (``lift_weak_forces``).

    The multipliers, when ``previous`` has them, come along only where the new problem
    has the same rows (the same knot times, the same legs in contact and the same
    transcription: an edit of the poses, the robot or the weights) and the plan's
    forces lie inside its friction pyramids (``friction_violation`` ≤ ``LIFT_ABOVE``).
    Elsewhere the start is the plan alone, and IPOPT starts its multipliers and barrier
    afresh.  Where rows appeared, went or moved in time (a grid edit, another dt or
    total time, the other transcription's dynamics rows), and where the old optimum's
    forces leave the new friction pyramids (a lower μ, which IPOPT's warm start with
    its barrier at 1e-9 was slow to bring them back into), the mapped multipliers cost
    iterations.  Feet outside smaller kinematic boxes are another matter: there the
    multipliers helped, and they are kept (docs/decisions/warm-start-multipliers.md).
    ``map_multipliers=True`` maps them all the same (``map_rows`` per group by name,
    ``map_bound_multipliers``), for those comparisons."""
    if isinstance(previous, WarmStart):
        if previous.x.shape != (nlp.K, NX) or previous.u.shape != (nlp.K - 1, NU):
            raise ValueError(f"warm start: expected a plan of {nlp.K} knots, got {len(previous.x)}")
        if nlp.lay.n_mid and previous.mid is None:
            from .accurate import mid_guess
            previous.mid = mid_guess(previous.x)
        return previous
    src = _source(previous)
    t_new = nlp.scenario.timing.times
    x, u = map_plan(src["t"], src["x"], src["u"], t_new, nlp.contact, nlp.model.weight,
                    contact_old=src["contact"])
    terrain = getattr(nlp, "terrain", None)
    if terrain is not None and not terrain.is_flat:  # the feet onto the new terrain (terrain_groups)
        from .terrain_groups import place_feet
        lift = np.where(nlp.contact, 0.0, x[:, FEET0:].reshape(nlp.K, N_LEGS, 3)[..., 2])
        place_feet(terrain, x, nlp.contact, nlp.model.swing_clearance, lift)
    z = np.concatenate([x.ravel(), u.ravel()])
    if nlp.lay.n_mid:
        from .accurate import mid_guess
        z = np.concatenate([z, mid_guess(x).ravel()])
    if max(nlp.violations(np.clip(z, nlp.lb, nlp.ub)).values()) > LIFT_ABOVE:
        lift_weak_forces(u, nlp.contact, nlp.model.weight)
    same = (len(src["t"]) == nlp.K and np.allclose(_normalised(src["t"]), _normalised(t_new), atol=SAME_TIME)
            and np.array_equal(src["contact"], nlp.contact) and src["transcription"] == nlp.options.transcription)
    n_mid = nlp.lay.n_mid
    mid = None
    if n_mid:  # the accurate transcription's midpoints: the old ones if they fit, else from the states
        from .accurate import mid_guess
        old_mid = src["mid"]
        mid = (np.asarray(old_mid, float).copy() if old_mid is not None and len(src["t"]) == nlp.K
               and np.shape(old_mid) == (nlp.K - 1, n_mid) else mid_guess(x))
    start = WarmStart(x, u, mid=mid)
    mult = src["multipliers"]
    if not mult:
        return start
    if not map_multipliers and not (same and friction_violation(nlp, start.z) <= LIFT_ABOVE):
        return start
    lam = np.zeros(nlp.m)
    old_keys = None if same else _old_row_keys(src)
    new_keys = nlp.row_keys()
    for off, g in zip(nlp.offsets, nlp.groups):
        old = mult["constraints"].get(g.name)
        if old is None:
            continue
        old = np.asarray(old, float)
        if same and len(old) == g.n:
            lam[off:off + g.n] = old
        elif (old_keys is not None and g.name in old_keys and g.name in new_keys and len(old)
              and len(old_keys[g.name][0]) == len(old)):  # (the same rows as in that problem)
            (ko, keyo), (kn, keyn) = old_keys[g.name], new_keys[g.name]
            lam[off:off + g.n] = map_rows(keyo, ko / (len(src["t"]) - 1), old, keyn, kn / (nlp.K - 1))
    lower, upper = np.asarray(mult["lower"], float), np.asarray(mult["upper"], float)
    if same and len(lower) == nlp.n:
        z_l, z_u = lower.copy(), upper.copy()
    else:  # states and forces mapped; midpoint variables (if any) start without
        n_xu_old = NX * len(src["t"]) + NU * (len(src["t"]) - 1)
        pad = np.zeros(nlp.n - nlp.lay.n_xu)
        z_l = np.concatenate([map_bound_multipliers(src["t"], lower[:n_xu_old], t_new, nlp.lb[:nlp.lay.n_xu]), pad])
        z_u = np.concatenate([map_bound_multipliers(src["t"], upper[:n_xu_old], t_new, nlp.ub[:nlp.lay.n_xu]), pad])
    start.lam, start.z_l, start.z_u = lam, z_l, z_u
    return start
