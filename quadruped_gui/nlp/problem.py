"""The trajectory optimisation problem of a scenario and its IPOPT solve.

``QuadrupedNLP`` wires the constraint groups (``groups``) and the regulariser into a
cyipopt problem over ``z = [x_0 … x_{K−1}, u_0 … u_{K−2}]`` (37K − 12): states (25,)
per knot and forces (12,) per interval (see ``srbd`` for their layout).

Variable bounds fix the initial state, the final position, velocity and feet, put feet
in contact on the ground, keep swing feet above it, make contact forces push and swing
forces zero, and bound every force component by ``force_limit_factor · m g``.

The Jacobian and the Hessian of the Lagrangian are analytic with a sparsity structure
declared once; values are computed by the compiled kernels for the dynamics (of either
transcription) and the foot boxes, straight into the assembled arrays, and for all knots
in one numpy call per block for the other groups (``_plan_kernels``).
"""

from __future__ import annotations

import contextlib
import logging
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .. import srbd
from ..errors import InputError
from ..schedule.reach import refuse_unreachable_poses, stance_on
from ..files.solver_settings import validate_settings
from ..schedule.contacts import hold_planted
from ..schedule.swing import swing_mid_knots, swing_runs
from ..files.scenario import HESSIANS, LINEAR_SOLVERS, TRANSCRIPTIONS, Scenario
from ..schedule.gait import refuse_impossible_gait
from ..srbd import FEET, N_LEGS, NU, NX, P, Q, V, W
from .groups import (Dynamics, FinalOrientation, Friction, Group, Kinematics, NoSlip, Regulariser, UnitQuaternion)
from . import ipopt_c, kernels
from .accurate import N_MID, AccurateDynamics, mid_guess
from .sparse import INF, Assembler, Layout
from .joint_groups import joint_groups, legs_of
from .terrain_groups import terrain_groups, terrain_guess

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SolveOptions:
    """Solver settings.  ``objective``: "regularised" (default) or "zero" (the seed's).

    The regulariser's weights (see ``Regulariser``) were chosen by the benchmark
    (docs/decisions/objective.md): they keep each step of the plan close to an accurate integration
    of its own forces and the body near the start→goal slerp, at little cost in
    iterations.
    """

    hessian: str = "exact"  # or "limited-memory"
    transcription: str = "euler"  # or "accurate" (exact translation, Hermite–Simpson rotation)
    max_iter: int = 500
    objective: str = "regularised"
    w_force: float = 0.1
    w_rate: float = 0.1
    w_omega: float = 0.1
    w_omega_rate: float = 0.1
    w_posture: float = 10.0
    unit_quaternion_constraint: bool = False
    #: the legs' joint ranges and motor torque limits as constraints (a model with legs;
    #: ``nlp/joint_groups.py``)
    joint_limits: bool = False
    tol: float = 1e-6
    constr_viol_tol: float = 1e-8
    mu_strategy: str = "adaptive"
    linear_solver: str = "mumps"
    print_level: int = 0
    extra_ipopt: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.hessian not in HESSIANS:
            raise InputError(f"hessian: expected 'exact' or 'limited-memory', got {self.hessian!r}")
        if self.transcription not in TRANSCRIPTIONS:
            raise InputError(f"transcription: expected one of {', '.join(TRANSCRIPTIONS)}, "
                             f"got {self.transcription!r}")
        if self.objective not in ("regularised", "zero"):
            raise InputError(f"objective: expected 'regularised' or 'zero', got {self.objective!r}")
        if self.linear_solver not in LINEAR_SOLVERS:
            raise InputError(f"linear solver: expected one of {', '.join(LINEAR_SOLVERS)}, got {self.linear_solver!r}")
        if not isinstance(self.joint_limits, bool):
            raise InputError(f"joint limits: expected true or false, got {self.joint_limits!r}")
        if not isinstance(self.max_iter, int) or self.max_iter < 0:
            raise InputError(f"max iterations: expected a whole number ≥ 0, got {self.max_iter!r}")


