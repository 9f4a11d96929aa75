"""The replay rendered without a display: the same ``scene3d`` primitives the Tk canvas
draws, painted with Pillow, written as an animated GIF.

``render_frame`` paints one picture of a scene (points, primitives, view); it draws
every primitive kind of ``scene3d`` (line, polyline with dash and arrow, point, mark,
text, polygon) with their Tk style options, supersampled for smooth lines.
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from functools import lru_cache
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..errors import InputError
from ..scene.sampler import overlay_state_at, robot_pose_at, validated
from ..scene.terrain_scene import terrain_scene
from ..scene.scene3d import (BACKGROUND, DEFAULT_FORCE_SCALE_BW, OVERLAYS, Primitive, View, fitted_view, force_scale_text, overlay_scene, paint_order, project, robot_scene, static_scene)
from ..srbd import Model

if TYPE_CHECKING:  # PIL is loaded where a frame is drawn, not by importing this module
    from PIL import Image, ImageDraw

DEFAULT_FPS = 25.0
DEFAULT_SIZE = (640, 480)
SUPERSAMPLE = 2
MAX_FRAMES = 2000
PALETTE_COLOURS = 160
TOP_BAND = 34  # px above the fitted view, for the time stamp
BOTTOM_BAND = 22  # px below it, for the force legend
_ARROW = (8.0, 10.0, 3.0)  # Tk's default arrowshape: d1, d2, d3 px


@lru_cache(maxsize=16)
def _font(size: int, bold: bool = False):
    from PIL import ImageFont

    try:
        from matplotlib import font_manager
        path = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans",
                                                                 weight="bold" if bold else "normal"))
        return ImageFont.truetype(path, size)
    except Exception:  # pragma: no cover - matplotlib ships DejaVu Sans
        return ImageFont.load_default()


def _colour(c):
    return None if c in (None, "") else c


def _dashes(pts: np.ndarray, dash: tuple) -> list[np.ndarray]:
    """Split a polyline (N, 2) into its dash pieces (on, off, on, off … px)."""
    pattern = [float(d) for d in dash] or [1.0]
    if len(pattern) % 2:
        pattern = pattern * 2
    out, cur = [], [pts[0]]
    i, left, on = 0, pattern[0], True
    for a, b in zip(pts[:-1], pts[1:]):
        seg = b - a
        length = float(np.hypot(*seg))
        pos = 0.0
        while length - pos > left:
            pos += left
            p = a + seg * (pos / length)
            if on:
                cur.append(p)
                out.append(np.array(cur))
            cur = [p]
            i = (i + 1) % len(pattern)
            left, on = pattern[i], not on
        left -= length - pos
        if on:
            cur.append(b)
        else:
            cur = [b]
    if on and len(cur) >= 2:
        out.append(np.array(cur))
    return out


def _draw_line(draw: ImageDraw.ImageDraw, pts: np.ndarray, style: dict, ss: float) -> None:
    colour = _colour(style.get("fill", "#000000"))
    if colour is None or len(pts) < 2:
        return
    width = max(1, int(round(float(style.get("width", 1)) * ss)))
    if style.get("arrow") == "last":
        tip, prev = pts[-1], pts[-2]
        d = tip - prev
        n = float(np.hypot(*d))
        if n > 1e-9:
            d /= n
            d1, d2, d3 = (v * ss for v in _ARROW)
            d2 = min(d2, n)  # a short arrow is all head
            back = tip - d * d2
            side = np.array([-d[1], d[0]]) * (d3 + width / 2.0)
            draw.polygon([tuple(tip), tuple(back + side), tuple(tip - d * min(d1, n)), tuple(back - side)],
                         fill=colour)
            pts = np.vstack([pts[:-1], tip - d * min(d1, n) * 0.9])
    dash = style.get("dash") or ()
    pieces = _dashes(pts, tuple(v * ss for v in dash)) if dash else [pts]
    for piece in pieces:
        draw.line([tuple(p) for p in piece], fill=colour, width=width, joint="curve")


def render_frame(points: np.ndarray, prims: Sequence[Primitive], view: View, size: tuple[int, int],
                 supersample: int = SUPERSAMPLE, background: str = BACKGROUND) -> Image.Image:
    """The scene (``points`` (N, 3) world m, ``prims`` indexing them) seen through
    ``view`` on a picture of ``size`` (width, height) px, RGB."""
    from PIL import Image, ImageDraw

    w, h = size
    ss = max(1, int(supersample))
    img = Image.new("RGB", (w * ss, h * ss), background)
    draw = ImageDraw.Draw(img)
    if len(points):
        uv, depth = project(view.matrix(w, h), points)
    else:
        uv, depth = np.zeros((0, 2)), np.zeros(0)
    uv = uv * ss
    order = paint_order(prims, depth, bool(view.eye()[2] > 0.0))
    for n in order:
        pr = prims[n]
        pts = uv[list(pr.idx)]
        if not np.all(np.isfinite(pts)):
            continue
        st = pr.style
        if pr.kind in ("line", "polyline"):
            _draw_line(draw, pts, st, ss)
        elif pr.kind in ("point", "mark"):
            r = pr.radius * ss
            (u, v), = pts
            width = max(1, int(round(float(st.get("width", 1)) * ss)))
            draw.ellipse([u - r, v - r, u + r, v + r], fill=_colour(st.get("fill")),
                         outline=_colour(st.get("outline")), width=width)
        elif pr.kind == "polygon":
            if len(pts) >= 3:
                width = max(1, int(round(float(st.get("width", 1)) * ss)))
                draw.polygon([tuple(p) for p in pts], fill=_colour(st.get("fill")),
                             outline=_colour(st.get("outline")), width=width)
        elif pr.kind == "text":
            font = st.get("font") or ("", 9)
            size_pt = font[1] if len(font) > 1 else 9
            bold = len(font) > 2 and "bold" in str(font[2])
            (u, v), = pts
            draw.text((u, v), pr.text, fill=_colour(st.get("fill", "#000000")),
                      font=_font(int(round(size_pt * 1.33 * ss)), bold), anchor="mm")
    if ss > 1:
        img = img.resize((w, h), Image.LANCZOS)
    return img


def _ranges_for(points: np.ndarray) -> tuple[float, float, float]:
    """Axis ranges the way the window picks them: at least 5 m, in steps of 5, holding
    the motion with a metre to spare."""
    need = np.maximum(5.0, np.ceil((np.asarray(points).max(axis=0) + 1.0) / 5.0) * 5.0)
    return tuple(float(v) for v in need)


def _body_corners(model: Model, x: np.ndarray) -> np.ndarray:
    """(8K, 3) world corners of the body box at every knot of states ``x`` (K, 25)."""
    from ..scene.scene3d import box_corners
    from ..srbd import quat_to_rot

    rot = quat_to_rot(x[:, 6:10] / np.linalg.norm(x[:, 6:10], axis=1, keepdims=True))
    return (x[:, None, 0:3] + np.einsum("kij,cj->kci", rot, box_corners(model.body_size))).reshape(-1, 3)


class Replay:
    """Frames of a result's replay, display-free.

    ``overlays``: names from ``scene3d.OVERLAYS``; ``ghost``: another result to draw as
    a ghost (needed for the "ghost" overlay); ``size`` px.
    """

    def __init__(self, result: dict, overlays: Sequence[str] = (), ghost: dict | None = None,
                 size: tuple[int, int] = DEFAULT_SIZE, force_scale: float | None = None):
        self.d = validated(result)
        bad = [o for o in overlays if o not in OVERLAYS]
        if bad:
            raise InputError(f"--overlays: unknown {', '.join(bad)}; expected some of {', '.join(OVERLAYS)}")
        if "ghost" in overlays and ghost is None:
            raise InputError("--overlays: ghost needs another plan (--ghost OTHER.result.json)")
        self.overlays = tuple(overlays)
        self.ghost = validated(ghost) if ghost is not None else None
        self.size = size
        a = self.d["arrays"]
        self.x, self.contact, self.tk = a["x"], a["contact"], a["t"]
        self.t_final = float(self.tk[-1])
        self.draw_model = self.d["scenario_obj"].model
        self.weight = float(self.d["model"]["mass"]) * float(self.d["model"]["gravity"])
        self.mu = float(self.d["model"]["friction"])
        self.force_scale = DEFAULT_FORCE_SCALE_BW / self.weight if force_scale is None else force_scale
        self.converged = self.d.get("status") in ("optimal", "acceptable")
        focus = [_body_corners(self.draw_model, self.x), self.x[:, 13:25].reshape(-1, 3)]
        if self.ghost is not None:
            gx = self.ghost["arrays"]["x"]
            focus += [_body_corners(self.draw_model, gx), gx[:, 13:25].reshape(-1, 3)]
        focus = np.vstack(focus)
        self.ranges = _ranges_for(focus)
        # Fitted between a band for the time stamp and one for the force legend.
        bottom = BOTTOM_BAND if "forces" in self.overlays else 0
        view = fitted_view(self.ranges, size[0], size[1] - TOP_BAND - bottom, focus=focus, margin=0.92)
        self.view = replace(view, pan=(view.pan[0], view.pan[1] + (TOP_BAND - bottom) / 2.0))
        spts, sprims = static_scene(self.ranges, True)
        terrain = self.d["scenario_obj"].terrain
        if not terrain.is_flat:  # the features. faces, under the robot
            tpts, tprims = terrain_scene(terrain, start=len(spts))
            spts, sprims = np.vstack([spts, tpts]), sprims + tprims
        self.static = spts, sprims

    def scene_at(self, t: float) -> tuple[np.ndarray, list[Primitive]]:
        """Points and primitives of the replay at ``t`` s (static, robot, overlays)."""
        robot = robot_pose_at(self.d, t)
        spts, sprims = self.static
        rpts, rprims = robot_scene(self.draw_model, [robot], True, False, self.x[:, 0:3], start=len(spts))
        parts, prims = [spts, rpts], sprims + rprims
        if self.overlays:
            state = overlay_state_at(self.d, t, self.ghost)
            opts, oprims = overlay_scene(self.draw_model, state, self.overlays, self.mu, self.force_scale,
                                         start=len(spts) + len(rpts), px_per_m=self.view.zoom)
            parts.append(opts)
            prims = prims + oprims
        pts = np.vstack([p for p in parts if len(p)])
        return pts, prims

    def frame(self, t: float) -> Image.Image:
        """The picture at ``t`` s, with the time stamped on it."""
        from PIL import ImageDraw

        pts, prims = self.scene_at(t)
        img = render_frame(pts, prims, self.view, self.size)
        draw = ImageDraw.Draw(img)
        f = _font(15, True)
        draw.text((10, 8), f"t = {t:5.2f} s / {self.t_final:.2f} s", fill="#111111", font=f)
        draw.text((self.size[0] - 10, 8), str(self.d.get("name", "")), fill="#37474f", font=_font(14), anchor="ra")
        y = self.size[1] - 8
        if "forces" in self.overlays:
            draw.text((10, y), force_scale_text(self.force_scale, self.weight), fill="#37474f",
                      font=_font(12), anchor="ld")
            y -= 18
        if not self.converged:
            draw.text((10, 30), f"DID NOT CONVERGE ({self.d.get('status')})", fill="#c62828", font=f)
        return img


def frame_times(t_final: float, fps: float, speed: float) -> np.ndarray:
    """``round(t_f / speed · fps) + 1`` replay times from 0 to ``t_f``, evenly spaced."""
    for name, v in (("--fps", fps), ("--speed", speed)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputError(f"{name}: must be a positive number, got {v!r}")
    n = int(round(t_final / speed * fps)) + 1
    if n > MAX_FRAMES:
        raise InputError(f"--fps/--speed: {n} frames; at most {MAX_FRAMES} (lower --fps or raise --speed)")
    return np.linspace(0.0, t_final, n) if n > 1 else np.array([0.0])


def _palette(sample: Image.Image) -> Image.Image:
    """A P-mode image whose palette holds the scene's own colours exactly (legs, body,
    terrain, overlays) and the rest chosen from ``sample`` (for the smoothed edges)."""
    from PIL import Image, ImageColor

    from ..scene import scene3d

    keys = [*scene3d.LEG_COLOURS.values(), *scene3d.AXIS_COLOURS, scene3d.TERRAIN_FILL, scene3d.TERRAIN_GRID,
            scene3d.BODY_COLOUR, scene3d.GHOST_COLOUR, scene3d.PATH_COLOUR, scene3d.BACKGROUND,
            scene3d.SUPPORT_FILL, scene3d.SUPPORT_OUTLINE, scene3d.COM_COLOUR, scene3d.FORCE_COLOUR, "#000000", "#ffffff",
            "#111111", "#37474f", "#607080", "#c62828"]
    fixed = list(dict.fromkeys(ImageColor.getrgb(c)[:3] for c in keys))
    rest = sample.quantize(colors=PALETTE_COLOURS - len(fixed), method=Image.Quantize.MEDIANCUT)
    flat = rest.getpalette()[: 3 * (PALETTE_COLOURS - len(fixed))]
    colours = [c for rgb in fixed for c in rgb] + flat
    pal = Image.new("P", (1, 1))
    pal.putpalette(colours + [0] * (768 - len(colours)))
    return pal


class Cancelled(Exception):
    """``write_gif``'s ``progress`` asked to stop (nothing was written)."""


