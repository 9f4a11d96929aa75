import json
import os
import stat

import numpy as np
import pytest
from PIL import Image, ImageColor

from plans import raw, stepped_plan
from quadruped_gui.outputs import animate
from quadruped_gui.outputs.animate import Replay, frame_times, render_frame
from quadruped_gui.cli import main
from quadruped_gui.errors import InputError
from quadruped_gui.scene.scene3d import OVERLAYS, Primitive, View


@pytest.fixture(scope="module")
def plan():
    return stepped_plan()


@pytest.fixture
def result_file(plan, tmp_path):
    p = tmp_path / "plan.result.json"
    p.write_text(json.dumps(raw(plan)))
    return p


def run_main(argv):
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


@pytest.mark.parametrize("t_f, fps, speed", [(1.0, 25, 1), (2.0, 25, 0.3), (3.0, 10, 2.5), (1.0, 7, 1), (0.5, 1, 4)])
def test_frame_times_count_and_span(t_f, fps, speed):
    t = frame_times(t_f, fps, speed)
    assert len(t) == round(t_f / speed * fps) + 1
    assert t[0] == 0.0 and t[-1] == pytest.approx(t_f) if len(t) > 1 else t[0] == 0.0


@pytest.mark.parametrize("fps, speed", [(0, 1), (-1, 1), (25, 0), (float("nan"), 1), (25, float("inf"))])
def test_frame_times_refuse_nonpositive_rates(fps, speed):
    with pytest.raises(InputError):
        frame_times(1.0, fps, speed)


def test_render_frame_draws_lines_marks_polygons_and_dashes():
    view = View(azimuth=0.0, elevation=0.0, zoom=100.0, target=(0.0, 0.0, 0.0), distance=25.0)
    pts = np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0],
                    [0.0, -1.5, -0.3], [0.0, -0.5, -0.3], [0.0, -1.0, -0.9], [0.0, 1.0, -1.0]])
    prims = [Primitive(("a",), "line", (0, 1), style={"fill": "#ff0000", "width": 3}),
             Primitive(("b",), "polygon", (3, 4, 5), style={"fill": "#0000ff", "outline": ""}),
             Primitive(("c",), "mark", (6,), style={"fill": "#00aa00", "outline": ""}, radius=6.0),
             Primitive(("d",), "line", (0, 2), style={"fill": "#000000", "width": 2, "dash": (6, 6)})]
    img = np.asarray(render_frame(pts, prims, view, (300, 300)))
    # World y is screen right, z is up, 100 px per m at the target, centre (150, 150).
    assert tuple(img[150, 150]) == ImageColor.getrgb("#ff0000")
    assert tuple(img[200, 50]) == ImageColor.getrgb("#0000ff")  # inside the triangle
    assert tuple(img[250, 250]) == ImageColor.getrgb("#00aa00")
    # A dashed line is broken: along it some pixels are dark and some are background.
    line = [img[int(round(150 - 50 * s)), int(round(50 + 50 * s))] for s in np.linspace(0.2, 1.8, 40)]
    dark = [int(p.astype(int).sum()) < 400 for p in line]
    assert any(dark) and not all(dark)


def test_replay_frames_show_the_time_and_overlays_follow_their_flags(plan):
    r = Replay(plan, overlays=("forces", "support"), size=(320, 240))
    keys = {p.key[1] for p in r.scene_at(0.3)[1] if p.key[0] == "overlay"}
    assert keys == {"force", "support"}
    bare = Replay(plan, size=(320, 240))
    assert not [p for p in bare.scene_at(0.3)[1] if p.key[0] == "overlay"]
    a, b = np.asarray(bare.frame(0.0)), np.asarray(bare.frame(0.6))
    assert a.shape == (240, 320, 3)
    assert not np.array_equal(a[:30, :170], b[:30, :170])  # the time stamp changed
    with pytest.raises(InputError, match="ghost"):
        Replay(plan, overlays=("ghost",))
    g = Replay(plan, overlays=("ghost",), ghost=stepped_plan(w0=(0, 0, -0.5)), size=(320, 240))
    assert {p.key[1] for p in g.scene_at(0.5)[1] if p.key[0] == "overlay"} == {"ghost"}


def test_not_converged_plans_are_marked_on_every_frame():
    r = Replay(stepped_plan(status="max_iter"), size=(320, 240))
    ok = Replay(stepped_plan(), size=(320, 240))
    red = np.array(ImageColor.getrgb("#c62828"))
    banner = (slice(28, 50), slice(0, 320))  # under the time stamp

    def reds(img):
        return (np.abs(np.asarray(img)[banner].astype(int) - red).sum(axis=2) < 60).sum()

    assert reds(r.frame(0.2)) > 20
    assert reds(ok.frame(0.2)) == 0


@pytest.mark.parametrize("fps, speed", [(5, 1), (10, 2)])
def test_animate_writes_a_gif_with_the_right_frame_count(result_file, tmp_path, capsys, fps, speed):
    out = tmp_path / "replay.gif"
    argv = ["animate", str(result_file), "--out", str(out), "--fps", str(fps), "--speed", str(speed),
            "--size", "240x180", "--overlays", "all"]
    assert main(argv) == 0
    n = round(1.0 / speed * fps) + 1
    assert f"{n} frames" in capsys.readouterr().out
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == n and im.size == (240, 180)
        assert im.info["duration"] == round(1000 / fps)
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o666 & ~_umask()


def _umask():
    m = os.umask(0)
    os.umask(m)
    return m


@pytest.mark.parametrize("args, message", [
    (["--fps", "0"], "--fps"),
    (["--fps", "-3"], "--fps"),
    (["--speed", "0"], "--speed"),
    (["--overlays", "forces,sparks"], "--overlays"),
    (["--overlays", "ghost"], "ghost"),
    (["--size", "10x10"], "--size"),
])
def test_animate_bad_arguments_exit_2(result_file, tmp_path, capsys, args, message):
    out = tmp_path / "a.gif"
    assert run_main(["animate", str(result_file), "--out", str(out), *args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_animate_bad_paths_exit_2(result_file, tmp_path, capsys):
    assert run_main(["animate", str(result_file), "--out", str(tmp_path / "a.png")]) == 2
    assert "unknown extension" in capsys.readouterr().err
    assert run_main(["animate", str(tmp_path / "none.json"), "--out", str(tmp_path / "a.gif")]) == 2
    assert "no such result file" in capsys.readouterr().err
    assert run_main(["animate", str(result_file), "--out", str(tmp_path / "a.gif"),
                     "--ghost", str(tmp_path / "none.json")]) == 2
    assert "none.json" in capsys.readouterr().err


def test_parse_overlays():
    assert animate.parse_overlays("", False) == ()
    assert animate.parse_overlays("swing, forces", False) == ("forces", "swing")
    assert animate.parse_overlays("all", False) == tuple(o for o in OVERLAYS if o != "ghost")
    assert animate.parse_overlays("all", True) == OVERLAYS


def test_write_gif_reports_progress_and_can_be_cancelled(tmp_path):
    replay = Replay(stepped_plan(), size=(160, 120))
    seen = []
    out = tmp_path / "a.gif"
    n = animate.write_gif(replay, out, fps=10, progress=lambda done, total: seen.append((done, total)))
    assert n == 11 and seen[0] == (0, 11) and seen[-1] == (11, 11)
    assert [d for d, _ in seen] == list(range(12))
    stop = tmp_path / "b.gif"
    with pytest.raises(animate.Cancelled):
        animate.write_gif(replay, stop, fps=10, progress=lambda done, total: done < 3)
    assert not stop.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["a.gif"]