def solve_options(settings: dict | None = None, **extra) -> SolveOptions:
    """The options of the user's solver settings (a scenario file's ``solver`` object,
    the command line's flags, the window's solve panel: keys of
    ``solver_settings.SOLVER_SETTINGS``), checked by that table's rules, plus ``extra``
    keywords of ``SolveOptions`` (``objective``…)."""
    checked = validate_settings(settings or {}, "solver")
    return SolveOptions(**{**checked, **extra})


STATUS_OF_IPOPT = {0: "optimal", 1: "acceptable", -1: "max_iter", 2: "infeasible",
                   5: "cancelled", -4: "max_iter", -5: "max_iter"}


@dataclass
class SolveResult:
    """Outcome of a solve.  Arrays: ``t`` (K,) s, ``x`` (K, 25), ``u`` (K−1, 12) N,
    ``contact`` (K, 4) bool; ``violations`` maps each constraint group (and "bounds")
    to its largest unscaled violation."""

    status: str
    ipopt_status: int
    ipopt_message: str
    message: str
    iterations: int
    solve_seconds: float
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    contact: np.ndarray
    violations: dict
    objective: float = 0.0
    n_variables: int = 0
    n_constraints: int = 0
    jac_nnz: int = 0
    hess_nnz: int = 0
    transcription: str = "euler"
    mid: np.ndarray | None = None  # (K−1, 7) midpoint [q_m, ω_m] of the accurate transcription
    # Not converged: where the largest violation is, {"group", "t" (s), "knot", "leg"
    # ("LF"… or None), "value", "unit", "hint"}; None when converged.
    failure: dict | None = None
    #: IPOPT's multipliers at the returned point, for warm starts: ``constraints`` maps
    #: each group's name to its (rows,) multipliers, ``lower`` / ``upper`` are the (n,)
    #: bound multipliers z_L, z_U (≥ 0); ``row_keys`` maps each group to its rows'
    #: ``(knot, key)`` (see ``Group.row_keys``).  None when the solve did not run.
    multipliers: dict | None = None
    ipopt_binding: str = ""  # "ctypes" (nlp/ipopt_c.py) or "cyipopt"; ipopt_fallback says why not ctypes
    ipopt_fallback: str | None = None

    @property
    def converged(self) -> bool:
        return self.status in ("optimal", "acceptable")

    @property
    def max_violation(self) -> float:
        return max(self.violations.values()) if self.violations else 0.0


