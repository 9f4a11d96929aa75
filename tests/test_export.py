import json
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from builders import EXAMPLES, ROOT
from plans import raw, stepped_plan
from quadruped_gui.outputs import export
from quadruped_gui.scene import sampler
from quadruped_gui import srbd
from quadruped_gui.files.atomic import write_atomic
from quadruped_gui.cli import main
from quadruped_gui.errors import InputError

HEADER = ("t, p_x, p_y, p_z, v_x, v_y, v_z, q_w, q_x, q_y, q_z, yaw_deg, pitch_deg, roll_deg, "
          "w_x, w_y, w_z, LF_x, LF_y, LF_z, LH_x, LH_y, LH_z, RF_x, RF_y, RF_z, RH_x, RH_y, RH_z, "
          "f_LF_x, f_LF_y, f_LF_z, f_LH_x, f_LH_y, f_LH_z, f_RF_x, f_RF_y, f_RF_z, f_RH_x, f_RH_y, f_RH_z, "
          "contact_LF, contact_LH, contact_RF, contact_RH").split(", ")


@pytest.fixture(scope="module")
def plan():
    return stepped_plan()


def read_csv(path):
    lines = path.read_text().splitlines()
    return lines[0].split(","), np.array([[float(v) for v in line.split(",")] for line in lines[1:]])


def write_result(tmp_path, d, name="plan.result.json"):
    p = tmp_path / name
    p.write_text(json.dumps(raw(d)))
    return p


def test_csv_header_is_exactly_the_documented_columns(plan, tmp_path):
    out = tmp_path / "out.csv"
    export.write_csv(plan, out)
    header, _ = read_csv(out)
    assert header == HEADER
    assert list(export.CSV_COLUMNS) == HEADER


@pytest.mark.parametrize("rate, rows", [(100, 101), (20, 21), (30, 31), (3, 4), (7, 8), (0.4, 2), (1, 2)])
def test_row_count_and_times_run_from_zero_to_the_final_time(plan, rate, rows):
    _, table = export.csv_table(plan, rate)
    assert table.shape == (rows, 45)
    assert table[0, 0] == 0.0 and table[-1, 0] == 1.0
    assert np.all(np.diff(table[:, 0]) > 0)
    n_grid = int(np.floor(1.0 * rate + 1e-9)) + 1
    np.testing.assert_allclose(table[:n_grid - 1, 0], np.arange(n_grid - 1) / rate, rtol=0, atol=1e-12)


def test_knot_rows_equal_the_knots_states_forces_and_contacts(plan, tmp_path):
    out = tmp_path / "out.csv"
    export.write_csv(plan, out, rate=100)
    _, table = read_csv(out)
    a = plan["arrays"]
    x, u, contact = a["x"], a["u"], a["contact"]
    K = len(x)
    for k in range(K):
        row = table[5 * k]  # dt 0.05 at 100 Hz
        assert row[0] == pytest.approx(0.05 * k, abs=1e-12)
        np.testing.assert_allclose(row[1:11], x[k, 0:10], rtol=0, atol=1e-9)
        np.testing.assert_allclose(row[14:17], x[k, 10:13], rtol=0, atol=1e-9)
        np.testing.assert_allclose(row[17:29], x[k, 13:25], rtol=0, atol=1e-9)
        kk = min(k, K - 2)  # the final knot takes the last interval's forces, its own contacts
        np.testing.assert_allclose(row[29:41], u[kk], rtol=0, atol=1e-9)
        np.testing.assert_array_equal(row[41:45], contact[k].astype(float))
        ypr = srbd.quat_to_euler_zyx(x[k, 6:10])
        np.testing.assert_allclose((row[11:14] - ypr + 180.0) % 360.0 - 180.0, 0.0, atol=1e-9)


def test_samples_at_knot_times_are_the_knots_bit_for_bit(plan):
    a = plan["arrays"]
    s = sampler.sample_plan(plan, a["t"])
    np.testing.assert_array_equal(s.p, a["x"][:, 0:3])
    np.testing.assert_array_equal(s.q, a["x"][:, 6:10])
    np.testing.assert_array_equal(s.feet.reshape(-1, 12), a["x"][:, 13:25])
    np.testing.assert_array_equal(s.knot, np.arange(len(a["t"])))


