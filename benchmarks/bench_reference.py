"""Reference comparison: the same NLP in CasADi (SX graph, exact AD Hessian) on IPOPT with MUMPS.

    python benchmarks/bench_reference.py              # the five examples, median of 3 each
    python benchmarks/bench_reference.py --repeats 9  # steadier ratios on a busy machine
    python benchmarks/bench_reference.py --repeats 1 --only pace
    python benchmarks/bench_reference.py --long      # the 20 s trot at dt 0.01, one solve each

CasADi is a benchmark-only extra (``pip install -e ".[bench]"``), never a runtime
dependency.  For each scenario file in examples/ the reference builds, from the same
scenario (gait as explicit knot contacts), the same variables and bounds, the same
constraint rows in the same order and the same objective term by term, written
independently of the project's derivative code.  Before timing, it checks that the two
agree at the initial guess and at a random point: objective and every constraint value
within 1e-7.  Both are solved with the same IPOPT options (the project's defaults) but
one: this project has IPOPT solve for the forces in units of their bound (user scaling,
``QuadrupedNLP.scaling``), which the reference, as CasADi writes the NLP, does not; after
both solves the optima are compared.

Printed per example: our seconds / iterations, the reference's, the ratio of wall
times, the ratio of times per iteration, and the split of each side's time into IPOPT's
own time and the callbacks (IPOPT's ``print_timing_statistics``, read from its log
file, so both sides are measured the same way).  Wall times are medians of the repeats;
the ratios are medians of the ratios of the interleaved pairs (ours, then the reference).
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from quadruped_gui.files.scenario import load_scenario  # noqa: E402
from quadruped_gui.srbd import FEET0, NU, NX, N_LEGS  # noqa: E402
from quadruped_gui.nlp.problem import ipopt_options  # noqa: E402
from quadruped_gui.trajopt import QuadrupedNLP, SolveOptions, solve  # noqa: E402
from quadruped_gui.nlp import kernels  # noqa: E402

kernels.warm_up()  # as the window's solver process and study workers: solves use the compiled kernels

try:
    import casadi as ca
except ImportError:  # pragma: no cover - benchmark-only extra
    sys.exit("bench_reference.py needs CasADi: pip install -e \".[bench]\" (or pip install casadi)")


# --------------------------------------------------------------------------------------
# The reference NLP, written with CasADi's SX scalars.

def _quat_mul(a, b):
    s1, v1 = a[0], a[1:4]
    s2, v2 = b[0], b[1:4]
    return ca.vertcat(s1 * s2 - ca.dot(v1, v2), s1 * v2 + s2 * v1 + ca.cross(v1, v2))


def _rot(q):
    """The quadratic form ``(s² − vᵀv) I + 2 v vᵀ + 2 s v̂`` (|q|² times a rotation)."""
    s, v = q[0], q[1:4]
    return (s * s - ca.dot(v, v)) * ca.SX.eye(3) + 2 * (v @ v.T) + 2 * s * ca.skew(v)


def _exp_half(w, dt):
    """``exp(½ ω dt)`` with the series of sinθ/θ below θ = 0.1 (as the project's)."""
    phi = 0.5 * dt * w
    t2 = ca.dot(phi, phi)
    small = t2 < 0.01
    th = ca.sqrt(ca.if_else(small, 1.0, t2))
    s = ca.if_else(small, 1 - t2 / 6 + t2 * t2 / 120 - t2 ** 3 / 5040, ca.sin(th) / th)
    c = ca.if_else(small, 1 - t2 / 2 + t2 * t2 / 24 - t2 ** 3 / 720 + t2 ** 4 / 40320, ca.cos(th))
    return ca.vertcat(c, s * phi)


class ReferenceNLP:
    """The project's NLP for ``nlp`` (a ``QuadrupedNLP``: data only — K, dt, model,
    contacts, goal, bounds) as CasADi expressions ``f(z)``, ``g(z)``."""

    def __init__(self, nlp: QuadrupedNLP, options: SolveOptions):
        K, dt, model = nlp.K, nlp.dt, nlp.model
        z = ca.SX.sym("z", nlp.n)
        xs = [z[NX * k:NX * (k + 1)] for k in range(K)]
        n_x = NX * K
        us = [z[n_x + NU * k:n_x + NU * (k + 1)] for k in range(K - 1)]
        inertia = ca.DM(model.inertia_matrix)
        inv = ca.DM(model.inertia_inv)
        grav = ca.DM([0.0, 0.0, -model.gravity])
        contact = nlp.contact
        g = []
        # dynamics, 13 rows per step: p, v, q, ω
        for k in range(K - 1):
            x0, x1, u = xs[k], xs[k + 1], us[k]
            p, v, q, w = x0[0:3], x0[3:6], x0[6:10], x0[10:13]
            f = [u[3 * i:3 * i + 3] for i in range(N_LEGS)]
            feet = [x0[FEET0 + 3 * i:FEET0 + 3 * i + 3] for i in range(N_LEGS)]
            tau = sum(ca.cross(feet[i] - p, f[i]) for i in range(N_LEGS))
            wdot = inv @ (_rot(q).T @ tau - ca.cross(w, inertia @ w))
            g += [x1[0:3] - p - dt * v,
                  x1[3:6] - v - dt * (sum(f) / model.mass + grav),
                  x1[6:10] - _quat_mul(q, _exp_half(w, dt)),
                  x1[10:13] - w - dt * wdot]
        # final orientation: vector part of q_goal⁻¹ ⊗ q_{K−1}
        qg = nlp.q_goal
        g.append(_quat_mul(ca.DM([qg[0], -qg[1], -qg[2], -qg[3]]), xs[K - 1][6:10])[1:4])
        # no slip, in the order of (k, i) with contact at k and k+1
        for k, i in zip(*np.nonzero(contact[:-1] & contact[1:])):
            a = xs[k][FEET0 + 3 * i:FEET0 + 3 * i + 2]
            b = xs[k + 1][FEET0 + 3 * i:FEET0 + 3 * i + 2]
            g.append(b - a)
        # friction pyramid for (k, i) in contact at k
        mu = model.friction
        for k, i in zip(*np.nonzero(contact[:-1])):
            fx, fy, fz = us[k][3 * i], us[k][3 * i + 1], us[k][3 * i + 2]
            g.append(ca.vertcat(fx - mu * fz, -fx - mu * fz, fy - mu * fz, -fy - mu * fz))
        # kinematics, every knot and leg
        for k in range(K):
            x = xs[k]
            rt = _rot(x[6:10]).T
            for i in range(N_LEGS):
                g.append(rt @ (x[FEET0 + 3 * i:FEET0 + 3 * i + 3] - x[0:3]))
        if options.unit_quaternion_constraint:
            g += [ca.dot(xs[k][6:10], xs[k][6:10]) - 1 for k in range(1, K)]
        # objective, term by term
        if options.objective == "zero":
            wf = wr = wo = wor = wq = 0.0
        else:
            wf, wr, wo, wor, wq = (options.w_force, options.w_rate, options.w_omega,
                                   options.w_omega_rate, options.w_posture)
        sf = 1.0 / model.weight ** 2
        J = 0
        for k in range(K - 1):
            J += wf * dt * sf * ca.sumsqr(us[k])
        for k in range(K - 2):
            J += wr * sf * ca.sumsqr(us[k + 1] - us[k])
        for k in range(K):
            J += wo * dt * ca.sumsqr(xs[k][10:13])
        for k in range(K - 1):
            J += wor * ca.sumsqr(xs[k + 1][10:13] - xs[k][10:13])
        for k in range(K):
            J += wq * dt * ca.sumsqr(xs[k][6:10] - ca.DM(nlp.q_ref[k]))
        self.z, self.f, self.g = z, J, ca.vertcat(*g)
        self.fun = ca.Function("fg", [z], [J, self.g])

    def evaluate(self, z):
        f, g = self.fun(z)
        return float(f), np.asarray(g).ravel()


# --------------------------------------------------------------------------------------
# Timing.

def _ipopt_split(log_path: str) -> tuple[float, float]:
    """(IPOPT's own seconds, seconds in function evaluations) from an IPOPT log."""
    text = Path(log_path).read_text()
    own = float(re.search(r"Total seconds in IPOPT \(w/o function evaluations\)\s*=\s*([0-9.]+)", text).group(1))
    fun = float(re.search(r"Total seconds in NLP function evaluations\s*=\s*([0-9.]+)", text).group(1))
    return own, fun


def _log_options(path):
    return {"output_file": path, "file_print_level": 3, "print_timing_statistics": "yes"}


def ours(scn, options: SolveOptions, log_path: str):
    extra = dict(options.extra_ipopt)
    extra.update(_log_options(log_path))
    opts = SolveOptions(**{**options.__dict__, "extra_ipopt": extra})
    r = solve(scn, opts)
    return r, _ipopt_split(log_path)


def reference(ref: ReferenceNLP, nlp: QuadrupedNLP, options: SolveOptions, log_path: str):
    # What solve() gives IPOPT for the NLP as it is written, without the forces' user
    # scaling (whose factors solve() hands to IPOPT's C interface, QuadrupedNLP.scaling):
    # CasADi's IPOPT solves it with IPOPT's default gradient-based scaling (a no-op on
    # these problems), and with the settings this project uses for unscaled problems
    # (the KKT solutions refined at least once on short horizons).
    iopts = {**ipopt_options(options, nlp.K, forces_scaled=False), **options.extra_ipopt}
    iopts.update(_log_options(log_path))
    solver = ca.nlpsol("ref", "ipopt", {"x": ref.z, "f": ref.f, "g": ref.g},
                       {"ipopt": iopts, "print_time": False})
    t = time.perf_counter()
    sol = solver(x0=nlp.initial_guess(), lbx=nlp.lb, ubx=nlp.ub, lbg=nlp.cl, ubg=nlp.cu)
    seconds = time.perf_counter() - t
    st = solver.stats()
    return {"seconds": seconds, "iterations": int(st["iter_count"]), "status": st["return_status"],
            "z": np.asarray(sol["x"]).ravel(), "f": float(sol["f"]),
            "split": _ipopt_split(log_path)}


def agreement(nlp: QuadrupedNLP, ref: ReferenceNLP) -> float:
    """Largest |difference| of the objective and every constraint, at the initial guess and
    at a random point near it."""
    rng = np.random.default_rng(1)
    z0 = nlp.initial_guess()
    worst = 0.0
    for z in (z0, z0 + 0.05 * rng.standard_normal(nlp.n)):
        f_ref, g_ref = ref.evaluate(z)
        worst = max(worst, abs(f_ref - nlp.objective(z)), float(np.max(np.abs(g_ref - nlp.constraints(z)))))
    return worst


def long_trot(log: str) -> None:
    """One solve each of the 20 s trot at dt 0.01 (K = 2001) of ``bench_solver.py``."""
    from bench_solver import trot
    from quadruped_gui.files.scenario import scenario_from_dict
    scn = scenario_from_dict(trot(20.0, 0.01))
    options = SolveOptions()
    nlp = QuadrupedNLP(scn, options)
    t = time.perf_counter()
    ref = ReferenceNLP(nlp, options)
    build = time.perf_counter() - t
    b = reference(ref, nlp, options, log)
    r, (own, fun) = ours(scn, options, log)
    print("| K = 2001 trot | ours s / iterations | reference s / iterations | ours IPOPT / callbacks s per it. "
          "| reference IPOPT / callbacks s per it. |")
    print("|---|---|---|---|---|")
    print(f"| {scn.name} | {r.solve_seconds:.1f} / {r.iterations} | {b['seconds']:.1f} / {b['iterations']} | "
          f"{own / r.iterations:.3f} / {fun / r.iterations:.3f} | {b['split'][0] / b['iterations']:.3f} / "
          f"{b['split'][1] / b['iterations']:.3f} |")
    print(f"\n(reference graph built in {build:.1f} s, not counted)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", nargs="*", help="example names (default: all in examples/)")
    ap.add_argument("--long", action="store_true", help="the 20 s trot at dt 0.01 instead of the examples")
    args = ap.parse_args()
    if args.long:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        long_trot(os.path.join(tempfile.mkdtemp(prefix="bench_ref."), "ipopt.log"))
        return
    options = SolveOptions()
    rows = []
    tmp = tempfile.mkdtemp(prefix="bench_ref.")
    log = os.path.join(tmp, "ipopt.log")
    print("| example | ours s / iterations | reference s / iterations | ratio | per-iteration ratio "
          "| ours IPOPT / callbacks ms per it. | reference IPOPT / callbacks ms per it. | agreement | optima |")
    print("|---|---|---|---|---|---|---|---|---|")
    for path in sorted((ROOT / "examples").glob("*.json")):
        scn = load_scenario(path)
        if args.only and scn.name not in args.only:
            continue
        if not scn.terrain.is_flat:  # the reference writes the flat-ground NLP only
            print(f"| {scn.name} | not compared: the reference has no terrain rows |")
            continue
        nlp = QuadrupedNLP(scn, options)
        ref = ReferenceNLP(nlp, options)
        agree = agreement(nlp, ref)
        if agree > 1e-7:
            print(f"| {scn.name} | the two NLPs differ by {agree:.1e} at the same point |")
            continue
        a_runs, b_runs = [], []
        for _ in range(args.repeats):  # interleaved, so both see the same machine load
            a_runs.append(ours(scn, options, log))
            b_runs.append(reference(ref, nlp, options, log))
        r = a_runs[-1][0]
        b = b_runs[-1]
        ta = statistics.median(x[0].solve_seconds for x in a_runs)
        tb = statistics.median(x["seconds"] for x in b_runs)
        own_a = statistics.median(x[1][0] for x in a_runs)
        fun_a = statistics.median(x[1][1] for x in a_runs)
        own_b = statistics.median(x["split"][0] for x in b_runs)
        fun_b = statistics.median(x["split"][1] for x in b_runs)
        ia, ib = max(r.iterations, 1), max(b["iterations"], 1)
        z_a = np.concatenate([r.x.ravel(), r.u.ravel()])
        dz = float(np.max(np.abs(z_a - b["z"])))
        same = f"ΔJ {abs(r.objective - b['f']):.1e}, max Δz {dz:.1e}"
        # the ratio of each interleaved pair, then the median: a minute's drift of the
        # machine's speed moves both sides of a pair alike
        ratio = statistics.median(x[0].solve_seconds / y["seconds"] for x, y in zip(a_runs, b_runs))
        per_it = ratio * ib / ia
        rows.append((ratio, per_it))
        print(f"| {scn.name} | {ta:.3f} / {r.iterations} | {tb:.3f} / {b['iterations']} | {ratio:.2f} | "
              f"{per_it:.2f} | {1000 * own_a / ia:.1f} / {1000 * fun_a / ia:.1f} | "
              f"{1000 * own_b / ib:.1f} / {1000 * fun_b / ib:.1f} | {agree:.0e} | {same} |", flush=True)
    if rows:
        print(f"\nmedian ratio of wall times {statistics.median(x[0] for x in rows):.2f}, "
              f"largest per-iteration ratio {max(x[1] for x in rows):.2f}")


if __name__ == "__main__":
    main()
