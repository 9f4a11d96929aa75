"""Result files (``"format": "quadruped-gui/result@1"``): a solved motion with its context.

Arrays are stored as nested lists: ``x`` (K × 25: p, v, q scalar-first, ω body frame,
p_LF, p_LH, p_RF, p_RH), ``u`` ((K−1) × 12: f_LF, f_LH, f_RF, f_RH world frame, N),
``contact`` (K × 4 booleans), ``t`` (K,) s; ``transcription`` names the dynamics scheme
("euler" when absent), and an "accurate" result adds ``mid`` ((K−1) × 7: the
Hermite–Simpson midpoint ``[q_m, ω_m]`` of each step).  ``model`` holds the resolved robot, with
the foot boxes in the body frame relative to the CoM, so that ``check`` needs nothing
but this file.
"""

from __future__ import annotations

import os

import numpy as np

from . import schema
from ..errors import InputError
from ..model.robot_model import model_from_resolved_block, resolved_robot_block
from .scenario import TRANSCRIPTIONS, Scenario, load_validated, scenario_from_dict, write_json_atomic
from ..srbd import NU, NX, N_LEGS, Model

RESULT_FORMAT = schema.FORMATS["result"]
#: What ``validate_result`` adds to a result dict; never written to a file (``file_dict``).
DERIVED_KEYS = ("arrays", "scenario_obj", "multipliers_arrays")
#: The IPOPT bindings a solve may go through (``ipopt_binding``): IPOPT's C interface
#: through ctypes (``nlp/ipopt_c.py``), or cyipopt when that cannot be used
#: (``ipopt_fallback`` says why).
BINDINGS = ("ctypes", "cyipopt")


def failure_words(failure: dict | None) -> str:
    """Where the largest violation of a failed solve is, in words:
    ``0.28 m/s (dynamics, at t = 1.20 s)``, ``0.05 m (kinematics, leg LF, at t = 0.85 s)``."""
    if not failure or failure.get("group") is None:
        return "none"
    unit = f" {failure['unit']}" if failure.get("unit") else ""
    leg = f", leg {failure['leg']}" if failure.get("leg") else ""
    where = f", at t = {failure['t']:.2f} s" if isinstance(failure.get("t"), (int, float)) else ""
    return f"{failure['value']:.2g}{unit} ({failure['group'].replace('_', ' ')}{leg}{where})"


def summary_message(status: str, iterations: int, seconds: float | None, violations: dict,
                    ipopt_msg: str = "", failure: dict | None = None) -> str:
    """The plain-words sentence on how a solve ended (shown by the CLI and the GUI).

    ``failure`` (a ``SolveResult.failure``: group, t, leg, value, unit, hint) names
    where the largest violation of an unconverged solve is, and why where a simple
    bound explains it."""
    violations = {k: float(v) for k, v in (violations or {}).items() if isinstance(v, (int, float))}
    took = f" ({seconds:.2f} s)" if isinstance(seconds, (int, float)) else ""
    its = f"{iterations} iteration{'' if iterations == 1 else 's'}"
    worst = max(violations, key=violations.get) if violations else None
    located = bool(failure and failure.get("group"))
    if located:
        worst_txt = failure_words(failure)
    else:
        worst_txt = f"{worst.replace('_', ' ')} {violations[worst]:.2g}" if worst else "none"
    hint = f" Hint: {failure['hint']}." if located and failure.get("hint") else ""
    colon = "" if located else ":"
    if status == "optimal":
        return f"Converged: a feasible motion in {its}{took}."
    if status == "acceptable":
        return (f"Converged to IPOPT's acceptable level in {its}{took}; "
                f"largest violation {worst_txt}.")
    if status == "max_iter":
        return f"Not converged after {its}; largest violation{colon} {worst_txt}.{hint}"
    if status == "infeasible":
        return (f"No feasible motion found (IPOPT: locally infeasible) after {its}; "
                f"most violated{colon} {worst_txt}.{hint} Check the gait, the timing and the goal.")
    if status == "cancelled":
        return f"Cancelled after {its}."
    return (f"IPOPT failed after {its}: {ipopt_msg or 'unknown reason'} "
            f"(largest violation{colon} {worst_txt}).{hint}")


