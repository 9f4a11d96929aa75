"""Display-free logic of the window: app state, field parsing, outcome messages, replay.

Nothing here imports tkinter, so it is tested without a screen.

App state (decides which buttons are enabled)::

    IDLE ──START──▶ SOLVING ──Cancel──▶ CANCELLING
      ▲               │ done/error          │ done/error
      └── DONE ◀──────┴─────────────────────┘

``DONE`` is ``IDLE`` after at least one solve ended (its outcome message is shown).
"""

from __future__ import annotations

import enum
import math
import time
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..schedule.gait import Timing, offered_cycle_periods, offered_dts, offered_gait_periods
from ..model.fields import check_number, number_from_text
from ..scene.sampler import PlanSamples, sample_knots, sample_plan, swing_height_of, validated
from ..srbd import P
from ..files.results import CONVERGED, outcome_text, result_converged  # noqa: F401

SPEEDS = {"very slow": 0.1, "slow": 0.5, "normal": 1.0, "fast": 2.0, "very fast": 5.0}


class AppState(enum.Enum):
    IDLE = "idle"
    SOLVING = "solving"
    CANCELLING = "cancelling"
    DONE = "done"


class Controls(NamedTuple):
    """Which actions are enabled."""

    start: bool
    cancel: bool
    show: bool
    save_result: bool


def controls_for(state: AppState, has_trajectory: bool) -> Controls:
    """Enabled actions in ``state``; replay and saving need a trajectory, and work while
    a new solve runs (the shown trajectory is the previous one)."""
    busy = state in (AppState.SOLVING, AppState.CANCELLING)
    return Controls(start=not busy, cancel=state is AppState.SOLVING,
                    show=has_trajectory, save_result=has_trajectory)


class SolveSession:
    """The solve part of the app state: follows START, Cancel and the worker's messages
    (``("iter", k, inf_pr, inf_du)``, ``("note", text)``, ``("done", result_dict)``,
    ``("error", text)``)."""

    def __init__(self, clock=time.monotonic):
        self.state = AppState.IDLE
        self.clock = clock
        self.started_at = 0.0
        self.iteration = 0
        self.inf_pr = math.nan
        self.inf_du = math.nan
        self.history: list[tuple[int, float, float, float]] = []  # (k, inf_pr, inf_du, elapsed s)
        self.outcome = ""
        #: what the solver is doing before its first iteration, when it says (``("note", text)``)
        self.note = ""
        self.result: dict | None = None  # the last accepted (converged) result

    def start(self) -> None:
        if self.state in (AppState.SOLVING, AppState.CANCELLING):
            raise RuntimeError("a solve is already running")
        self.state = AppState.SOLVING
        self.started_at = self.clock()
        self.iteration = 0
        self.inf_pr = self.inf_du = math.nan
        self.history = []
        self.outcome = ""
        self.note = ""

    def cancel(self) -> bool:
        """Ask to stop; True when a stop request must be sent to the worker."""
        if self.state is AppState.SOLVING:
            self.state = AppState.CANCELLING
            return True
        return False

    @property
    def elapsed(self) -> float:
        return self.clock() - self.started_at

    def progress_text(self) -> str:
        if self.state is AppState.SOLVING or self.state is AppState.CANCELLING:
            head = "cancelling…" if self.state is AppState.CANCELLING else "solving…"
            if self.iteration == 0 and math.isnan(self.inf_pr):
                return f"{head} {self.note or 'setting up the problem'} · {self.elapsed:.1f} s"
            return (f"{head} iteration {self.iteration} · primal infeasibility {self.inf_pr:.2e} · "
                    f"dual {self.inf_du:.2e} · {self.elapsed:.1f} s")
        return ""

    def handle(self, message: tuple) -> str | None:
        """Apply one worker message; returns "accepted" when a new trajectory came,
        "rejected" when the solve ended without one, else None."""
        kind = message[0]
        if kind == "iter":
            _, k, inf_pr, inf_du = message
            self.iteration, self.inf_pr, self.inf_du = int(k), float(inf_pr), float(inf_du)
            self.history.append((self.iteration, self.inf_pr, self.inf_du, self.elapsed))
            return None
        if kind == "note":
            self.note = str(message[1])
            return None
        if self.state not in (AppState.SOLVING, AppState.CANCELLING):
            return None  # a stale message of a solve already ended
        if kind == "done":
            result = message[1]
            self.state = AppState.DONE
            self.outcome = outcome_text(result)
            if result_converged(result):
                self.result = result
                return "accepted"
            if self.result is not None:
                self.outcome += " The previous trajectory is kept."
            return "rejected"
        if kind == "error":
            self.state = AppState.DONE
            self.outcome = f"The solve failed: {message[1]}"
            if self.result is not None:
                self.outcome += " The previous trajectory is kept."
            return "rejected"
        raise ValueError(f"unknown worker message {kind!r}")


# --------------------------------------------------------------------------------------
# Field parsing.


def parse_number(label: str, text: str, *, lo: float | None = None, hi: float | None = None,
                 positive: bool = False) -> float:
    """A finite float from an entry's text, else ``InputError`` saying why."""
    return check_number(label, number_from_text(label, text), lo=lo, hi=hi, positive=positive)