class QuadrupedNLP:
    """The trajectory optimisation problem of a scenario, as a cyipopt problem object."""

    def __init__(self, scenario: Scenario, options: SolveOptions = SolveOptions(), range_rows=None):
        kernels.activate()  # (compiled once per process: the dynamics, boxes and terrain terms run as kernels)
        refuse_impossible_gait(scenario.grid)
        refuse_unreachable_poses(scenario)
        self.scenario = scenario
        self.options = options
        self.model = model = scenario.model
        timing = scenario.timing
        self.dt = dt = timing.dt
        self.K = K = timing.n_knots
        accurate = options.transcription == "accurate"
        if options.joint_limits:
            legs_of(model)  # (refuses a model without legs)
        self.lay = lay = Layout(K, N_MID if accurate else 0)
        self.n = lay.n
        self.contact = scenario.grid.knot_contacts()
        self.q_start = scenario.initial.quat
        q_goal = scenario.final.quat
        if q_goal @ self.q_start < 0.0:
            q_goal = -q_goal
        self.q_goal = q_goal
        dynamics = AccurateDynamics(lay, model, dt, self.contact) if accurate else Dynamics(lay, model, dt)
        self.groups: list[Group] = [dynamics, FinalOrientation(lay, q_goal),
                                    NoSlip(lay, self.contact), Friction(lay, self.contact, model.friction),
                                    Kinematics(lay, model)]
        if options.unit_quaternion_constraint:
            self.groups.append(UnitQuaternion(lay))
        self.terrain = scenario.terrain
        if not self.terrain.is_flat:  # the ground rows in their terrain forms (terrain_groups)
            self.groups = [g for g in self.groups if not isinstance(g, Friction)]
            self.groups += terrain_groups(lay, self.contact, model, self.terrain)
        if options.joint_limits:  # the motor torques and joint ranges (joint_groups)
            self.groups += joint_groups(lay, model, self.contact, range_rows)
        self.offsets = np.cumsum([0] + [g.n for g in self.groups])
        self.m = int(self.offsets[-1])
        cl, cu = zip(*(g.bounds() for g in self.groups))
        self.cl, self.cu = np.concatenate(cl), np.concatenate(cu)
        w = (0.0,) * 5 if options.objective == "zero" else (
            options.w_force, options.w_rate, options.w_omega, options.w_omega_rate, options.w_posture)
        self.q_ref = srbd.slerp(self.q_start, self.q_goal, np.linspace(0.0, 1.0, K))
        self.reg = Regulariser(lay, model, dt, *w, q_ref=self.q_ref)
        # Declared structures.
        jr, jc = [], []
        for off, g in zip(self.offsets, self.groups):
            for b in g.jac.values():
                jr.append(b.rows() + off)
                jc.append(b.cols())
        self.jac = Assembler(np.concatenate(jr), np.concatenate(jc), self.n)
        hr, hc = [self.reg.h_rows], [self.reg.h_cols]
        for g in self.groups:
            for b in g.hess.values():
                hr.append(b.rows())
                hc.append(b.cols())
        self.hess = Assembler(np.concatenate(hr), np.concatenate(hc), self.n, lower=True)
        self.lb, self.ub = self._variable_bounds()
        self._plan_kernels()
        self.iterations = 0
        self.progress: Callable | None = None
        self.should_stop: Callable | None = None

    def _plan_kernels(self) -> None:
        """Where each group's values go in the assembled arrays.
        Per group a plan: ("kernel", pos) for groups with kernels, None for constant
        Jacobians (summed once into ``_jac_base``), else ("blocks", indices) to add its
        numpy blocks' raw values by bincount."""
        z0 = np.zeros(self.n)
        args = self._args(z0)
        jinv, hinv = self.jac.inverse, self.hess.inverse
        self._jac_base = np.zeros(self.jac.nnz)
        self._jac_plan, off = [], 0
        for g, a in zip(self.groups, args, strict=True):
            size = sum(len(b.rows0) * len(b.pi) for b in g.jac.values())
            idx = jinv[off:off + size]
            if g.has_kernels:
                self._jac_plan.append(("kernel", kernels.scatter_plan(g.jac, jinv, off, g.block_steps)))
            elif g.constant_jacobian:
                self._jac_base += np.bincount(idx, weights=np.concatenate(g.jac_values(*a)), minlength=self.jac.nnz)
                self._jac_plan.append(None)
            else:
                self._jac_plan.append(("blocks", idx))
            off += size
        n_reg = len(self.reg.h_vals)
        self._hess_reg = np.bincount(hinv[:n_reg], weights=self.reg.h_vals, minlength=self.hess.nnz)
        self._hess_plan, off = [], n_reg
        for g in self.groups:
            size = sum(len(b.rows0) * len(b.pi) for b in g.hess.values())
            if not g.hess:
                self._hess_plan.append(None)
            elif g.has_kernels:
                self._hess_plan.append(("kernel", kernels.scatter_plan(g.hess, hinv, off, g.block_steps)))
            else:
                self._hess_plan.append(("blocks", hinv[off:off + size]))
            off += size

    # Bounds and the initial guess ---------------------------------------------------
    def _variable_bounds(self):
        K, model = self.K, self.model
        sc = self.scenario
        xl = np.full((K, NX), -INF)
        xu = np.full((K, NX), INF)
        feet_l = xl[:, FEET].reshape(K, N_LEGS, 3)
        feet_u = xu[:, FEET].reshape(K, N_LEGS, 3)
        feet_l[:, :, 2] = 0.0 if self.terrain.is_flat else -INF  # (on terrain: rows, terrain_groups)
        feet_u[:, :, 2] = np.where(self.contact & self.terrain.is_flat, 0.0, INF)
        if model.swing_height > 0.0 and self.terrain.is_flat:  # each swing's middle free knot lifts the foot
            for k, i in swing_mid_knots(self.contact):
                feet_l[k, i, 2] = model.swing_height
        start = np.concatenate([sc.initial.position, np.zeros(3), self.q_start, np.zeros(3),
                                stance_on(model, self.terrain, sc.initial.position, self.q_start).ravel()])
        xl[0] = xu[0] = start
        for sl, val in ((P, sc.final.position), (V, np.zeros(3)),
                        (FEET, stance_on(model, self.terrain, sc.final.position, self.q_goal).ravel())):
            xl[-1, sl] = xu[-1, sl] = val
        lim = model.force_limit
        c = self.contact[:-1, :, None]
        ul = np.where(c, np.array([-lim, -lim, 0.0 if self.terrain.is_flat else -lim]), 0.0).reshape(K - 1, NU)
        uu = np.where(c, np.full(3, lim), 0.0).reshape(K - 1, NU)
        yl = np.full(self.lay.n_xum - self.lay.n_xu, -INF)
        lower, upper = [xl.ravel(), ul.ravel(), yl], [xu.ravel(), uu.ravel(), -yl]
        return np.concatenate(lower), np.concatenate(upper)

    def initial_guess(self) -> np.ndarray:
        """Base interpolated (position linearly, orientation by slerp), feet at the
        nominal stance of the interpolated pose (held still through each contact
        phase), the weight shared over the legs in contact."""
        K, model, sc = self.K, self.model, self.scenario
        s = np.linspace(0.0, 1.0, K)
        p0, p1 = np.array(sc.initial.position), np.array(sc.final.position)
        xs = np.zeros((K, NX))
        xs[:, P] = p0 + s[:, None] * (p1 - p0)
        tf = (K - 1) * self.dt
        xs[1:-1, V] = (p1 - p0) / tf
        q = srbd.slerp(self.q_start, self.q_goal, s)
        xs[:, Q] = q
        phi = srbd.quat_log(srbd.quat_mul(srbd.quat_conj(self.q_start), self.q_goal))
        xs[:-1, W] = 2.0 * phi / tf
        feet = xs[:, None, P] + np.einsum("kij,lj->kli", srbd.quat_to_rot(q), model.nominal_feet)
        feet[:, :, 2] = 0.0
        hold_planted(feet, self.contact)  # each foot still through each contact run
        if model.swing_height > 0.0:  # lift each swing in a half sine through its bound
            for i, a, b in swing_runs(self.contact):
                k = np.arange(a, b + 1)
                feet[k, i, 2] = model.swing_height * np.sin(np.pi * (k - a + 1) / (b - a + 2)) / np.sin(
                    np.pi * ((a + b) // 2 - a + 1) / (b - a + 2))
        xs[:, FEET] = feet.reshape(K, 12)
        if not self.terrain.is_flat:
            terrain_guess(self.terrain, xs, self.contact, model)
        us = np.zeros((K - 1, N_LEGS, 3))
        nc = self.contact[:-1].sum(axis=1)
        us[:, :, 2] = np.where(self.contact[:-1], model.weight / np.maximum(nc, 1)[:, None], 0.0)
        z = np.concatenate([xs.ravel(), us.ravel()])
        if self.lay.n_mid:
            z = np.concatenate([z, mid_guess(xs).ravel()])
        return np.clip(z, self.lb, self.ub)

    # cyipopt callbacks ---------------------------------------------------------------
    def objective(self, z):
        return self.reg.value(z)

    def gradient(self, z):
        return self.reg.gradient(z)

    def _args(self, z):
        """Per group, the variables its methods take: ``(xs, us)``, or ``(xs, us, ys)``."""
        xs, us = self.lay.split(z)
        full = (xs, us, self.lay.split_mid(z))
        return [full if g.needs_mid else full[:2] for g in self.groups]

    def constraints(self, z):
        out = np.empty(self.m)
        for off, g, a in zip(self.offsets, self.groups, self._args(z)):
            if g.has_kernels:
                g.fill_values(*a, out[off:off + g.n])
            else:
                out[off:off + g.n] = g.values(*a)
        return out

    def jacobianstructure(self):
        return self.jac.rows, self.jac.cols

    def jacobian(self, z):
        args = self._args(z)
        out = self._jac_base.copy()
        for g, a, plan in zip(self.groups, args, self._jac_plan):
            if plan is None:
                continue
            if plan[0] == "kernel":
                g.add_jacobian(*a, plan[1], out)
            else:
                out += np.bincount(plan[1], weights=np.concatenate(g.jac_values(*a)), minlength=len(out))
        return out

    def hessianstructure(self):
        return self.hess.rows, self.hess.cols

    def hessian(self, z, lagrange, obj_factor):
        out = obj_factor * self._hess_reg
        for off, g, a, plan in zip(self.offsets, self.groups, self._args(z), self._hess_plan):
            if plan is None:
                continue
            lam = lagrange[off:off + g.n]
            if plan[0] == "kernel":
                g.add_hessian(*a, np.ascontiguousarray(lam, dtype=float), plan[1], out)
            else:
                out += np.bincount(plan[1], weights=np.concatenate(g.hess_values(*a, lam)), minlength=len(out))
        return out

    def intermediate(self, alg_mod, iter_count, obj_value, inf_pr, inf_du, mu, d_norm,
                     regularization_size, alpha_du, alpha_pr, ls_trials):
        self.iterations = int(iter_count)
        if self.progress is not None:
            self.progress(int(iter_count), float(inf_pr), float(inf_du))
        if self.should_stop is not None and self.should_stop():
            return False
        return True

    # Multipliers ----------------------------------------------------------------------
    def row_keys(self) -> dict:
        """Each group's rows ``(knot, key)`` (``Group.row_keys``; groups without are left out)."""
        out = {}
        for g in self.groups:
            keys = g.row_keys()
            if keys is not None:
                out[g.name] = keys
        return out

    def multipliers(self, info: dict) -> dict:
        """IPOPT's multipliers of a solve's ``info``, split by group (see ``SolveResult``)."""
        lam = np.asarray(info["mult_g"], dtype=float)
        return {"constraints": {g.name: lam[off:off + g.n].copy() for off, g in zip(self.offsets, self.groups)},
                "lower": np.asarray(info["mult_x_L"], dtype=float).copy(),
                "upper": np.asarray(info["mult_x_U"], dtype=float).copy(),
                "row_keys": self.row_keys()}

    # Scaling --------------------------------------------------------------------------
    def scaling(self) -> tuple[np.ndarray, np.ndarray]:
        """IPOPT's user scaling: ``x_scaling`` (n,) and ``g_scaling`` (m,).  IPOPT solves
        for the forces in units of their bound (``model.force_limit``, 10 m g by
        default), so each force lies in [−1, 1] like the other variables' magnitudes
        (metres, m/s, rad/s, unit quaternions), and scales the friction rows, linear in
        the forces, with them; nothing else is scaled.  Results, multipliers and IPOPT's
        tolerances on the constraint violation stay in the problem's own units.  ``solve``
        uses it where ``scaled(options)``: there the examples take far fewer iterations
        than with the forces in newtons (docs/decisions/force-scaling.md)."""
        x_scaling = np.ones(self.n)
        s = 1.0 / self.model.force_limit
        x_scaling[self.lay.n_x:self.lay.n_xu] = s  # the forces (``Layout.split``)
        g_scaling = np.ones(self.m)
        for off, g in zip(self.offsets, self.groups):
            if isinstance(g, Friction) or getattr(g, "force_rows", False):
                g_scaling[off:off + g.n] = s
            elif getattr(g, "row_scale", None) is not None:  # (the joint torques, in units of their limits)
                g_scaling[off:off + g.n] = g.row_scale
        return x_scaling, g_scaling

    # Evaluation -----------------------------------------------------------------------
    def violations(self, z) -> dict:
        """Largest unscaled violation of each constraint group and of the variable bounds."""
        out = {}
        for off, g, a in zip(self.offsets, self.groups, self._args(z)):
            c = g.values(*a)
            lo, hi = self.cl[off:off + g.n], self.cu[off:off + g.n]
            out[g.name] = float(np.max(np.maximum(lo - c, c - hi), initial=0.0))
        out["bounds"] = float(np.max(np.maximum(self.lb - z, z - self.ub), initial=0.0))
        return out


def ipopt_problem(nlp: QuadrupedNLP):
    """The IPOPT problem of ``nlp``: through IPOPT's C interface (``ipopt_c``) where its
    library is found, else through cyipopt (same IPOPT, slower callbacks)."""
    if ipopt_c.available():
        return ipopt_c.CProblem(n=nlp.n, m=nlp.m, problem_obj=nlp, lb=nlp.lb, ub=nlp.ub, cl=nlp.cl, cu=nlp.cu)
    import cyipopt
    return cyipopt.Problem(n=nlp.n, m=nlp.m, problem_obj=nlp, lb=nlp.lb, ub=nlp.ub, cl=nlp.cl, cu=nlp.cu)


class _Probe:
    """min (x − 1)² over one variable in [−10, 10]: the smallest problem IPOPT factors."""

    def objective(self, x):
        return float((x[0] - 1.0) ** 2)

    def gradient(self, x):
        return np.array([2.0 * (x[0] - 1.0)])

    def constraints(self, x):
        return np.zeros(0)

    def jacobian(self, x):
        return np.zeros(0)

    def jacobianstructure(self):
        return np.zeros(0, np.int32), np.zeros(0, np.int32)

    def hessianstructure(self):
        return np.array([0], np.int32), np.array([0], np.int32)

    def hessian(self, x, lam, obj_factor):
        return np.array([2.0 * obj_factor])


_LINEAR_SOLVER_OK: dict = {}


@contextlib.contextmanager
def _quiet_stdout():
    """Send what C code prints on file descriptor 1 to /dev/null for a while."""
    import os
    import sys
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no real stdout (embedded): nothing to hide
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def linear_solver_available(name: str) -> bool:
    """Whether this IPOPT build can use the linear solver ``name`` (one of
    ``scenario.LINEAR_SOLVERS``): a one-variable probe solve with it, once per process."""
    if name not in _LINEAR_SOLVER_OK:
        ipopt_c.check_library()
        if ipopt_c.available():
            problem = ipopt_c.CProblem(1, 0, _Probe(), [-10.0], [10.0], [], [])
        else:
            import cyipopt
            problem = cyipopt.Problem(n=1, m=0, problem_obj=_Probe(), lb=[-10.0], ub=[10.0], cl=[], cu=[])
        with _quiet_stdout():  # IPOPT prints its option documentation for an unknown name
            try:
                for k, v in (("sb", "yes"), ("print_level", 0), ("linear_solver", name)):
                    problem.add_option(k, v)
                _, info = problem.solve(np.array([0.0]))
                _LINEAR_SOLVER_OK[name] = int(info["status"]) == 0
            except (ValueError, TypeError):  # the build does not know the name at all
                _LINEAR_SOLVER_OK[name] = False
    return _LINEAR_SOLVER_OK[name]


def check_linear_solver(name: str) -> None:
    """``InputError`` naming the problem when the linear solver ``name`` cannot be used."""
    if name == "mumps" or linear_solver_available(name):
        return
    if name == "spral":
        why = "this IPOPT build does not include SPRAL"
    else:
        why = (f"IPOPT loads {'Pardiso' if name == 'pardiso' else 'HSL ' + name.upper()} at run time and did not "
               f"find its library ({'libpardiso.so' if name == 'pardiso' else 'libhsl.so, e.g. from HSL'}"
               " on the library path)")
    raise InputError(f"linear solver {name!r} is not available: {why}; use 'mumps' (built in)")


#: Horizons of more knots than this get the barrier parameter floor (``solve``):
#: docs/decisions/barrier-floor.md.
LONG_HORIZON_KNOTS = 100

#: IPOPT options of a warm start from a previous plan and its multipliers: start at the
#: given point (pushed inside its bounds by very little) with a small barrier parameter.
#: docs/decisions/warm-start-barrier.md.
WARM_START_OPTIONS = {"warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
                      "warm_start_bound_frac": 1e-9, "warm_start_slack_bound_push": 1e-9,
                      "warm_start_slack_bound_frac": 1e-9, "warm_start_mult_bound_push": 1e-9,
                      "mu_init": 1e-9}


def scaled(options: SolveOptions) -> bool:
    """Whether ``solve`` has IPOPT solve for the forces in units of their bound
    (``QuadrupedNLP.scaling``): with the exact Hessian and the regularised objective
    (the defaults).  With the limited-memory Hessian or the seed's zero objective it
    cost iterations (docs/decisions/force-scaling.md), so those keep IPOPT's own
    (gradient-based) scaling."""
    return options.hessian == "exact" and options.objective == "regularised"


def ipopt_options(options: SolveOptions, n_knots: int, forces_scaled: bool | None = None) -> dict:
    """The IPOPT options ``solve`` sets for ``options`` on a horizon of ``n_knots``
    (before ``options.extra_ipopt``, which overrides them).  ``forces_scaled``: whether
    IPOPT solves for the forces in units of their bound (default ``scaled(options)``,
    as ``solve`` does); False gives the options of the problem as written (the
    reference benchmark's)."""
    forces_scaled = scaled(options) if forces_scaled is None else forces_scaled
    opts = {"sb": "yes", "print_level": options.print_level, "max_iter": options.max_iter,
            "tol": options.tol, "constr_viol_tol": options.constr_viol_tol,
            "hessian_approximation": options.hessian, "mu_strategy": options.mu_strategy,
            "linear_solver": options.linear_solver,
            # MUMPS's row/column scaling on top of its permuting scaling (IPOPT's default
            # 77) cost iterations on long horizons; the permuting scaling alone is the
            # fastest (docs/decisions/mumps-scaling.md).
            "mumps_scaling": 0}
    if options.transcription == "accurate":
        # IPOPT's adaptive barrier falls back to its monotone mode when progress stalls;
        # on the accurate problems that fallback cost iterations and never saved any
        # (docs/decisions/accurate-ipopt-options.md).
        opts["adaptive_mu_globalization"] = "never-monotone-mode"
        # The accurate rotation step's Hessian is indefinite often enough that IPOPT
        # refactorised the KKT matrix for inertia corrections in many iterations.
        # IPOPT's inertia-free curvature test (Chiang & Zavala; tolerance in its
        # recommended range) accepts a direction of positive curvature without them
        # (docs/decisions/accurate-ipopt-options.md).
        opts["neg_curv_test_tol"] = 1e-12
    if options.transcription == "accurate" or n_knots > LONG_HORIZON_KNOTS:
        # The adaptive barrier drove μ to 1e-10 within ten iterations and the iterates
        # then crept along their bounds with steps of a few per cent.  A floor of 1e-8
        # (below IPOPT's own monotone floor tol/11, so the tolerances are met as before)
        # cures it; on the short Euler examples it was mixed, so Euler keeps IPOPT's
        # floor there (docs/decisions/barrier-floor.md).
        opts["mu_min"] = 1e-8
    if forces_scaled:
        opts["nlp_scaling_method"] = "user-scaling"  # the factors: QuadrupedNLP.scaling, set by solve
    if ((forces_scaled and not options.unit_quaternion_constraint)
            or (options.transcription == "euler" and n_knots > LONG_HORIZON_KNOTS)):
        # MUMPS's back-solves are a large share of IPOPT's linear algebra, and IPOPT
        # refines every solution of the KKT system at least once.  Refining only when the
        # residual asks for it (IPOPT's residual_ratio_max) took the same or fewer
        # iterations in less time with the forces scaled and on long Euler horizons.
        # Unscaled short horizons keep IPOPT's default, and so do the seed's unit-norm
        # rows, redundant with the exponential step, whose nearly singular KKT systems
        # need the refinement (docs/decisions/kkt-refinement.md).
        opts["min_refinement_steps"] = 0
    if options.joint_limits:
        opts.update(JOINT_LIMITS_OPTIONS)
        if options.linear_solver != "mumps":
            for k in ("mumps_pivtol", "mumps_permuting_scaling"):
                del opts[k]
    return opts


#: IPOPT options of a solve with ``solver.joint_limits`` (docs/decisions/joint-limits.md):
#: the constraint multipliers start at zero instead of IPOPT's least-squares estimate,
#: which costs a factorisation of its own of a system as large as the KKT system; MUMPS's
#: pivot threshold raised from IPOPT's 1e-6, which made the larger KKT system's solutions
#: accurate enough that IPOPT no longer refined them in most iterations; MUMPS's permuting
#: scaling 6 instead of the 5 its automatic choice takes, whose weighted matching cost 12
#: times as much on the larger system.  Solves without joint limits keep IPOPT's defaults
#: (their results unchanged to the bit).
JOINT_LIMITS_OPTIONS = {"constr_mult_init_max": 0.0, "mumps_pivtol": 1e-4, "mumps_permuting_scaling": 6}