def resolved_model(model: Model) -> dict:
    return {"mass": model.mass, "gravity": model.gravity, "inertia": model.inertia_matrix.tolist(),
            "friction": model.friction, "force_limit": model.force_limit,
            "nominal_feet": model.nominal_feet.tolist(), "foot_lower": model.foot_lower.tolist(),
            "foot_upper": model.foot_upper.tolist(), "swing_height": model.swing_height,
            "swing_clearance": model.swing_clearance, "max_stance_slope_deg": model.max_stance_slope_deg,
            **resolved_robot_block(model)}


def result_to_dict(scenario: Scenario, result, options=None) -> dict:
    """The result file of a solve (``result`` a ``trajopt.SolveResult``)."""
    d = {"format": RESULT_FORMAT, "name": scenario.name, "status": result.status,
         "ipopt_status": result.ipopt_status, "ipopt_message": result.ipopt_message,
         "message": result.message, "iterations": result.iterations,
         "solve_seconds": round(float(result.solve_seconds), 4), "objective": result.objective,
         "scenario": scenario.to_dict(), "model": resolved_model(scenario.model),
         "initial": scenario.initial.to_dict(), "final": scenario.final.to_dict(),
         "dt": scenario.timing.dt, "quaternion_step": "exp",
         "transcription": getattr(result, "transcription", "euler"),
         "t": np.round(result.t, 12).tolist(), "x": result.x.tolist(), "u": result.u.tolist(),
         "contact": result.contact.astype(bool).tolist(),
         "violations": {k: float(v) for k, v in result.violations.items()},
         "problem": {"variables": result.n_variables, "constraints": result.n_constraints,
                     "jacobian_nonzeros": result.jac_nnz, "hessian_nonzeros": result.hess_nnz}}
    if getattr(result, "ipopt_binding", ""):
        d["ipopt_binding"] = result.ipopt_binding
        if getattr(result, "ipopt_fallback", None):
            d["ipopt_fallback"] = result.ipopt_fallback
    mult = getattr(result, "multipliers", None)
    if mult:
        d["multipliers"] = {"constraints": {k: np.asarray(v, float).tolist() for k, v in mult["constraints"].items()},
                            "lower": np.asarray(mult["lower"], float).tolist(),
                            "upper": np.asarray(mult["upper"], float).tolist()}
    if getattr(result, "failure", None):
        d["failure"] = dict(result.failure)  # where the largest violation of an unconverged solve is
    if getattr(result, "mid", None) is not None:
        d["mid"] = result.mid.tolist()  # (K−1) × 7: the accurate transcription's midpoints [q_m, ω_m]
    if options is not None:
        d["options"] = {"hessian": options.hessian, "max_iter": options.max_iter,
                        "objective": options.objective, "transcription": options.transcription}
        if getattr(options, "joint_limits", False):
            d["options"]["joint_limits"] = True  # the plan keeps the robot's joint and motor limits
    return d


def save_result(path: str | os.PathLike, scenario: Scenario, result, options=None) -> None:
    write_json_atomic(path, result_to_dict(scenario, result, options))


def file_dict(result: dict) -> dict:
    """A result dict as its file holds it: without what ``validate_result`` added."""
    return {k: v for k, v in result.items() if k not in DERIVED_KEYS}


def _array(d: dict, key: str, shape: tuple, dtype=float) -> np.ndarray:
    if key not in d:
        raise InputError(f"{key}: missing")
    try:
        arr = np.asarray(d[key], dtype=dtype)
    except (TypeError, ValueError):
        raise InputError(f"{key}: expected an array of numbers") from None
    if arr.shape != shape:
        raise InputError(f"{key}: expected shape {shape}, got {arr.shape}")
    if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
        raise InputError(f"{key}: contains non-finite numbers")
    return arr


