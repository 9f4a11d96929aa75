"""The timeline of a plan: stacked strips over one shared time axis, on a plain
``matplotlib.figure.Figure`` (no pyplot), so it renders headless with Agg and embeds in
Tk with ``FigureCanvasTkAgg``.

Strips (``STRIPS``, top to bottom): the contact schedule per leg in the grid's slots,
the normal force per foot (N, and × body weight on the right), friction use per foot in
contact, for a robot with legs the torque use per leg in stance (each leg's largest
``|τ| / limit`` over its joints, ``joints.plan_joints``; shown only for a model with legs),
base height (and the terrain under the CoM), roll / pitch / yaw, CoM speed, and the per-step fidelity against
an accurate (RK4) integration of the step's forces (``check.step_defects``).

Friction use is ``max(|f_x|, |f_y|) / (μ f_z)``: the linearised pyramid of the problem
bounds each tangential component by ``μ f_z``, so 1 is on the pyramid's face.

The replay cursor is one vertical line per strip, animated (left out of full draws).
A full draw captures the background; ``blit()`` then restores it and draws only the
cursor, copying to the screen just the columns the cursor left and entered::

    tl = Timeline(result)                      # figure in tl.figure
    canvas = FigureCanvasTkAgg(tl.figure, master)
    canvas.draw()                              # full draw (captures the background)
    tl.set_cursor(t); tl.blit()                # each replay frame
    tl.time_at(event.x)                        # click / drag → replay time (s)
    tl.readout(tl.time_at(event.x))            # hover text
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..errors import InputError
from ..scene.sampler import sample_plan, validated
from ..scene.scene3d import AXIS_COLOURS, LEG_COLOURS
from ..srbd import LEGS, N_LEGS
from . import joints as _joints

if TYPE_CHECKING:  # matplotlib is loaded where a timeline is drawn, not by importing this module
    from matplotlib.figure import Figure

STRIPS = {
    "contact": "contact",
    "force": "normal force",
    "friction": "friction use",
    "torque": "torque / limit",
    "height": "base height",
    "angles": "roll / pitch / yaw",
    "speed": "CoM speed",
    "fidelity": "fidelity per step",
}
DEFAULT_STRIPS = tuple(STRIPS)
#: Strips a plan shows only when its model has legs (``model.robot``).
LEGS_STRIPS = ("torque",)
_HEIGHT_RATIO = {"contact": 0.8}
# The figure's height beyond its strips' plots (px at 100 dpi): the top margin, the time
# axis (ticks and label) at the bottom, and the gap between two strips.
FIGURE_TOP_PX, FIGURE_BOTTOM_PX, STRIP_GAP_PX = 12, 46, 22


def figure_height_for(strips: Sequence[str], plot_px: float, dpi: float = 100.0) -> int:
    """The figure height (px) that gives each of ``strips`` at least ``plot_px`` of plot
    height (the contact strip is the shortest, at its height ratio)."""
    ratios = [_HEIGHT_RATIO.get(s, 1.0) for s in strips] or [1.0]
    scale = dpi / 100.0
    plots = plot_px / min(ratios) * sum(ratios)
    return int(math.ceil(plots + (FIGURE_TOP_PX + FIGURE_BOTTOM_PX + STRIP_GAP_PX * (len(ratios) - 1)) * scale))
CURSOR_COLOUR = "#111111"
GROUND_COLOUR = "#cfd8c4"  # the terrain, as the 3D view fills it
GROUND_EDGE = "#7d8a70"
GAP_COLOUR = "#3a3a3a"
# A foot in contact bearing less than this carries no load: its friction use (the
# solver's tangential noise over ~0 N, e.g. 1.08) is not drawn, as out of contact.
UNLOADED_N = 0.5  # N (what the readout rounds to "0 N")
UNLOADED_BW = 0.005  # of the body weight
FORMATS = (".png", ".svg", ".pdf")


@dataclass
class TimelineData:
    """Everything the strips show, computed once from a result.

    ``t`` (N,) s fine samples with ``p``, ``v`` (N, 3), ``euler`` (N, 3) (yaw, pitch,
    roll) deg; ``tk`` (K,) knot times; per step (K−1,): ``fn`` (K−1, 4) normal force N,
    ``friction`` (K−1, 4) use (NaN out of contact), ``contact`` (K−1, 4) bool; ``slots``
    (4, S) bool contact grid with ``slot_time`` s per slot and ``slots_per_cycle``;
    ``weight`` N, ``mu``; ``fidelity`` {position m, rotation_deg, rate rad/s} (K−1,) or None;
    for a model with legs ``joints`` (``joints.PlanJoints`` at ``t``) and ``torque_use`` (N, 4)
    each leg's largest ``|τ| / limit`` over its joints (NaN out of contact), else None.
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    euler: np.ndarray
    tk: np.ndarray
    fn: np.ndarray
    friction: np.ndarray
    contact: np.ndarray
    slots: np.ndarray
    slot_time: float
    slots_per_cycle: int
    weight: float
    mu: float
    fidelity: dict | None
    result: dict | None = None
    joints: object = None
    torque_use: np.ndarray | None = None
    ground: np.ndarray | None = None  # (N,) m: the terrain's height under the CoM at t (None: flat)
    gap: np.ndarray | None = None  # (N,) bool: the CoM is over a gap at t

    @classmethod
    def from_result(cls, result: dict, fidelity: dict | None | bool = None) -> "TimelineData":
        """``fidelity``: precomputed ``check.step_defects`` output, None to compute it, or
        False to leave it out."""
        d = validated(result)
        a = d["arrays"]
        tk, u, contact = a["t"], a["u"], a["contact"]
        K = len(tk)
        m = max(1, min(8, 4000 // (K - 1)))
        s = sample_plan(d, np.linspace(tk[0], tk[-1], (K - 1) * m + 1))
        f = u.reshape(K - 1, N_LEGS, 3)
        mu = float(d["model"]["friction"])
        fn = f[:, :, 2]
        ft = np.maximum(np.abs(f[:, :, 0]), np.abs(f[:, :, 1]))
        c = contact[:-1]
        weight = float(d["model"]["mass"]) * float(d["model"]["gravity"])
        loaded = c & (fn >= max(UNLOADED_N, UNLOADED_BW * weight))
        with np.errstate(divide="ignore", invalid="ignore"):  # tangential solver noise over ~0 N
            use = np.where(loaded, ft / (mu * fn), np.nan)
        slots, slot_time, per_cycle = _slots(d, c)
        if fidelity is None:
            from ..verify.check import step_defects
            fidelity = step_defects(d)
        robot = _joints.robot_of(d)
        plan_joints = torque_use = None
        if robot is not None:
            plan_joints = _joints.samples_joints(robot, s)
            torque_use = np.where(s.contact, plan_joints.ratio, np.nan)
        terrain = getattr(d.get("scenario_obj"), "terrain", None)
        ground = gap = None
        if terrain is not None and not terrain.is_flat:
            ground = terrain.height(s.p[:, 0], s.p[:, 1])
            gap = _over_gap(terrain, s.p[:, 0], s.p[:, 1])
        return cls(t=s.t, p=s.p, v=s.v, euler=s.euler_zyx_deg, tk=tk, fn=fn, friction=use, contact=c,
                   slots=slots, slot_time=slot_time, slots_per_cycle=per_cycle,
                   weight=weight, mu=mu,
                   fidelity=fidelity or None, result=d, joints=plan_joints, torque_use=torque_use,
                   ground=ground, gap=gap)

    @property
    def has_legs(self) -> bool:
        """The model has legs: the torque strip can be shown."""
        return self.joints is not None

    def step_at(self, t: float) -> int:
        """Index of the step containing ``t`` (the last step at the final time)."""
        return int(np.clip(np.searchsorted(self.tk, t + 1e-9, side="right") - 1, 0, len(self.tk) - 2))


def _over_gap(terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(N,) bool: the points lie over a gap or its blended rim (within edge_smoothing / 2)."""
    e = 0.5 * terrain.edge_smoothing
    out = np.zeros(np.shape(x), bool)
    for f in terrain.features:
        if f.kind == "gap":
            u, v = f.local(x, y)
            out |= (u >= -e) & (u <= f.length + e) & (np.abs(v) <= f.half_width + e)
    return out


def _slots(d: dict, step_contact: np.ndarray) -> tuple[np.ndarray, float, int]:
    """The contact grid (4, S) in the scenario's own slots, when it is the plan's;
    otherwise one slot per step."""
    scn = d.get("scenario_obj")
    tk = d["arrays"]["t"]
    if scn is not None:
        timing = scn.timing
        if timing.n_knots == len(tk) and np.array_equal(scn.grid.knot_contacts()[:-1], step_contact):
            return scn.grid.cells.astype(bool), float(timing.gait_period), int(timing.slots_per_cycle)
    return step_contact.T.copy(), float(tk[1] - tk[0]), 0


class Timeline:
    """The timeline figure of a result, with a replay cursor.

    ``strips``: names from ``STRIPS`` to show, in that order. ``figure``: draw into this
    one (e.g. the window's), else a new ``Figure`` of ``size_px`` at ``dpi`` with an
    Agg canvas. ``fidelity``: precomputed ``check.step_defects`` (e.g. from a worker
    thread), None to compute it now if the fidelity strip is shown, False to compute it
    only when that strip is first shown.
    """

    def __init__(self, result: dict, strips: Sequence[str] = DEFAULT_STRIPS, figure: Figure | None = None,
                 size_px: tuple[int, int] | None = None, dpi: float = 100.0,
                 fidelity: dict | None | bool = None, data: TimelineData | None = None):
        strips = self._checked(strips)
        if data is None:
            need_fid = fidelity if fidelity is not None else (None if "fidelity" in strips else False)
            data = TimelineData.from_result(result, need_fid)
        self.data = data
        if figure is None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure
            w, h = size_px or (1000, int(90 + 130 * len(strips)))
            figure = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
            FigureCanvasAgg(figure)
        self.figure = figure
        self.figure.set_layout_engine("constrained")
        self.axes: dict[str, object] = {}
        self._cursors: list = []
        self._cursor_t: float | None = None
        self._cursor_px: float | None = None
        self._background = None
        self._saving = False
        self._cid = self.figure.canvas.mpl_connect("draw_event", self._on_draw)
        self.strips: tuple[str, ...] = ()
        self.set_strips(strips)

    def close(self) -> None:
        """Stop listening to the figure's draws (before another timeline takes the figure)."""
        if self._cid is not None:
            self.figure.canvas.mpl_disconnect(self._cid)
            self._cid = None
        self._background = None

    # Strips ---------------------------------------------------------------------------
    @staticmethod
    def _checked(strips) -> tuple[str, ...]:
        strips = tuple(strips)
        bad = [s for s in strips if s not in STRIPS]
        if bad:
            raise InputError(f"strips: unknown {', '.join(map(repr, bad))}; expected some of {', '.join(STRIPS)}")
        if not strips:
            raise InputError("strips: choose at least one")
        return tuple(s for s in STRIPS if s in strips)

    def set_strips(self, strips: Sequence[str]) -> None:
        """Show these strips (in ``STRIPS`` order) and rebuild the figure; a full draw is
        needed afterwards (``figure.canvas.draw_idle()``).  The strips of a robot with legs
        (``LEGS_STRIPS``) are left out for a model without legs."""
        strips = self._checked(strips)
        if not self.data.has_legs:
            shown = tuple(s for s in strips if s not in LEGS_STRIPS)
            if not shown:
                raise InputError(f"strips: {', '.join(strips)} needs a robot with legs (model.robot); "
                                 "this plan's model has none")
            strips = shown
        if "fidelity" in strips and self.data.fidelity is None:
            from ..verify.check import step_defects
            self.data.fidelity = step_defects(self.data.result)
        self.strips = strips
        fig = self.figure
        fig.clear()
        ratios = [_HEIGHT_RATIO.get(s, 1.0) for s in strips]
        axs = fig.subplots(len(strips), 1, sharex=True, squeeze=False,
                           gridspec_kw={"height_ratios": ratios})[:, 0]
        self.axes = dict(zip(strips, axs))
        d = self.data
        for name, ax in self.axes.items():
            getattr(self, f"_draw_{name}")(ax)
            ax.grid(True, axis="x", color="#dddddd", lw=0.6)
            ax.tick_params(labelsize=8)
            ax.set_xlim(d.tk[0], d.tk[-1])
        axs[-1].set_xlabel("time (s)", fontsize=9)
        # Constrained layout's pads in pixels, so that the margins match figure_height_for.
        fig.get_layout_engine().set(h_pad=2 / 72, hspace=0.0, w_pad=2 / 72)
        self._cursors = [ax.axvline(0.0, color=CURSOR_COLOUR, lw=1.3, animated=True, visible=False)
                         for ax in axs]
        self._background = None
        if self._cursor_t is not None:
            self.set_cursor(self._cursor_t)

    def _ylabel(self, ax, text):
        ax.set_ylabel(text, fontsize=8.5)

    def _draw_contact(self, ax):
        d = self.data
        n_slots = d.slots.shape[1]
        for i, leg in enumerate(LEGS):
            on = np.flatnonzero(d.slots[i])
            # Runs of contact slots as single bars, each slot outlined as in the grid.
            ax.broken_barh([(j * d.slot_time, d.slot_time) for j in on], (i - 0.4, 0.8),
                           facecolors=LEG_COLOURS[leg], edgecolors="white", linewidth=0.6)
        edges = np.arange(n_slots + 1) * d.slot_time
        for j, e in enumerate(edges):
            cycle = d.slots_per_cycle and j % d.slots_per_cycle == 0
            ax.axvline(e, color="#888888" if cycle else "#dddddd", lw=0.9 if cycle else 0.5, zorder=0)
        ax.set_ylim(N_LEGS - 0.5, -0.5)
        ax.set_yticks(range(N_LEGS), LEGS)
        for lbl, leg in zip(ax.get_yticklabels(), LEGS):
            lbl.set_color(LEG_COLOURS[leg])
            lbl.set_fontweight("bold")
        ax.tick_params(axis="y", length=0)
        self._ylabel(ax, "contact")

    def _per_leg_legend(self, ax):
        """Leg colours: the contact strip's coloured leg names say them; without that strip,
        a legend on the first per-leg strip."""
        if "contact" in self.strips or ax is not self._first_per_leg():
            return
        ax.legend(loc="upper right", fontsize=7.5, ncol=4, frameon=True, framealpha=0.8,
                  handlelength=1.2, columnspacing=0.9, borderpad=0.3)

    def _first_per_leg(self):
        for name in ("force", "friction", "torque"):
            if name in self.axes:
                return self.axes[name]
        return None

    def _draw_force(self, ax):
        d = self.data
        for i, leg in enumerate(LEGS):
            ax.stairs(d.fn[:, i], d.tk, color=LEG_COLOURS[leg], lw=1.2, label=leg, baseline=None)
        w = d.weight
        ax.set_ylim(bottom=min(0.0, float(np.nanmin(d.fn)) * 1.05), top=max(1.0, float(np.nanmax(d.fn))) * 1.3)
        sec = ax.secondary_yaxis("right", functions=(lambda f: f / w, lambda b: b * w))
        sec.set_ylabel("× m g", fontsize=8.5)
        sec.tick_params(labelsize=8)
        self._per_leg_legend(ax)
        self._ylabel(ax, "f_z (N)")

    def _draw_friction(self, ax):
        d = self.data
        for i, leg in enumerate(LEGS):
            ax.stairs(d.friction[:, i], d.tk, color=LEG_COLOURS[leg], lw=1.2, label=leg, baseline=None)
        self._limit_strip(ax, d.friction, "pyramid face ", "|f_t| / μ f_z")

    def _draw_torque(self, ax):
        d = self.data
        for i, leg in enumerate(LEGS):
            ax.plot(d.t, d.torque_use[:, i], color=LEG_COLOURS[leg], lw=1.2, label=leg)
        self._limit_strip(ax, d.torque_use, "motor limit ", "|τ| / limit")

    def _limit_strip(self, ax, ratios, limit_label: str, ylabel: str) -> None:
        """A strip of per-leg ratios to a limit: the dashed limit at 1 with its label, the axis
        from 0 to a little above the largest ratio (at least 1.15), the legend and label."""
        ax.axhline(1.0, color="#c62828", lw=1.0, ls="--")
        ax.text(1.0, 1.0, limit_label, transform=ax.get_yaxis_transform(), ha="right", va="bottom",
                fontsize=7.5, color="#c62828")
        top = float(np.nanmax(ratios)) if np.any(np.isfinite(ratios)) else 1.0
        ax.set_ylim(0.0, max(1.15, top * 1.1))
        self._per_leg_legend(ax)
        self._ylabel(ax, ylabel)

    def _draw_height(self, ax):
        """The CoM's height and, on terrain, the ground under it (filled; the times the
        CoM is over a gap shaded dark, the gap's drop left out of the scale)."""
        d = self.data
        ax.plot(d.t, d.p[:, 2], color="#37474f", lw=1.3, label="CoM")
        if d.ground is not None:
            g = np.where(d.gap, np.nan, d.ground)
            low = min(0.0, float(np.nanmin(g))) if np.isfinite(g).any() else 0.0
            ax.fill_between(d.t, low, g, color=GROUND_COLOUR, alpha=0.6, lw=0, label="terrain under the CoM")
            ax.plot(d.t, g, color=GROUND_EDGE, lw=1.0)
            if d.gap.any():
                ax.fill_between(d.t, 0, 1, where=d.gap, transform=ax.get_xaxis_transform(), color=GAP_COLOUR,
                                alpha=0.35, lw=0, label="over a gap")
            ax.set_ylim(low, max(float(np.max(d.p[:, 2])), float(np.nanmax(g)) if np.isfinite(g).any() else 0) * 1.1
                        + 1e-3)
            ax.legend(loc="lower right", fontsize=7, ncol=3, frameon=False, borderaxespad=0.2)
        self._ylabel(ax, "height (m)")

    def _draw_angles(self, ax):
        d = self.data
        for col, name, colour in ((2, "roll", AXIS_COLOURS[0]), (1, "pitch", AXIS_COLOURS[1]),
                                  (0, "yaw", AXIS_COLOURS[2])):
            ax.plot(d.t, d.euler[:, col], color=colour, lw=1.3, label=name)
        ax.legend(loc="best", fontsize=7.5, ncol=3, framealpha=0.8, handlelength=1.2, borderpad=0.3)
        self._ylabel(ax, "angle (°)")

    def _draw_speed(self, ax):
        d = self.data
        ax.plot(d.t, np.linalg.norm(d.v, axis=1), color="#00838f", lw=1.3)
        ax.set_ylim(bottom=0.0)
        self._ylabel(ax, "speed (m/s)")

    def _draw_fidelity(self, ax):
        d = self.data
        pos = d.fidelity["position"] * 1000.0
        rot = d.fidelity["rotation_deg"]
        ax.stairs(pos, d.tk, color="#6a1b9a", lw=1.2, baseline=None, label="position (mm)")
        ax.set_ylim(0.0, max(float(pos.max()), 1e-6) * 1.3)
        self._ylabel(ax, "position (mm)")
        ax.yaxis.label.set_color("#6a1b9a")
        tw = ax.twinx()
        tw.stairs(rot, d.tk, color="#ef6c00", lw=1.2, baseline=None, label="rotation (°)")
        tw.set_ylim(0.0, max(float(rot.max()), 1e-9) * 1.3)
        tw.set_ylabel("rotation (°)", fontsize=8.5, color="#ef6c00")
        tw.tick_params(labelsize=8)
        kp, kr = int(np.argmax(pos)), int(np.argmax(rot))
        mid = (d.tk[:-1] + d.tk[1:]) / 2.0
        ax.plot([mid[kp]], [pos[kp]], marker="v", color="#6a1b9a", ms=6, ls="none")
        tw.plot([mid[kr]], [rot[kr]], marker="v", color="#ef6c00", ms=6, ls="none")
        ax.text(0.005, 0.96, f"worst: {pos[kp]:.3g} mm at step {kp} (t {d.tk[kp]:.2f} s); "
                f"{rot[kr]:.3g}° at step {kr} (t {d.tk[kr]:.2f} s)", transform=ax.transAxes,
                ha="left", va="top", fontsize=7.5,
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.8})

    # Cursor and blitting --------------------------------------------------------------
    def set_cursor(self, t: float | None) -> None:
        """Put the replay cursor at ``t`` s (None hides it). Changes only the cursor
        artists; show it with ``blit()`` (or any full draw)."""
        self._cursor_t = None if t is None else float(t)
        for line in self._cursors:
            if t is None:
                line.set_visible(False)
            else:
                line.set_xdata([t, t])
                line.set_visible(True)

    def _cursor_x_px(self) -> float | None:
        if self._cursor_t is None or not self._cursors:
            return None
        ax = next(iter(self.axes.values()))
        return float(ax.transData.transform((self._cursor_t, 0.0))[0])

    def _on_draw(self, event) -> None:
        """After a full draw: keep the background (everything but the cursor) and draw the
        cursor on top."""
        if self._saving or event is None:
            return
        canvas = self.figure.canvas
        if event.canvas is not canvas or not hasattr(canvas, "copy_from_bbox"):
            return
        self._background = canvas.copy_from_bbox(self.figure.bbox)
        self._draw_cursors()
        self._cursor_px = self._cursor_x_px()

    def _draw_cursors(self) -> None:
        for ax, line in zip(self.axes.values(), self._cursors):
            if line.get_visible():
                ax.draw_artist(line)

    @property
    def cursor_on_screen(self) -> bool:
        """True when a blit would change nothing: the background is kept and the cursor is
        drawn in the same pixel column as the last time (a slow replay of a long plan)."""
        new = self._cursor_x_px()
        old = self._cursor_px
        return (self._background is not None and new is not None and old is not None
                and round(new) == round(old))

    def blit(self) -> None:
        """Show the cursor where ``set_cursor`` put it: restore the background, draw the
        cursor lines, and copy to the screen only the columns around the old and new
        cursor (a full draw first if there is no background yet)."""
        canvas = self.figure.canvas
        if self._background is None:
            canvas.draw()
            return
        canvas.restore_region(self._background)
        self._draw_cursors()
        new = self._cursor_x_px()
        xs = [x for x in (self._cursor_px, new) if x is not None]
        self._cursor_px = new
        if not xs:
            return
        from matplotlib.transforms import Bbox

        fb = self.figure.bbox
        pad = 4.0
        canvas.blit(Bbox([[max(fb.x0, min(xs) - pad), fb.y0], [min(fb.x1, max(xs) + pad), fb.y1]]))

    # Pointer ----------------------------------------------------------------------------
    def time_at(self, x_pixel: float) -> float | None:
        """Time (s) under a pointer's x in figure pixels from the left edge (matplotlib's
        ``event.x``; a Tk event's x times the canvas's device pixel ratio), clamped to the
        plan; None left or right of the strips. Valid after the figure was drawn once."""
        if not self.axes:
            return None
        ax = next(iter(self.axes.values()))
        bb = ax.get_window_extent()
        if not (bb.x0 - 0.5 <= x_pixel <= bb.x1 + 0.5):
            return None
        t = float(ax.transData.inverted().transform((x_pixel, bb.y0))[0])
        return float(np.clip(t, self.data.tk[0], self.data.tk[-1]))

    def values_at(self, t: float) -> dict:
        """What the strips show at ``t`` s: ``t``, ``step``; per leg dicts ``contact``,
        ``normal_force_N``, ``friction_use`` (None out of contact); ``height_m``,
        ``roll_deg``, ``pitch_deg``, ``yaw_deg``, ``speed_m_s`` (the plan sampled at t by
        its step rule, ``sampler.sample_plan``); and, when known, the step's
        ``position_defect_m`` and ``rotation_defect_deg``; for a model with legs per leg
        ``torque_use`` (its largest ``|τ| / limit`` over its joints, None out of contact) and
        ``torque_joint`` (which joint that is)."""
        d = self.data
        t = float(np.clip(t, d.tk[0], d.tk[-1]))
        k = d.step_at(t)
        s = sample_plan(d.result, [t])
        yaw, pitch, roll = (float(a) for a in s.euler_zyx_deg[0])
        out = {"t": t, "step": k,
               "contact": {leg: bool(d.contact[k, i]) for i, leg in enumerate(LEGS)},
               "normal_force_N": {leg: float(d.fn[k, i]) for i, leg in enumerate(LEGS)},
               "friction_use": {leg: (None if math.isnan(d.friction[k, i]) else float(d.friction[k, i]))
                                for i, leg in enumerate(LEGS)},
               "height_m": float(s.p[0, 2]), "ground_m": self._ground_at(float(s.p[0, 0]), float(s.p[0, 1])),
               "roll_deg": roll, "pitch_deg": pitch, "yaw_deg": yaw,
               "speed_m_s": float(np.linalg.norm(s.v[0]))}
        if d.fidelity is not None:
            out["position_defect_m"] = float(d.fidelity["position"][k])
            out["rotation_defect_deg"] = float(d.fidelity["rotation_deg"][k])
        if d.has_legs:
            j = _joints.samples_joints(_joints.robot_of(d.result), s)
            use = np.abs(j.tau[0]) / j.limit
            out["torque_use"] = {leg: (float(use[i].max()) if s.contact[0, i] else None)
                                 for i, leg in enumerate(LEGS)}
            out["torque_joint"] = {leg: _joints.JOINTS[int(np.argmax(use[i]))] for i, leg in enumerate(LEGS)}
        return out

    def _ground_at(self, x: float, y: float) -> float | None:
        """The terrain's height at (x, y) (None on flat ground or over a gap)."""
        terrain = getattr(self.data.result.get("scenario_obj"), "terrain", None) if self.data.result else None
        if terrain is None or terrain.is_flat or bool(terrain.in_gap(x, y)):
            return None
        return float(terrain.height(x, y))

    def readout(self, t: float | None) -> str:
        """One line for a hover label: the values under the pointer at ``t``."""
        if t is None:
            return ""
        v = self.values_at(t)
        feet = "  ".join(f"{leg} {v['normal_force_N'][leg]:.0f} N" + (
            f" ({v['friction_use'][leg]:.2f})" if v["friction_use"][leg] is not None else "")
            if v["contact"][leg] else f"{leg} swing" for leg in LEGS)
        over = f" ({v['height_m'] - v['ground_m']:.3f} over the ground)" if v.get("ground_m") is not None else ""
        line = (f"t {v['t']:.3f} s (step {v['step']})  {feet}  |  height {v['height_m']:.3f} m{over}  "
                f"roll {v['roll_deg']:.1f}°  pitch {v['pitch_deg']:.1f}°  yaw {v['yaw_deg']:.1f}°  "
                f"speed {v['speed_m_s']:.2f} m/s")
        if "position_defect_m" in v:
            line += f"  |  defect {v['position_defect_m'] * 1000:.2g} mm, {v['rotation_defect_deg']:.2g}°"
        if "torque_use" in v:
            line += "  |  " + torque_words(v)
        return line

    # Output -------------------------------------------------------------------------------
    def save(self, path: str | os.PathLike, show_cursor: bool = True) -> None:
        """Write the figure (png, svg or pdf by the extension) atomically, with the
        cursor if one is set and ``show_cursor``."""
        from ..files.atomic import check_output_path, write_atomic

        fmt = check_output_path(path, "--out", FORMATS)[1:]
        draw_cursor = show_cursor and self._cursor_t is not None
        self._saving = True
        for line in self._cursors:
            line.set_animated(not draw_cursor)
        try:
            write_atomic(path, lambda tmp: self.figure.savefig(tmp, format=fmt, dpi=self.figure.dpi,
                                                               facecolor="white"))
        finally:
            for line in self._cursors:
                line.set_animated(True)
            self._saving = False
            self._background = None  # the saved draw may have left the canvas at another size


def torque_words(v: dict) -> str:
    """``τ/limit LF 0.31 kfe  RH 0.28 kfe`` from ``values_at``'s torque use (legs in stance)."""
    use = [f"{leg} {v['torque_use'][leg]:.2f} {v['torque_joint'][leg]}" for leg in LEGS
           if v["torque_use"][leg] is not None]
    return "τ/limit " + ("  ".join(use) if use else "(no foot in contact)")


# --------------------------------------------------------------------------------------
# Command line: ``quadruped-gui plot RESULT.json --out FILE.png|.svg|.pdf``.


def add_arguments(parser) -> None:
    parser.add_argument("result", help="result file (quadruped-gui/result@1)")
    parser.add_argument("--out", required=True, help="image file: .png, .svg or .pdf")
    parser.add_argument("--strips", default=",".join(DEFAULT_STRIPS),
                        help=f"comma-separated strips to show (default all: {','.join(DEFAULT_STRIPS)})")
    parser.add_argument("--size", default=None, help="figure size in pixels, WIDTHxHEIGHT (default 1000 wide)")
    parser.add_argument("--cursor", type=float, default=None, help="draw the replay cursor at this time (s)")


def parse_size(text: str | None, option: str = "--size") -> tuple[int, int] | None:
    """``"WxH"`` → (W, H) pixels, each 50..10000; None stays None."""
    if text is None:
        return None
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise InputError(f"{option}: expected WIDTHxHEIGHT in pixels, e.g. 1000x600, got {text!r}") from None
    if not (50 <= w <= 10000 and 50 <= h <= 10000):
        raise InputError(f"{option}: width and height must be 50–10000 px, got {text!r}")
    return w, h


def run(args) -> int:
    from ..files.atomic import check_output_path
    from ..files.results import load_result

    check_output_path(args.out, "--out", FORMATS)
    strips = tuple(s.strip() for s in args.strips.split(",") if s.strip())
    try:
        Timeline._checked(strips)
    except InputError as e:
        raise InputError(f"--{e}") from None
    size = parse_size(args.size)
    d = load_result(args.result)
    if args.cursor is not None and not (math.isfinite(args.cursor) and d["arrays"]["t"][0] <= args.cursor
                                        <= d["arrays"]["t"][-1]):
        raise InputError(f"--cursor: must be a time within the plan, 0–{d['arrays']['t'][-1]:g} s")
    try:
        tl = Timeline(d, strips, size_px=size)
    except InputError as e:
        if str(e).startswith("strips:"):
            raise InputError(f"--{e}") from None
        raise
    if args.cursor is not None:
        tl.set_cursor(args.cursor)
    tl.save(args.out)
    print(f"{d.get('name', '?')}: wrote the timeline ({', '.join(tl.strips)}) to {args.out}")
    return 0