def test_between_knots_the_euler_step_rule_at_the_fraction_of_the_step(plan):
    a = plan["arrays"]
    x, u = a["x"], a["u"]
    k, tau = 7, 0.0173
    s = sampler.sample_plan(plan, [a["t"][k] + tau])
    acc = u[k].reshape(4, 3).sum(axis=0) / plan["model"]["mass"] - np.array([0, 0, plan["model"]["gravity"]])
    np.testing.assert_allclose(s.p[0], x[k, 0:3] + tau * x[k, 3:6], atol=1e-12)
    np.testing.assert_allclose(s.v[0], x[k, 3:6] + tau * acc, atol=1e-12)
    q = srbd.quat_mul(x[k, 6:10], srbd.quat_exp(0.5 * tau * x[k, 10:13]))
    np.testing.assert_allclose(s.q[0], q, atol=1e-12)
    frac = tau / 0.05
    np.testing.assert_allclose(s.feet[0].ravel(), (1 - frac) * x[k, 13:25] + frac * x[k + 1, 13:25], atol=1e-12)
    np.testing.assert_allclose(s.forces[0].ravel(), u[k])
    assert s.interval[0] == k and s.knot[0] == -1


@pytest.mark.parametrize("transcription", [None, "euler", "accurate"])
def test_interpolation_stays_on_the_plan(transcription):
    d = stepped_plan(transcription)
    a = d["arrays"]
    tk, x, contact = a["t"], a["x"], a["contact"]
    _, table = export.csv_table(d, 1000)
    t = table[:, 0]
    np.testing.assert_allclose(np.linalg.norm(table[:, 7:11], axis=1), 1.0, atol=1e-12)
    # Contacts are piecewise constant: those of the interval containing t.
    iv = np.minimum(np.floor(t / 0.05 + 1e-9).astype(int), len(tk) - 2)
    np.testing.assert_array_equal(table[:, 41:45], contact[iv].astype(float))
    # The sample approaches the next knot's state from inside the step (continuity).
    ends = tk[1:] - 1e-9
    s = sampler.sample_plan(d, ends)
    np.testing.assert_allclose(s.p, x[1:, 0:3], atol=1e-8)
    np.testing.assert_allclose(s.v, x[1:, 3:6], atol=1e-7)
    np.testing.assert_allclose(s.w, x[1:, 10:13], atol=1e-7)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", s.q, x[1:, 6:10])), 1.0, atol=1e-12)
    np.testing.assert_allclose(s.feet.reshape(-1, 12), x[1:, 13:25], atol=1e-7)


def test_accurate_transcription_uses_the_exact_translation():
    d = stepped_plan("accurate")
    a = d["arrays"]
    x, u = a["x"], a["u"]
    k, tau = 4, 0.031
    acc = u[k].reshape(4, 3).sum(axis=0) / d["model"]["mass"] - np.array([0, 0, d["model"]["gravity"]])
    s = sampler.sample_plan(d, [a["t"][k] + tau])
    np.testing.assert_allclose(s.p[0], x[k, 0:3] + tau * x[k, 3:6] + 0.5 * tau * tau * acc, atol=1e-12)
    # The same times read as Euler would leave the ½ a τ² out.
    e = sampler.sample_plan({**d, "transcription": "euler"}, [a["t"][k] + tau])
    assert np.abs(e.p[0] - s.p[0]).max() > 1e-4


def test_unknown_transcription_is_refused(plan):
    with pytest.raises(InputError, match="transcription"):
        sampler.sample_plan({**plan, "transcription": "rk4"}, [0.0])


def test_yaw_is_unwrapped_through_180_degrees():
    d = stepped_plan()
    a = d["arrays"]
    K = len(a["t"])
    rate = np.radians(300.0)  # deg/s → 300° over the second
    yaw = rate * a["t"]
    x = a["x"]
    x[:, 6:10] = srbd.euler_zyx_to_quat(np.stack([np.degrees(yaw), np.zeros(K), np.zeros(K)], axis=1))
    x[:, 10:13] = [0.0, 0.0, rate]
    _, table = export.csv_table(d, 100)
    np.testing.assert_allclose(table[:, 11], np.degrees(rate * table[:, 0]), atol=1e-6)
    assert table[-1, 11] == pytest.approx(300.0)


def test_cli_export_writes_the_csv_with_normal_permissions(plan, tmp_path, capsys):
    res = write_result(tmp_path, plan)
    out = tmp_path / "plan.csv"
    assert main(["export", str(res), "--csv", str(out), "--rate", "50"]) == 0
    assert "51 rows" in capsys.readouterr().out
    header, table = read_csv(out)
    assert header == HEADER and table.shape == (51, 45)
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o666 & ~_umask()
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def run_main(argv):
    """main's exit code, also when argparse exits (usage errors)."""
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


def _umask():
    m = os.umask(0)
    os.umask(m)
    return m


