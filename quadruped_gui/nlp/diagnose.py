"""Where and why a solve did not converge: the largest violation's place, and hints.

``locate_failure(nlp, z)`` finds the constraint group (or the variable bounds) with the
largest unscaled violation and, inside it, the row: the time (s), the leg if the row
belongs to one, and the size with its unit.  ``hints(nlp, failure)`` adds a sentence
where a simple bound explains the failure: the distance the feet boxes let the body
travel against the distance asked, a flight (no foot on the ground) around the
failing time, or a start or end at rest on one or two feet beside the CoM.
"""

from __future__ import annotations

import numpy as np

from ..schedule.contacts import runs
from ..srbd import FEET0, LEGS, NU, NX, Q0, V0, W0


def _bound_location(nlp, j: int) -> tuple[str, int, int | None, str]:
    lay = nlp.lay
    if j < lay.n_x:
        k, off = divmod(j, NX)
        if off >= FEET0:
            return "bounds", k, (off - FEET0) // 3, "m"
        unit = "m" if off < V0 else "m/s" if off < Q0 else "" if off < W0 else "rad/s"
        return "bounds", k, None, unit
    if j < lay.n_xu:
        k, off = divmod(j - lay.n_x, NU)
        return "bounds", k, off // 3, "N"
    return "bounds", (j - lay.n_xu) // max(lay.n_mid, 1), None, ""


def locate_failure(nlp, z: np.ndarray) -> dict:
    """The largest violation of ``z``: ``{"group", "t" (s), "knot", "leg" (name or None),
    "value", "unit"}`` (``hint`` is added by ``hints``)."""
    best = ("bounds", -1, 0.0)
    for off, g, a in zip(nlp.offsets, nlp.groups, nlp._args(z)):
        c = g.values(*a)
        viol = np.maximum(nlp.cl[off:off + g.n] - c, c - nlp.cu[off:off + g.n])
        if viol.size and viol.max() > best[2]:
            best = (g.name, int(np.argmax(viol)), float(viol.max()))
    vb = np.maximum(nlp.lb - z, z - nlp.ub)
    if vb.max() > best[2]:
        best = ("bounds", int(np.argmax(vb)), float(vb.max()))
    name, row, value = best
    if row < 0:
        return {"group": None, "t": None, "knot": None, "leg": None, "value": 0.0, "unit": "", "hint": ""}
    if name == "bounds":
        _, k, leg, unit = _bound_location(nlp, row)
    else:
        g = next(g for g in nlp.groups if g.name == name)
        k, leg, unit = g.locate(row)
    return {"group": name, "t": float(k * nlp.dt), "knot": int(k), "leg": None if leg is None else LEGS[leg],
            "value": value, "unit": unit, "hint": _terrain_words(nlp, z, name, k, leg)}


#: the groups of a foot's terrain rows (nlp/terrain_groups.py) and what their violation means
_TERRAIN_ROWS = {"stance_gap": "would stand in", "stance_slope": "would stand on too steep ground on",
                 "stance_edge": "would stand on a step edge of",
                 "terrain_contact": "is off the surface of", "swing_clearance": "cuts into"}


def _terrain_words(nlp, z, group: str, k: int, leg) -> str:
    """``LF at t = 1.20 s would stand in terrain.features[0] (gap)`` when the largest
    violation is a foot's terrain row, else ""."""
    terrain = getattr(nlp, "terrain", None)
    if group not in _TERRAIN_ROWS or leg is None or terrain is None or terrain.is_flat:
        return ""
    from ..schedule.reach import feature_name, feature_under
    xs, _ = nlp.lay.split(z)
    x, y = xs[k, FEET0 + 3 * leg], xs[k, FEET0 + 3 * leg + 1]
    j = feature_under(terrain, float(x), float(y))
    where = feature_name(terrain, j) if j is not None else "the ground"
    return f"{LEGS[leg]} at t = {k * nlp.dt:.2f} s {_TERRAIN_ROWS[group]} {where}"


def _planted_phases(contact: np.ndarray) -> int | None:
    """Fewest windows of knots covering the motion with some foot planted throughout each
    (None when some knot has no foot on the ground)."""
    if not contact.any(axis=1).all():
        return None
    count, common = 1, contact[0].copy()
    for row in contact[1:]:
        common &= row
        if not common.any():
            count += 1
            common = row.copy()
    return count


