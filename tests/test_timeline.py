import json
import os
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from builders import ROOT
from plans import raw, stepped_plan
from quadruped_gui.verify import check
from quadruped_gui.scene import sampler
from quadruped_gui.cli import main
from quadruped_gui.errors import InputError
from quadruped_gui.scene.scene3d import LEG_COLOURS
from quadruped_gui.srbd import LEGS
from quadruped_gui.outputs.timeline import DEFAULT_STRIPS, STRIPS, Timeline


@pytest.fixture(scope="module")
def plan():
    return stepped_plan()


@pytest.fixture(scope="module")
def timeline(plan):
    return Timeline(plan, size_px=(1000, 600))


def test_the_figure_is_a_plain_figure_with_one_axes_per_strip_sharing_time(timeline, plan):
    code = ("import sys, quadruped_gui.outputs.timeline as m; from plans import stepped_plan; "
            "m.Timeline(stepped_plan()).figure.canvas.draw(); assert 'matplotlib.pyplot' not in sys.modules")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'tests'}",
                            "MPLBACKEND": "TkAgg", "DISPLAY": ""})
    assert p.returncode == 0, p.stderr
    assert isinstance(timeline.figure.canvas, FigureCanvasAgg)
    assert DEFAULT_STRIPS == tuple(STRIPS)
    assert timeline.strips == tuple(s for s in STRIPS if s != "torque")  # the seed has no legs
    axs = list(timeline.axes.values())
    assert len(axs) == 7
    for ax in axs:
        assert ax.get_xlim() == pytest.approx((0.0, 1.0))
    assert all(ax.get_shared_x_axes().joined(axs[0], ax) for ax in axs)


def test_strips_can_be_shown_and_hidden(plan):
    tl = Timeline(plan, strips=("force", "contact"), fidelity=False)
    assert tl.strips == ("contact", "force")  # always in STRIPS order
    tl.set_strips(("height", "speed", "angles"))
    assert tuple(tl.axes) == ("height", "angles", "speed")
    assert len([a for a in tl.figure.axes if a in tl.axes.values()]) == 3
    with pytest.raises(InputError, match="unknown"):
        tl.set_strips(("force", "bogus"))
    with pytest.raises(InputError):
        tl.set_strips(())


def test_contact_strip_draws_the_grids_slots_in_leg_colours(timeline, plan):
    ax = timeline.axes["contact"]
    grid = plan["scenario_obj"].grid.cells
    bars = [c for c in ax.collections]
    assert len(bars) == 4
    for i, (coll, leg) in enumerate(zip(bars, LEGS)):
        assert len(coll.get_paths()) == grid[i].sum()
        np.testing.assert_allclose(coll.get_facecolor()[0][:3],
                                   [int(LEG_COLOURS[leg][j:j + 2], 16) / 255 for j in (1, 3, 5)])
    assert [t.get_text() for t in ax.get_yticklabels()] == list(LEGS)


def test_force_strip_has_a_body_weight_scale(timeline, plan):
    ax = timeline.axes["force"]
    sec = [c for c in ax.child_axes]
    assert sec and "m g" in sec[0].get_ylabel()
    w = plan["model"]["mass"] * plan["model"]["gravity"]
    # The secondary axis maps N to body weights.
    assert sec[0]._functions[0](w) == pytest.approx(1.0)


def test_values_under_the_pointer_are_the_plans(timeline, plan):
    a = plan["arrays"]
    u, contact = a["u"].reshape(-1, 4, 3), a["contact"]
    mu = plan["model"]["friction"]
    for t in (0.0, 0.123, 0.5, 0.77, 1.0):
        v = timeline.values_at(t)
        k = min(int(np.floor(t / 0.05 + 1e-9)), len(u) - 1)
        assert v["step"] == k
        for i, leg in enumerate(LEGS):
            assert v["contact"][leg] == contact[k, i]
            assert v["normal_force_N"][leg] == pytest.approx(u[k, i, 2])
            if contact[k, i]:
                assert v["friction_use"][leg] == pytest.approx(max(abs(u[k, i, 0]), abs(u[k, i, 1])) / (mu * u[k, i, 2]))
            else:
                assert v["friction_use"][leg] is None
        s = sampler.sample_plan(plan, [t])
        assert v["height_m"] == s.p[0, 2]
        assert (v["yaw_deg"], v["pitch_deg"], v["roll_deg"]) == tuple(s.euler_zyx_deg[0])
        assert v["speed_m_s"] == pytest.approx(np.linalg.norm(s.v[0]))
    assert "step" in timeline.readout(0.3) and timeline.readout(None) == ""