@pytest.mark.parametrize("args, message", [
    (["--rate", "0"], "--rate"),
    (["--rate", "-5"], "--rate"),
    (["--rate", "nan"], "--rate"),
    (["--rate", "fast"], "--rate"),
])
def test_cli_export_bad_rate_exits_2(plan, tmp_path, capsys, args, message):
    res = write_result(tmp_path, plan)
    assert run_main(["export", str(res), "--csv", str(tmp_path / "o.csv"), *args]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "o.csv").exists()


def test_cli_export_bad_files_exit_2(plan, tmp_path, capsys):
    out = str(tmp_path / "o.csv")
    assert main(["export", str(tmp_path / "missing.json"), "--csv", out]) == 2
    assert "no such result file" in capsys.readouterr().err
    assert main(["export", str(EXAMPLES / "jump.json"), "--csv", out]) == 2
    assert "format" in capsys.readouterr().err
    bad = dict(raw(plan), transcription="rk4")
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    assert main(["export", str(tmp_path / "bad.json"), "--csv", out]) == 2
    assert "transcription" in capsys.readouterr().err
    res = write_result(tmp_path, plan)
    assert main(["export", str(res), "--csv", str(tmp_path / "no" / "o.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not os.path.exists(out)


def test_a_failed_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "keep.csv"
    target.write_text("old\n")

    def broken(tmp):
        with open(tmp, "w") as fh:
            fh.write("half")
        raise OSError("disk full")

    with pytest.raises(OSError):
        write_atomic(target, broken)
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.csv"]


@pytest.mark.slow
def test_export_of_a_real_solve_matches_its_knots(tmp_path):
    res = tmp_path / "jump.result.json"
    p = subprocess.run([sys.executable, "-m", "quadruped_gui", "solve", str(EXAMPLES / "jump.json"), "--out",
                        str(res), "--quiet"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr
    out = tmp_path / "jump.csv"
    p = subprocess.run([sys.executable, "-m", "quadruped_gui", "export", str(res), "--csv", str(out)],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr
    header, table = read_csv(out)
    d = json.loads(res.read_text())
    x, u = np.array(d["x"]), np.array(d["u"])
    assert header == HEADER and table.shape == (201, 45)
    np.testing.assert_allclose(table[::5, 1:11], x[:, 0:10], atol=1e-9)
    np.testing.assert_allclose(table[:-1:5, 29:41], u, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(table[:, 7:11], axis=1), 1.0, atol=1e-9)
    # Continuous up to the solver's dynamics tolerance.
    from quadruped_gui.files.results import validate_result
    s = sampler.sample_plan(validate_result(d), np.array(d["t"][1:]) - 1e-9)
    np.testing.assert_allclose(s.p, x[1:, 0:3], atol=1e-6)


def test_overlay_state_and_robot_pose_follow_the_samples(plan):
    t = 0.33
    s = sampler.sample_plan(plan, [t])
    pose = sampler.robot_pose_at(plan, t)
    np.testing.assert_array_equal(pose.position, s.p[0])
    np.testing.assert_array_equal(pose.quat, s.q[0])
    assert pose.contact == tuple(bool(c) for c in s.contact[0]) and not pose.ghost
    other = stepped_plan(w0=(0.0, 0.0, -0.4))
    st = sampler.overlay_state_at(plan, t, ghost=other)
    np.testing.assert_array_equal(st.forces, s.forces[0])
    np.testing.assert_array_equal(st.feet, s.feet[0])
    assert st.ghost.ghost and st.ghost.contact is None
    np.testing.assert_array_equal(st.ghost.position, sampler.sample_plan(other, [t]).p[0])
    np.testing.assert_array_equal(st.ghost_path, other["arrays"]["x"][:, 0:3])
    assert sampler.overlay_state_at(plan, t).ghost is None


def test_accurate_sample_at_mid_step_is_the_plans_midpoint():
    d = stepped_plan("accurate")
    a = d["arrays"]
    h = a["t"][1] - a["t"][0]
    s = sampler.sample_plan(d, a["t"][:-1] + 0.5 * h)
    mid = a["mid"]
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", s.q, mid[:, 0:4])), 1.0, atol=1e-12)
    np.testing.assert_allclose(s.w, mid[:, 4:7], atol=1e-12)


def test_the_step_rule_constants_are_kept_only_while_the_plan_is_the_same():
    d = stepped_plan()
    a = d["arrays"]
    t = [0.512]
    before = sampler.sample_plan(d, t).v.copy()
    assert sampler.sample_plan(d, t).v == pytest.approx(before)  # from the kept constants
    u = a["u"].copy()
    u[:, 2::3] *= 1.5  # other forces: another acceleration in every step
    a["u"] = u
    after = sampler.sample_plan(d, t).v
    assert not np.allclose(after, before)
    assert after == pytest.approx(sampler.sample_plan(dict(d, arrays=dict(a, _step_rates=None)), t).v)