def write_gif(replay: Replay, path: str | os.PathLike, fps: float = DEFAULT_FPS, speed: float = 1.0,
              progress=None) -> int:
    """Render every frame and write the GIF atomically (looping); returns the frame count.
    ``progress(done, total)`` is called after each frame (from the thread running this);
    when it returns False, ``Cancelled`` is raised and no file is written."""
    from PIL import Image

    from ..files.atomic import write_atomic

    times = frame_times(replay.t_final, fps, speed)
    if progress is not None and progress(0, len(times)) is False:
        raise Cancelled("cancelled")
    # One palette for all frames (from six frames spread over the motion), so that each
    # frame stores only what changed since the one before; frames are kept quantised
    # (a third of the memory of RGB).
    picks = [replay.frame(t) for t in np.linspace(0.0, replay.t_final, 6)]
    sheet = Image.new("RGB", (picks[0].width, picks[0].height * len(picks)))
    for i, im in enumerate(picks):
        sheet.paste(im, (0, i * im.height))
    palette = _palette(sheet)
    frames = []
    for t in times:
        frames.append(replay.frame(t).quantize(palette=palette, dither=Image.Dither.NONE))
        if progress is not None and progress(len(frames), len(times)) is False:
            raise Cancelled("cancelled")
    duration = int(round(1000.0 / fps))

    def write(tmp):
        frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:], duration=duration,
                       loop=0, optimize=False, disposal=1)

    write_atomic(path, write)
    return len(frames)