def validate_result(d) -> dict:
    """Check a parsed result file's structure; returns a dict with numpy arrays added
    under ``arrays`` (t, x, u, contact) and the scenario under ``scenario_obj``."""
    if not isinstance(d, dict):
        raise InputError("result: expected a JSON object")
    schema.check_file(d, "result")  # the format, and no key the format does not know
    schema.check_free_text(d)
    binding = d.get("ipopt_binding")
    if binding is not None and binding not in BINDINGS:
        raise InputError(f"ipopt_binding: expected one of {', '.join(BINDINGS)}, got {binding!r}")
    if d.get("ipopt_fallback") is not None and not isinstance(d["ipopt_fallback"], str):
        raise InputError(f"ipopt_fallback: expected a sentence, got {d['ipopt_fallback']!r}")
    if "t" not in d or not isinstance(d["t"], list) or len(d["t"]) < 2:
        raise InputError("t: expected a list of at least 2 knot times")
    k = len(d["t"])
    arrays = {"t": _array(d, "t", (k,)), "x": _array(d, "x", (k, NX)), "u": _array(d, "u", (k - 1, NU)),
              "contact": _array(d, "contact", (k, N_LEGS), dtype=bool)}
    transcription = d.get("transcription", "euler")
    if transcription not in TRANSCRIPTIONS:
        raise InputError(f"transcription: expected one of {', '.join(TRANSCRIPTIONS)}, got {transcription!r}")
    if transcription == "accurate":
        arrays["mid"] = _array(d, "mid", (k - 1, 7))
    m = d.get("model")
    if not isinstance(m, dict):
        raise InputError("model: missing")
    for key, shape in (("inertia", (3, 3)), ("nominal_feet", (4, 3)), ("foot_lower", (4, 3)),
                       ("foot_upper", (4, 3))):
        arrays["model." + key] = _array(m, key, shape)
    for key in ("mass", "gravity", "friction", "force_limit"):
        if not isinstance(m.get(key), (int, float)) or isinstance(m.get(key), bool):
            raise InputError(f"model.{key}: expected a number")
    if not isinstance(d.get("dt"), (int, float)) or d["dt"] <= 0:
        raise InputError("dt: expected a positive number")
    resolved = None
    if "legs" in m:  # a robot with legs: the result's own numbers, whatever its file says now
        try:
            resolved = model_from_resolved_block(m)
        except InputError as e:
            raise InputError(f"model: {e}") from None
    try:
        scn = scenario_from_dict(d.get("scenario"), model=resolved)
    except InputError as e:
        raise InputError(f"scenario: {e}") from None
    out = dict(d)
    out["transcription"] = transcription
    out["arrays"] = arrays
    out["scenario_obj"] = scn
    out["multipliers_arrays"] = _multipliers(d.get("multipliers"), NX * k + NU * (k - 1), k)
    return out


def _multipliers(m, n: int, k: int) -> dict | None:
    """The optional ``multipliers`` object (IPOPT's at the plan, for warm starts):
    ``constraints`` {group: [rows]}, ``lower`` and ``upper`` bound multipliers, (n,) for
    the states and forces, plus 7 per step when the problem had the accurate
    transcription's midpoint variables and 12 per knot when it had joint angles."""
    if m is None:
        return None
    if not isinstance(m, dict) or not isinstance(m.get("constraints"), dict):
        raise InputError("multipliers: expected an object with constraints, lower and upper")
    cons = {}
    for name, v in m["constraints"].items():
        key = f"multipliers.constraints.{name}"
        if not isinstance(v, list):
            raise InputError(f"{key}: expected a list of numbers")
        cons[name] = _array({key: v}, key, (len(v),))
    try:
        lower = m.get("lower")
        # (plus 7 per step for the accurate transcription's midpoints, and 12 per knot in
        # results written when joint limits had joint-angle variables: they still load)
        for extra in (7 * (k - 1), 12 * k, 7 * (k - 1) + 12 * k):
            if isinstance(lower, list) and len(lower) == n + extra:
                n += extra
                break
        return {"constraints": cons, "lower": _array(m, "lower", (n,)), "upper": _array(m, "upper", (n,))}
    except InputError as e:
        raise InputError(f"multipliers.{e}") from None


def load_result(path: str | os.PathLike) -> dict:
    return load_validated(path, "result file", validate_result)


CONVERGED = ("optimal", "acceptable")


def result_converged(result: dict) -> bool:
    return result.get("status") in CONVERGED


def outcome_text(result: dict) -> str:
    """One plain-words sentence (or two) on how a solve ended: the solver's own
    ``message`` when the result has one, else the solver's sentence for its status."""
    msg = result.get("message")
    if isinstance(msg, str) and msg.strip():
        return msg.strip()
    return summary_message(result.get("status", "failed"), int(result.get("iterations", 0) or 0),
                           result.get("solve_seconds"), result.get("violations") or {},
                           result.get("ipopt_message", ""), result.get("failure"))
