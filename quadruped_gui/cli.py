"""Command line: ``quadruped-gui [solve|check] …``; with no arguments it opens the GUI.

Exit codes: 0 success (solve: optimal or acceptable; check: every constraint within
tolerance), 1 not converged / infeasible / cancelled / violated, 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time

from .errors import InputError
from .scenario import HESSIANS, LINEAR_SOLVERS, TRANSCRIPTIONS

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's usage errors are bad input too
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def _solve_arguments(s: argparse.ArgumentParser) -> None:
    s.add_argument("scenario", help="scenario file (quadruped-gui/scenario@1)")
    s.add_argument("--out", help="write the result file here")
    s.add_argument("--hessian", choices=HESSIANS, default=None,
                   help="default: the file's solver.hessian, else exact")
    s.add_argument("--max-iter", type=int, default=None,
                   help="IPOPT iteration limit (default: the file's solver.max_iter, else 500)")
    s.add_argument("--transcription", choices=TRANSCRIPTIONS, default=None,
                   help="dynamics scheme: euler (default) or accurate (exact translation, Hermite–Simpson "
                        "rotation); default: the file's solver.transcription")
    s.add_argument("--objective", choices=("regularised", "zero"), default="regularised",
                   help="regularised (default) or the seed's zero objective")
    s.add_argument("--linear-solver", choices=LINEAR_SOLVERS, default=None,
                   help="IPOPT's linear solver (default: the file's solver.linear_solver, else mumps)")
    s.add_argument("--warm-start", metavar="RESULT.json", default=None,
                   help="start from a previous result's plan and multipliers, mapped onto this scenario's knots")
    s.add_argument("--quiet", action="store_true", help="print only the summary line")


def _check_arguments(c: argparse.ArgumentParser) -> None:
    c.add_argument("result", help="result file (quadruped-gui/result@1)")
    c.add_argument("--tol", type=float, default=None, help="largest allowed violation (default 1e-6)")


def _gui_arguments(g: argparse.ArgumentParser) -> None:
    g.add_argument("scenario", nargs="?", help="scenario file to open")


def _gui(args) -> int:
    from .app import main as app_main
    return app_main([args.scenario] if args.scenario else [])


def _commands() -> dict:
    """name -> (help, add_arguments(parser), run(args) -> exit code). A new command is
    one entry here; its code lives in its own module."""
    return {
        "solve": ("solve a scenario file", _solve_arguments, _solve),
        "check": ("re-evaluate a result file's constraints and fidelity", _check_arguments, _check),
        "gui": ("open the application window (the default)", _gui_arguments, _gui),
    }


def _parser(commands: dict) -> argparse.ArgumentParser:
    p = _Parser(prog="quadruped-gui", description="Design, optimise and replay quadruped motions.")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    for name, (help_, add_arguments, _run) in commands.items():
        add_arguments(sub.add_parser(name, help=help_))
    return p


def _solve(args) -> int:
    from .scenario import load_scenario
    from .trajopt import SolveOptions, solve
    from .results import save_result

    scenario = load_scenario(args.scenario)
    kw = dict(scenario.extra.get("solver", {}))
    kw["objective"] = args.objective
    if args.hessian is not None:
        kw["hessian"] = args.hessian
    if args.transcription is not None:
        kw["transcription"] = args.transcription
    if args.max_iter is not None:
        if args.max_iter < 0:
            raise InputError(f"--max-iter: must be ≥ 0, got {args.max_iter}")
        kw["max_iter"] = args.max_iter
    if args.linear_solver is not None:
        kw["linear_solver"] = args.linear_solver
    options = SolveOptions(**kw)
    previous = None
    if args.warm_start:
        from .results import load_result
        previous = load_result(args.warm_start)
    t = scenario.timing
    print(f"{scenario.name}: {t.n_knots} knots, dt {t.dt:g} s, {t.n_cycles} cycles × "
          f"{t.slots_per_cycle} slots; hessian {options.hessian}, transcription {options.transcription}"
          + (f", linear solver {options.linear_solver}" if options.linear_solver != "mumps" else "")
          + (f"; warm start from {args.warm_start}" if args.warm_start else ""), flush=True)
    stop = threading.Event()
    t0 = time.perf_counter()

    def progress(k, inf_pr, inf_du):
        if not args.quiet:
            print(f"  iter {k:4d}  primal inf {inf_pr:9.2e}  dual inf {inf_du:9.2e}  "
                  f"{time.perf_counter() - t0:7.2f} s", flush=True)

    try:
        result = solve(scenario, options, progress=progress, should_stop=stop.is_set, warm_start=previous)
    except KeyboardInterrupt:  # pragma: no cover - interactive
        print("cancelled", file=sys.stderr)
        return EXIT_FAIL
    if args.out:
        save_result(args.out, scenario, result, options)
    worst = max(result.violations, key=result.violations.get)
    ipopt = f"IPOPT {result.ipopt_status}" + ("" if result.converged else f": {result.ipopt_message}")
    print(f"{scenario.name}: {result.status} ({ipopt}) "
          f"in {result.iterations} iterations, {result.solve_seconds:.2f} s; largest violation "
          f"{result.violations[worst]:.1e} ({worst})" + (f"; wrote {args.out}" if args.out else ""))
    if not result.converged:
        print(result.message, file=sys.stderr)
    return EXIT_OK if result.converged else EXIT_FAIL


def _check(args) -> int:
    from .check import DEFAULT_TOL, check_result
    from .results import load_result

    d = load_result(args.result)
    tol = DEFAULT_TOL if args.tol is None else args.tol
    if not tol > 0:
        raise InputError(f"--tol: must be positive, got {tol}")
    report = check_result(d, tol=tol)
    print(f"{d.get('name', '?')}: status {d.get('status')}, {len(d['arrays']['t'])} knots")
    for line in report.lines():
        print(line)
    if report.passed:
        print(f"PASS: every constraint within {tol:g}")
        return EXIT_OK
    print(f"FAIL: violated: {', '.join(report.violated)}")
    return EXIT_FAIL


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    commands = _commands()
    if not argv or (argv[0] not in commands and argv[0] not in ("-h", "--help")):
        from .app import main as app_main
        return app_main(argv)
    args = _parser(commands).parse_args(argv)
    try:
        return commands[args.command][2](args)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
