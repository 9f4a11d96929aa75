"""Command line: ``quadruped-gui [solve|check|sweep|search] …``; with no arguments it opens the GUI.

Exit codes: 0 success (solve: optimal or acceptable; check: every constraint within
tolerance), 1 not converged / infeasible / cancelled / violated, 2 bad input.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time

from .. import __version__
from ..errors import InputError

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's usage errors are bad input too
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def _solve_arguments(s: argparse.ArgumentParser) -> None:
    from ..files import solver_settings

    s.add_argument("scenario", help="scenario file (quadruped-gui/scenario@1)")
    s.add_argument("--out", help="write the result file here")
    solver_settings.add_arguments(s)  # --hessian, --max-iter, … (one per solver setting)
    s.add_argument("--objective", choices=("regularised", "zero"), default="regularised",
                   help="regularised (default) or the seed's zero objective")
    s.add_argument("--warm-start", metavar="RESULT.json", default=None,
                   help="start from a previous result's plan, mapped onto this scenario's knots "
                        "(and its multipliers, where the constraint rows are the same and its forces inside "
                        "the friction pyramids)")
    s.add_argument("--quiet", action="store_true", help="print only the summary line")


def _check_arguments(c: argparse.ArgumentParser) -> None:
    c.add_argument("result", help="result file (quadruped-gui/result@1)")
    c.add_argument("--tol", type=float, default=None, help="largest allowed violation (default 1e-6)")


def _gui(args) -> int:
    # Imported here so that solve and check run where tkinter is missing (headless).
    from ..app import run
    return run(args)


def _commands() -> dict:
    """name -> (help, add_arguments, run): the two are ``"module:function"`` names, the
    module relative to the package, imported only when that command runs (so that
    ``--help`` and each command load only what they use).  ``add_arguments(parser)``
    adds the command's arguments, ``run(args)`` returns the exit code.  A new command is
    one entry here; its code lives in its own module."""
    return {
        "solve": ("solve a scenario file", "cli:_solve_arguments", "cli:_solve"),
        "check": ("re-evaluate a result file's constraints and fidelity", "cli:_check_arguments", "cli:_check"),
        "gui": ("open the application window (the default)", "gui.arguments:gui_arguments", "cli:_gui"),
        "export": ("write a result's plan as CSV, sampled in time", "outputs.export:add_arguments",
                   "outputs.export:run"),
        "plot": ("draw a result's timeline (forces, friction, angles, fidelity) to png/svg/pdf",
                 "outputs.timeline:add_arguments", "outputs.timeline:run"),
        "animate": ("render a result's replay to an animated GIF, no display needed",
                    "outputs.animate:add_arguments", "outputs.animate:run"),
        "sweep": ("solve every candidate of a study file, locally or on a Dask cluster",
                  "studies.sweep:add_arguments", "studies.sweep:run"),
        "robots": ("list the robots a scenario can name, or print one's numbers (--json: as a scenario's model)",
                   "model.library_command:add_arguments", "model.library_command:run"),
        "search": ("search the gait (move type per cycle, gait period) for the best plan",
                   "studies.gait_search:add_arguments", "studies.gait_search:run"),
        "import-robot": ("write a robot file from a URDF or MJCF (mass, inertia, legs, standing pose)",
                         "files.robot_import:add_arguments", "files.robot_import:run"),
    }


def _load(name: str):
    """The function named ``"module:function"`` (module relative to the package)."""
    module, function = name.split(":")
    return getattr(importlib.import_module(f"{__package__.rpartition('.')[0]}.{module}"), function)


def _parser(commands: dict, chosen: str | None) -> argparse.ArgumentParser:
    """The parser: every command with its help line, and the arguments of ``chosen``
    only (the others' modules are not imported)."""
    p = _Parser(prog="quadruped-gui", description="Design, optimise and replay quadruped motions.")
    p.add_argument("--version", action="version", version=f"quadruped-gui {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    for name, (help_, add_arguments, _run) in commands.items():
        parser = sub.add_parser(name, help=help_)
        if name == chosen:
            _load(add_arguments)(parser)
    return p


def _load_kernels() -> None:
    """The solver's compiled kernels, loaded before the solve; the first time after
    installing they are compiled (about half a minute), which is said first."""
    from ..nlp import kernels
    if kernels.needs_compiling():
        print("compiling the solver's kernels once (about half a minute; later solves load them at once)",
              file=sys.stderr, flush=True)
    kernels.activate()


def _solve(args) -> int:
    from ..files import solver_settings
    from ..files.results import load_result, save_result
    from ..files.scenario import load_scenario
    from ..trajopt import solve, solve_options

    scenario = load_scenario(args.scenario)
    settings = solver_settings.settings_from_arguments(args, scenario.extra.get("solver"))
    options = solve_options(settings, objective=args.objective)
    previous = load_result(args.warm_start) if args.warm_start else None
    t = scenario.timing
    print(f"{scenario.name}: {t.n_knots} knots, dt {t.dt:g} s, {t.n_cycles} cycles × "
          f"{t.slots_per_cycle} slots; hessian {options.hessian}, transcription {options.transcription}"
          + (f", linear solver {options.linear_solver}" if options.linear_solver != "mumps" else "")
          + (f"; warm start from {args.warm_start}" if args.warm_start else ""), flush=True)
    old_objective = (previous.get("options") or {}).get("objective") if previous else None
    if old_objective in ("regularised", "zero") and old_objective != options.objective:
        # measured: from either objective's plan onto the other, warm took 1.1 to 19 times as
        # long as cold on the examples (BENCHMARKS.md, "Other solver settings")
        print(f"note: {args.warm_start} was solved for the {old_objective} objective; a warm start from it "
              f"onto the {options.objective} objective is usually slower than a cold solve", flush=True)
    _load_kernels()
    t0 = time.perf_counter()

    def progress(k, inf_pr, inf_du):
        if not args.quiet:
            print(f"  iter {k:4d}  primal inf {inf_pr:9.2e}  dual inf {inf_du:9.2e}  "
                  f"{time.perf_counter() - t0:7.2f} s", flush=True)

    try:
        result = solve(scenario, options, progress=progress, warm_start=previous)
    except KeyboardInterrupt:  # pragma: no cover - interactive
        print("cancelled", file=sys.stderr)
        return EXIT_FAIL
    if args.out:
        save_result(args.out, scenario, result, options)
    worst = max(result.violations, key=result.violations.get)
    ipopt = f"IPOPT {result.ipopt_status}" + ("" if result.converged else f": {result.ipopt_message}")
    print(f"{scenario.name}: {result.status} ({ipopt}) "
          f"in {result.iterations} iterations, {result.solve_seconds:.2f} s through {result.ipopt_binding}"
          + (f" ({result.ipopt_fallback})" if result.ipopt_fallback else "") + "; largest violation "
          f"{result.violations[worst]:.1e} ({worst})" + (f"; wrote {args.out}" if args.out else ""))
    if not result.converged:
        print(result.message, file=sys.stderr)
    return EXIT_OK if result.converged else EXIT_FAIL


def _check(args) -> int:
    from ..files.results import load_result
    from ..verify.check import DEFAULT_TOL, check_result

    d = load_result(args.result)
    tol = DEFAULT_TOL if args.tol is None else args.tol
    if not tol > 0:
        raise InputError(f"--tol: must be positive, got {tol}")
    report = check_result(d, tol=tol)
    print(f"{d.get('name', '?')}: status {d.get('status')}, {len(d['arrays']['t'])} knots")
    for line in report.lines():
        print(line)
    print(report.verdict())
    for line in report.limits_lines():  # its own verdict: the exit code is the constraints'
        print(line)
    return EXIT_OK if report.passed else EXIT_FAIL


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    commands = _commands()
    if not argv or (argv[0] not in commands and argv[0] not in ("-h", "--help", "--version")):
        argv = ["gui", *argv]  # no command: the window, with the window's arguments
    args = _parser(commands, argv[0] if argv[0] in commands else None).parse_args(argv)
    try:
        return _load(commands[args.command][2])(args)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