def test_fidelity_strip_shows_checks_per_step_defects(timeline, plan):
    rep = check.check_result(plan)
    np.testing.assert_array_equal(timeline.data.fidelity["position"], rep.pos_defect)
    np.testing.assert_array_equal(timeline.data.fidelity["rotation_deg"], rep.rot_defect_deg)
    assert len(rep.rate_defect) == len(rep.pos_defect)
    d = check.step_defects(plan)
    np.testing.assert_array_equal(d["rate"], rep.rate_defect)
    texts = [t.get_text() for t in timeline.axes["fidelity"].texts]
    kp = int(rep.pos_defect.argmax())
    assert any(f"step {kp}" in t and "worst" in t for t in texts)


def test_time_at_a_pixel_inverts_the_time_axis(timeline):
    timeline.figure.canvas.draw()
    ax = timeline.axes["force"]
    for t in (0.0, 0.37, 1.0):
        x = ax.transData.transform((t, 0.0))[0]
        assert timeline.time_at(x) == pytest.approx(t, abs=1e-9)
    bb = ax.get_window_extent()
    assert timeline.time_at(bb.x0 - 20) is None and timeline.time_at(bb.x1 + 20) is None


def _buffer(tl):
    return np.asarray(tl.figure.canvas.buffer_rgba()).copy()


def test_cursor_blit_changes_only_the_columns_near_the_cursor(plan):
    tl = Timeline(plan, size_px=(1000, 300), strips=("contact", "force", "height"), fidelity=False)
    tl.set_cursor(None)
    tl.figure.canvas.draw()
    clean = _buffer(tl)
    ax = tl.axes["force"]
    h = clean.shape[0]
    for t in (0.3, 0.62):
        tl.set_cursor(t)
        tl.blit()
        now = _buffer(tl)
        cols = np.flatnonzero(np.any(now != clean, axis=(0, 2)))
        x = ax.transData.transform((t, 0.0))[0]
        assert len(cols) > 0 and np.all(np.abs(cols - x) <= 3.0)
        # One line per strip: changed rows fall in every strip.
        rows = np.flatnonzero(np.any(now != clean, axis=(1, 2)))
        for a in tl.axes.values():
            bb = a.get_window_extent()
            assert np.any((rows >= h - bb.y1) & (rows <= h - bb.y0))
    # After moving, nothing is left where the cursor was.
    tl.set_cursor(None)
    tl.blit()
    assert np.array_equal(_buffer(tl), clean)


def test_a_full_draw_keeps_the_cursor(plan):
    tl = Timeline(plan, size_px=(800, 300), strips=("force",), fidelity=False)
    tl.set_cursor(0.5)
    tl.figure.canvas.draw()
    with_cursor = _buffer(tl)
    tl.set_cursor(None)
    tl.blit()
    assert not np.array_equal(with_cursor, _buffer(tl))