# --------------------------------------------------------------------------------------
# Command line: ``quadruped-gui animate RESULT.json --out FILE.gif [--fps 25] [--speed 1]``.


def add_arguments(parser) -> None:
    parser.add_argument("result", help="result file (quadruped-gui/result@1)")
    parser.add_argument("--out", required=True, help="animated GIF to write (.gif)")
    parser.add_argument("--fps", type=float, default=DEFAULT_FPS, help=f"frames per second (default {DEFAULT_FPS:g})")
    parser.add_argument("--speed", type=float, default=1.0, help="replay speed, 1 = real time (default 1)")
    parser.add_argument("--overlays", default="",
                        help=f"comma-separated overlays: {','.join(OVERLAYS)}, or all (default none)")
    parser.add_argument("--ghost", default=None, help="another result file to draw as a ghost (with --overlays ghost)")
    parser.add_argument("--size", default=None, help=f"picture size WIDTHxHEIGHT px (default {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]})")


def parse_overlays(text: str, ghost_given: bool) -> tuple[str, ...]:
    names = [s.strip() for s in (text or "").split(",") if s.strip()]
    if names == ["all"]:
        return tuple(o for o in OVERLAYS if o != "ghost" or ghost_given)
    bad = [n for n in names if n not in OVERLAYS]
    if bad:
        raise InputError(f"--overlays: unknown {', '.join(map(repr, bad))}; expected some of "
                         f"{', '.join(OVERLAYS)} or all")
    return tuple(o for o in OVERLAYS if o in names)


def run(args) -> int:
    from ..files.atomic import check_output_path
    from ..files.results import load_result
    from .timeline import parse_size

    check_output_path(args.out, "--out", (".gif",))
    for name, v in (("--fps", args.fps), ("--speed", args.speed)):
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"{name}: must be a positive number, got {v:g}")
    overlays = parse_overlays(args.overlays, args.ghost is not None)
    size = parse_size(args.size) or DEFAULT_SIZE
    d = load_result(args.result)
    ghost = load_result(args.ghost) if args.ghost else None
    if ghost is not None and "ghost" not in overlays:
        overlays = overlays + ("ghost",)
    replay = Replay(d, overlays, ghost, size)
    n = write_gif(replay, args.out, args.fps, args.speed)
    print(f"{d.get('name', '?')}: wrote {n} frames at {args.fps:g} fps ({args.speed:g}× speed"
          + (f", overlays {','.join(overlays)}" if overlays else "") + f") to {args.out}")
    return 0