def fmt(x: float) -> str:
    """Short text of a float for an entry (round-trips to 10 significant digits)."""
    return f"{float(x):.10g}"


# --------------------------------------------------------------------------------------
# Trajectories and replay.


class Trajectory:
    """A solved motion to replay: knot times ``t`` (K,) s, states ``x`` (K, 25), contacts
    ``contact`` (K, 4) bool, from a result dict (``"quadruped-gui/result@1"``)."""

    def __init__(self, t, x, contact, result: dict | None = None):
        self.t = np.asarray(t, dtype=float)
        self.x = np.asarray(x, dtype=float)
        self.contact = np.asarray(contact, dtype=bool)
        self.result = result
        if self.t.ndim != 1 or self.x.shape != (len(self.t), 25) or self.contact.shape != (len(self.t), 4):
            raise InputError(f"result: expected t (K,), x (K, 25) and contact (K, 4); got "
                             f"{self.t.shape}, {self.x.shape}, {self.contact.shape}")
        if len(self.t) < 2:
            raise InputError("result: a trajectory needs at least two knots")
        #: Feet between knots along smooth arcs (``swing.swing_arc``) when the plan was
        #: solved with a swing height; else straight lines.
        self.swing_arcs = swing_height_of(result) > 0.0
        self._plan = None  # the result validated, or False when it is not a full result

    @classmethod
    def from_result(cls, result: dict) -> "Trajectory":
        try:
            return cls(result["t"], result["x"], result["contact"], result)
        except KeyError as e:
            raise InputError(f"result: missing {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise InputError(f"result: malformed trajectory ({e})") from None

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def samples(self, times) -> PlanSamples:
        """The plan at ``times`` (s, clamped) by ``scene.sampler``: a full result by its
        own step rule (``sample_plan``, the samples the overlays, timeline, CSV and GIF
        use), knots alone by the Euler rule (``sample_knots``)."""
        if self._plan is None:
            try:
                self._plan = validated(self.result)
            except Exception:  # InputError, or a malformed dict: the knots are what there is
                self._plan = False
        if self._plan is not False:
            return sample_plan(self._plan, times)
        return sample_knots(self.t, self.x, self.contact, times, self.swing_arcs)

    def sample(self, time_s: float):
        """State at ``time_s`` (clamped): position (3,), quat (4,), feet (4, 3) world, and
        contacts (4,), from ``samples``: at a knot, that knot's; between knots, those of
        the step (the legs that push through it)."""
        s = self.samples([time_s])
        return s.p[0], s.q[0], s.feet[0], s.contact[0]

    def com_path(self) -> np.ndarray:
        return self.x[:, P].copy()


class ReplayClock:
    """Wall-clock replay time: motion time = start + speed · (wall − wall0), paused or
    playing, clamped to ``[0, duration]``."""

    def __init__(self, duration: float, speed: float = 1.0, clock=time.perf_counter):
        self.duration = float(duration)
        self.speed = float(speed)
        self.clock = clock
        self._t0 = 0.0       # motion time at _wall0
        self._wall0 = clock()
        self.playing = False

    def time(self) -> float:
        if not self.playing:
            return self._t0
        return min(self.duration, self._t0 + self.speed * (self.clock() - self._wall0))

    @property
    def finished(self) -> bool:
        return self.time() >= self.duration - 1e-12

    def play(self, from_time: float | None = None) -> None:
        t = self.time() if from_time is None else from_time
        if from_time is None and t >= self.duration - 1e-12:
            t = 0.0  # replay from the start
        self._t0 = min(max(float(t), 0.0), self.duration)
        self._wall0 = self.clock()
        self.playing = True

    def pause(self) -> None:
        self._t0 = self.time()
        self.playing = False

    def seek(self, t: float) -> None:
        self._t0 = min(max(float(t), 0.0), self.duration)
        self._wall0 = self.clock()

    def set_speed(self, speed: float) -> None:
        self._t0 = self.time()
        self._wall0 = self.clock()
        self.speed = float(speed)


# --------------------------------------------------------------------------------------
# Timing choices.


def _nearest(values: list[float], current: float) -> float:
    return min(values, key=lambda v: (abs(math.log(v / current)), -v))


def cascade_timing(total: float, cycle: float, gait: float, dt: float):
    """The timing nearest to the requested one that divides evenly, and the values to
    offer: returns ``(Timing, {"cycle": [...], "gait": [...], "dt": [...]})``.

    The total time is kept; each later choice keeps its value when it still divides the
    one before it, else takes the nearest value that does.
    """
    cycles = offered_cycle_periods(total)
    if not cycles:
        raise InputError(f"total time: no cycle period divides {total:g} s")
    cycle = cycle if cycle in cycles else _nearest(cycles, cycle)
    gaits = offered_gait_periods(cycle)
    gait = gait if gait in gaits else _nearest(gaits, gait)
    dts = offered_dts(gait)
    if not dts:
        raise InputError(f"gait period: no time step divides {gait:g} s")
    dt = dt if dt in dts else _nearest(dts, dt)
    return Timing(total, cycle, gait, dt), {"cycle": cycles, "gait": gaits, "dt": dts}