@pytest.mark.parametrize("ext, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_plot_writes_each_format(plan, tmp_path, ext, magic, capsys):
    res = tmp_path / "plan.result.json"
    res.write_text(json.dumps(raw(plan)))
    out = tmp_path / f"timeline{ext}"
    assert main(["plot", str(res), "--out", str(out), "--cursor", "0.4"]) == 0
    data = out.read_bytes()
    assert data.startswith(magic) and len(data) > 10_000
    assert "wrote the timeline" in capsys.readouterr().out


def test_plot_png_has_the_requested_size_and_is_not_blank(plan, tmp_path):
    from PIL import Image
    res = tmp_path / "plan.result.json"
    res.write_text(json.dumps(raw(plan)))
    out = tmp_path / "t.png"
    assert main(["plot", str(res), "--out", str(out), "--size", "900x500", "--strips", "contact,force"]) == 0
    im = np.asarray(Image.open(out).convert("RGB"))
    assert im.shape == (500, 900, 3)
    assert (im < 200).any(axis=2).mean() > 0.02  # lines and labels, not an empty page


def run_main(argv):
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


@pytest.mark.parametrize("args, message", [
    (["--out", "x.jpg"], "unknown extension"),
    (["--out", "x"], "unknown extension"),
    (["--out", "x.png", "--strips", "force,nope"], "strips"),
    (["--out", "x.png", "--size", "big"], "--size"),
    (["--out", "x.png", "--cursor", "7"], "--cursor"),
])
def test_plot_bad_arguments_exit_2(plan, tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    res = tmp_path / "plan.result.json"
    res.write_text(json.dumps(raw(plan)))
    assert run_main(["plot", str(res), *args]) == 2
    assert message in capsys.readouterr().err
    assert not list(tmp_path.glob("x*"))


def test_plot_of_a_missing_or_wrong_file_exits_2(tmp_path, capsys):
    assert run_main(["plot", str(tmp_path / "none.json"), "--out", str(tmp_path / "a.png")]) == 2
    assert "no such result file" in capsys.readouterr().err
    (tmp_path / "s.json").write_text("{}")
    assert run_main(["plot", str(tmp_path / "s.json"), "--out", str(tmp_path / "a.png")]) == 2
    assert "format" in capsys.readouterr().err


def test_the_fidelity_strip_is_computed_when_first_shown(plan):
    tl = Timeline(plan, strips=("force",), fidelity=False)
    assert tl.data.fidelity is None
    tl.set_strips(("force", "fidelity"))
    assert tl.strips == ("force", "fidelity")
    np.testing.assert_array_equal(tl.data.fidelity["position"], check.check_result(plan).pos_defect)


def test_leg_legend_only_without_the_contact_strip(plan):
    tl = Timeline(plan, strips=("contact", "force", "friction"), fidelity=False)
    assert all(ax.get_legend() is None for ax in tl.axes.values())
    tl.set_strips(("force", "friction"))
    legend = tl.axes["force"].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == list(LEGS)
    assert tl.axes["friction"].get_legend() is None
    tl.set_strips(("friction",))
    assert tl.axes["friction"].get_legend() is not None


def test_a_canvas_attached_later_keeps_the_blitting(plan):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(8, 3), dpi=100)
    tl = Timeline(plan, strips=("force",), figure=fig, fidelity=False)
    FigureCanvasAgg(fig)  # as FigureCanvasTkAgg(fig, master) attaches its own canvas
    tl.set_cursor(None)
    fig.canvas.draw()
    clean = _buffer(tl)
    tl.set_cursor(0.5)
    tl.blit()
    assert not np.array_equal(_buffer(tl), clean)


def test_a_foot_in_contact_bearing_no_load_has_no_friction_use():
    """Solver noise over a 0 N foot (0.0001 N normal, 1.08 × μ of it tangential) was
    drawn as friction use 1.08, above the pyramid's line: it is not drawn now."""
    d = stepped_plan()
    a = d["arrays"]
    u = np.array(a["u"], float).reshape(-1, 4, 3)
    mu = d["model"]["friction"]
    k, i = next((k, i) for k in range(len(u)) for i in range(4) if a["contact"][k, i])
    u[k, i] = (1.08 * mu * 1e-4, 0.0, 1e-4)
    a["u"] = u.reshape(a["u"].shape)
    tl = Timeline(d, strips=("force", "friction"), fidelity=False)
    t = float(a["t"][k]) + 0.01
    v = tl.values_at(t)
    leg = LEGS[i]
    assert v["contact"][leg] and v["friction_use"][leg] is None
    assert f"{leg} 0 N " in tl.readout(t) + " " and "1.08" not in tl.readout(t)
    assert np.isnan(tl.data.friction[k, i])
    assert np.nanmax(tl.data.friction) < 1.0 + 1e-6  # the others as solved


def _on_terrain(features):
    from plans import raw, stepped_plan
    from quadruped_gui.files.results import validate_result
    d = raw(stepped_plan())
    d["scenario"]["terrain"] = {"edge_smoothing": 0.02, "features": features}
    return validate_result(d)


def test_the_height_strip_shows_the_terrain_under_the_com_and_the_readout_the_height_over_it():
    plan = _on_terrain([{"kind": "box", "center": [1.0, 1.0], "size": [2.0, 2.0], "height": 0.05}])
    tl = Timeline(plan, size_px=(900, 300), strips=("height",), fidelity=False)
    assert tl.data.ground == pytest.approx(0.05) and not tl.data.gap.any()
    ax = tl.axes["height"]
    assert "terrain under the CoM" in [t.get_text() for t in ax.get_legend().get_texts()]
    v = tl.values_at(0.5)
    assert v["ground_m"] == pytest.approx(0.05)
    assert f"({v['height_m'] - 0.05:.3f} over the ground)" in tl.readout(0.5)
    flat = Timeline(stepped_plan(), size_px=(900, 300), strips=("height",), fidelity=False)
    assert flat.data.ground is None and flat.values_at(0.5)["ground_m"] is None
    assert "over the ground" not in flat.readout(0.5)


def test_the_height_strip_shades_the_times_the_com_is_over_a_gap_and_keeps_the_scale():
    plan = _on_terrain([{"kind": "gap", "start": [0.5, 1.0], "width": 3.0, "length": 1.0}])
    tl = Timeline(plan, size_px=(900, 300), strips=("height",), fidelity=False)
    assert tl.data.gap.all()
    ax = tl.axes["height"]
    assert ax.get_ylim()[0] >= 0.0  # the gap's 1 m drop is not drawn to scale
    assert "over a gap" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert tl.values_at(0.5)["ground_m"] is None
