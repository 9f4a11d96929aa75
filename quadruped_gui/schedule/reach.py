"""Checks before solving that the legs can reach the ground at the start and the goal.

The start and goal feet are fixed by the problem at the nominal stance of each pose, put
on the ground (``Model.stance``), and every foot must lie in its kinematic box
(``Model.foot_lower`` … ``foot_upper``, body frame, relative to the CoM) at every knot.
So at the start and the goal, foot i sits at ``rel_i = n_i − (h + (R n_i)_z) Rᵀ e_z``
in the body frame (``n_i`` its nominal position, ``h`` the CoM height, ``R`` the pose's
rotation).  For a given tilt ``rel_i`` is linear in ``h``: the boxes allow an interval of
CoM heights, empty when the tilt itself is beyond reach.  This is exactly the fixed
feet's kinematic constraint, so a pose refused here can never be solved, and no
solvable pose is refused.  numpy only.
"""

from __future__ import annotations

import numpy as np

from ..srbd import LEGS, Model, quat_to_rot

_SLACK = 1e-9  # m: a pose on the boundary of reach is accepted


def feature_name(terrain, i: int) -> str:
    return f"terrain.features[{i}] ({terrain.features[i].kind})"


def feature_under(terrain, x: float, y: float) -> int | None:
    """The index of the feature under a point: its gap, else the last feature whose
    footprint (widened by the edge smoothing) holds it; None on bare ground."""
    gap = int(terrain.gaps_at(x, y))
    if gap >= 0:
        return gap
    e = terrain.edge_smoothing
    for i in reversed(range(len(terrain.features))):
        f = terrain.features[i]
        u, v = f.local(x, y)
        lo, hi = f.u_extent
        if lo - e <= u <= hi + e and abs(v) <= f.half_width + e:
            return i
    return None


def stance_on(model: Model, terrain, position, quat) -> np.ndarray:
    """(4, 3) world feet of the nominal stance of a pose put on the terrain: each nominal
    foot straight down (or up) onto the surface (z = 0 on flat ground, as ``Model.stance``)."""
    feet = model.stance(position, quat)
    if terrain is not None and not terrain.is_flat:
        feet[:, 2] = terrain.height(feet[:, 0], feet[:, 1])
    return feet


def height_range(model: Model, quat, ground=None) -> tuple[float, float] | None:
    """CoM heights (m) ``(lo, hi)`` at which, with body orientation ``quat`` (4,), every
    nominal foot put on the ground lies in its box; None when no height works.
    ``ground`` (4,) m: the height of the ground under each foot (default 0)."""
    r = quat_to_rot(np.asarray(quat, float))
    ez_body = r[2]  # Rᵀ e_z (3,)
    n = model.nominal_feet
    offset = (n @ r.T)[:, 2]  # (R n_i)_z (4,)
    lo, hi = -np.inf, np.inf
    ground = np.zeros(len(n)) if ground is None else np.asarray(ground, float)
    for i in range(len(n)):
        lo, hi = lo - ground[i], hi - ground[i]  # this foot's interval, of the height above its ground
        for j in range(3):
            # rel_ij = n_ij − (h + offset_i) ez_j  within [lower_ij, upper_ij]
            a, b = -ez_body[j], n[i, j] - offset[i] * ez_body[j]
            lower, upper = model.foot_lower[i, j] - _SLACK, model.foot_upper[i, j] + _SLACK
            if abs(a) < 1e-12:
                if not lower <= b <= upper:
                    return None
                continue
            h1, h2 = (lower - b) / a, (upper - b) / a
            lo, hi = max(lo, min(h1, h2)), min(hi, max(h1, h2))
        lo, hi = lo + ground[i], hi + ground[i]
    return (lo, hi) if lo <= hi else None


def _tilt_words(euler) -> str:
    _, y, x = euler
    return f"a tilt of {y:g}° about y and {x:g}° about x"


