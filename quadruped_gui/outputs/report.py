"""The solve report of a result, display-free: what the window shows after a solve or on
opening a result.  The constraint and fidelity lines are ``check``'s own
(``check.CheckReport.lines``), so the window and ``quadruped-gui check`` show the same
numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..verify.check import DEFAULT_TOL, CheckReport, check_result
from ..scene.sampler import transcription_of, validated

CONVERGED = ("optimal", "acceptable")
NOT_CONVERGED_MARK = "DID NOT CONVERGE"


@dataclass
class SolveReport:
    """A result's solve summary with ``check``'s re-evaluation (``check``).

    ``objective`` and ``solve_seconds`` are None when the file does not record them;
    ``worst_position`` = (step, metres), ``worst_rotation`` = (step, degrees) of the
    fidelity against RK4.
    """

    name: str
    status: str
    converged: bool
    ipopt_status: object
    ipopt_message: str
    outcome: str
    iterations: int | None
    objective: float | None
    solve_seconds: float | None
    transcription: str
    check: CheckReport
    times: object = None  # (K,) knot times, s

    @property
    def violations(self) -> dict:
        """Largest violation of each constraint group (check's figures)."""
        return self.check.violations

    @property
    def worst_position(self) -> tuple[int, float]:
        k = int(self.check.pos_defect.argmax())
        return k, float(self.check.pos_defect[k])

    @property
    def worst_rotation(self) -> tuple[int, float]:
        k = int(self.check.rot_defect_deg.argmax())
        return k, float(self.check.rot_defect_deg[k])

    def header_lines(self) -> list[str]:
        """Outcome, solver figures and, when not converged, the marking and IPOPT's message."""
        lines = []
        if not self.converged:
            lines.append(f"{NOT_CONVERGED_MARK}: status {self.status}; the plan below is not a solution")
        lines.append(self.outcome)
        it = "?" if self.iterations is None else str(self.iterations)
        obj = "not recorded" if self.objective is None else f"{self.objective:.6g}"
        took = "not recorded" if self.solve_seconds is None else f"{self.solve_seconds:.2f} s"
        lines.append(f"iterations {it}   objective {obj}   solver time {took}   "
                     f"transcription {self.transcription}")
        if not self.converged:
            lines.append(f"IPOPT {self.ipopt_status}: {self.ipopt_message or '(no message)'}")
        return lines

    def where_line(self) -> str:
        """When in the motion the worst fidelity steps are (step k runs t_k → t_{k+1})."""
        t = self.times
        (kp, _), (kr, _) = self.worst_position, self.worst_rotation
        return (f"worst steps: position at t {t[kp]:.3f}–{t[kp + 1]:.3f} s, "
                f"rotation at t {t[kr]:.3f}–{t[kr + 1]:.3f} s")

    def lines(self) -> list[str]:
        """The whole report: header, then check's table and fidelity line, when the worst
        steps are, and check's verdict; then, for a robot with legs, the robot limits and
        their own verdict."""
        return (self.header_lines() + self.check.lines() + [self.where_line(), self.check.verdict()]
                + self.check.limits_lines())

    def text(self) -> str:
        return "\n".join(self.lines())


def _number(d: dict, key: str):
    v = d.get(key)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def solve_report(result: dict, tol: float = DEFAULT_TOL, check: CheckReport | None = None) -> SolveReport:
    """The report of a result dict (validated or not; ``InputError`` if malformed).
    ``check`` may be passed when already computed (``check.check_result``)."""
    from ..files.results import outcome_text

    d = validated(result)
    rep = check if check is not None else check_result(d, tol=tol)
    status = str(d.get("status", "failed"))
    it = d.get("iterations")
    return SolveReport(name=str(d.get("name", "?")), status=status, converged=status in CONVERGED,
                       ipopt_status=d.get("ipopt_status", "?"), ipopt_message=str(d.get("ipopt_message") or ""),
                       outcome=outcome_text(d), iterations=int(it) if isinstance(it, int) else None,
                       objective=_number(d, "objective"), solve_seconds=_number(d, "solve_seconds"),
                       transcription=transcription_of(d), check=rep, times=d["arrays"]["t"])