def _flights(contact: np.ndarray) -> list[tuple[int, int]]:
    """Runs of steps (k0, k1) with no foot on the ground at knots k0 … k1 − 1."""
    return [(a, b + 1) for a, b in runs(~contact[:-1].any(axis=1))]


def _segment_distance(c: np.ndarray, pts: np.ndarray) -> float:
    """Horizontal distance (m) from the point ``c`` (2,) to the segment (or point) ``pts`` (1 or 2, 2)."""
    a, b = pts[0], pts[-1]
    ab = b - a
    s = 0.0 if not ab.any() else float(np.clip((c - a) @ ab / (ab @ ab), 0.0, 1.0))
    return float(np.linalg.norm(c - a - s * ab))


def _side_stances(nlp) -> list[str]:
    """At the start and at the end (where the body is at rest), the phrases for a support of
    one or two feet at the nominal stance whose line passes a distance ``d`` (m) beside the
    CoM for ``T`` (s): as an inverted pendulum of the stance height ``h`` the CoM drifts
    ``d cosh(T / sqrt(h/g))`` off those feet, named when that exceeds 2.5 h (measured: the
    bounds that start on the hind feet, 1.2–1.9 m, have no accurate plan; pace, 0.84 m,
    and trot_run's end, 0.75 m, solve)."""
    contact, model, dt, sc = nlp.contact, nlp.model, nlp.dt, nlp.scenario
    t_tip = float(np.sqrt(model.stand_height / model.gravity))
    out = []
    for where, k, pos, quat, order in (("starts", 0, sc.initial.position, nlp.q_start, contact),
                                       ("ends", len(contact) - 1, sc.final.position, nlp.q_goal, contact[::-1])):
        on = contact[k]
        if not 1 <= on.sum() <= 2:
            continue
        run = int(np.argmax(~(order == on).all(axis=1))) or len(order)  # knots with this support
        feet = model.stance(pos, quat)[on][:, :2]
        d = _segment_distance(np.asarray(pos, float)[:2], feet)
        drift = d * float(np.cosh(run * dt / t_tip))
        if drift > 2.5 * model.stand_height:
            names = "/".join(LEGS[i] for i in np.flatnonzero(on))
            out.append(f"the motion {where} at rest on {names} alone for {run * dt:.2f} s with the CoM "
                       f"{d:.2f} m from the line of those feet: gravity tips the body about them (left alone "
                       f"it would drift {drift:.1f} m off them in that time); let it "
                       f"{'start' if where == 'starts' else 'end'} on feet around the CoM (e.g. an 'all C' "
                       f"cycle) or on a shorter phase")
    return out


def hints(nlp, failure: dict) -> str:
    """A sentence (or "") on a simple bound that explains the failure."""
    sc, model, dt = nlp.scenario, nlp.model, nlp.dt
    contact = nlp.contact
    out = [failure["hint"]] if failure.get("hint") else []  # (a terrain row's words, locate_failure)
    dist = float(np.linalg.norm(np.subtract(sc.final.position[:2], sc.initial.position[:2])))
    n_cycles = sc.timing.n_cycles
    phases = _planted_phases(contact)
    if phases is not None and dist > 0.0:
        ext = model.foot_upper[:, :2] - model.foot_lower[:, :2]
        per_phase = float(np.linalg.norm(ext, axis=1).min())
        allowed = phases * per_phase
        if dist > allowed:
            out.append(f"the feet boxes let the body travel at most about {per_phase:.2f} m while a foot stays "
                       f"planted, about {allowed:.1f} m over the gait's {phases} planted phases "
                       f"({allowed / n_cycles:.2f} m per cycle), but the goal is {dist:.1f} m away "
                       f"({dist / n_cycles:.2f} m per cycle): lengthen the motion, add cycles or shorten the distance")
    k = failure.get("knot")
    for k0, k1 in _flights(contact):
        if k is not None and k0 - 1 <= k <= k1:
            t_air = (k1 - k0) * dt
            out.append(f"the largest violation falls in a flight of {t_air:.2f} s (no foot on the ground from "
                       f"t = {k0 * dt:.2f} s): in the air the body only follows its take-off momentum, so it must "
                       f"leave the ground at {model.gravity * t_air / 2:.2f} m/s upwards; a shorter flight is easier")
            break
    out.extend(_side_stances(nlp))
    return "; ".join(out)