def terrain_problems(model: Model, terrain, key: str, position, quat) -> list[tuple[str, str]]:
    """The nominal feet of a pose in a gap or on ground steeper than the model's limit,
    each naming the foot and the feature."""
    if terrain is None or terrain.is_flat:
        return []
    feet = model.stance(position, quat)
    x, y = feet[:, 0], feet[:, 1]
    gaps = terrain.gaps_at(x, y)
    slope = terrain.slope_deg(x, y)
    out = []
    for i in range(len(feet)):
        if gaps[i] >= 0:
            out.append((f"{key}.position", f"{key}.position: the {LEGS[i]} foot of the nominal stance would stand in "
                        f"{feature_name(terrain, int(gaps[i]))} at ({x[i]:.2f}, {y[i]:.2f}) m; move the pose"))
        elif slope[i] > model.max_stance_slope_deg:
            j = feature_under(terrain, x[i], y[i])
            where = f" on {feature_name(terrain, j)}" if j is not None else ""
            out.append((f"{key}.position", f"{key}.position: the {LEGS[i]} foot of the nominal stance would stand"
                        f"{where} at ({x[i]:.2f}, {y[i]:.2f}) m on ground sloping {slope[i]:.0f}°, steeper than "
                        f"the limit of {model.max_stance_slope_deg:g}° (model.max_stance_slope_deg); move the pose"))
    return out


def pose_problems(model: Model, key: str, position, euler_zyx_deg, quat, terrain=None) -> list[tuple[str, str]]:
    """Reach problems of one pose (``key`` "initial" or "final"): a list of (file key, message)."""
    problems = terrain_problems(model, terrain, key, position, quat)
    if problems:
        return problems
    h = float(position[2])
    ground = None
    if terrain is not None and not terrain.is_flat:
        ground = stance_on(model, terrain, position, quat)[:, 2]
    rng = height_range(model, quat, ground)
    legs = f"with leg height {model.leg_height:g} m"
    tilted = abs(euler_zyx_deg[1]) > 1e-9 or abs(euler_zyx_deg[2]) > 1e-9
    if rng is None or rng[1] <= (0.0 if ground is None else float(np.min(ground))):  # none above the ground works
        return [(f"{key}.euler_zyx_deg",
                 f"{key}.euler_zyx_deg: {_tilt_words(euler_zyx_deg)} is out of the legs' reach: {legs}, at no "
                 f"CoM height can every foot reach the ground inside its kinematic box")]
    lo, hi = rng
    if lo - 1e-9 <= h <= hi + 1e-9:
        return []
    at = f" at {_tilt_words(euler_zyx_deg)}" if tilted else ""
    if ground is not None:
        under = float(np.mean(ground))
        return [(f"{key}.position",
                 f"{key}.position: CoM height {h:g} m is {h - under:.2f} m above the terrain under the feet "
                 f"(at {under:.2f} m): {legs} the feet reach it{at} only for CoM heights {lo:.2f}–{hi:.2f} m")]
    return [(f"{key}.position",
             f"{key}.position: CoM height {h:g} m is out of the legs' reach: {legs} the feet reach the "
             f"ground{at} only for CoM heights {max(lo, 0.0):.2f}–{hi:.2f} m")]


def reach_problems(scenario) -> list[tuple[str, str]]:
    """Every reach problem of a scenario's start and goal, as (file key, message) pairs;
    empty when both poses can stand.  For the window: the key names the field."""
    out = []
    for key, pose in (("initial", scenario.initial), ("final", scenario.final)):
        out += pose_problems(scenario.model, key, pose.position, pose.euler_zyx_deg, pose.quat,
                             getattr(scenario, "terrain", None))
    return out


def feet_outside(model: Model, position, quat) -> list[str]:
    """Legs (names) whose nominal foot on the ground lies outside its box for a pose."""
    r = quat_to_rot(np.asarray(quat, float))
    feet = model.stance(position, quat)
    rel = (feet - np.asarray(position, float)) @ r
    bad = np.any((rel < model.foot_lower - _SLACK) | (rel > model.foot_upper + _SLACK), axis=1)
    return [LEGS[i] for i in np.nonzero(bad)[0]]


def refuse_unreachable_poses(scenario) -> None:
    """Refuse, before any solve, a start or goal the legs cannot stand in (``InputError``
    whose message names the key; several problems are joined by "; ")."""
    from ..errors import InputError

    problems = reach_problems(scenario)
    if problems:
        raise InputError("; ".join(msg for _, msg in problems))
