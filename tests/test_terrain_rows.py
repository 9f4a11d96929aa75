"""The terrain rows of the NLP (nlp/terrain_groups.py) on cases worked out by hand, and
``check``'s terrain rows (verify/check.py) on a verified plan over a kerb broken one row
at a time (a swing foot cut through the kerb's edge between knots, a planted foot lifted,
a foothold moved onto the riser or into a gap, a force outside its pyramid)."""

import json
import math

import numpy as np

from builders import make_scenario
from plans import solved_terrain_result
from quadruped_gui.files.results import validate_result
from quadruped_gui.nlp.sparse import Layout
from quadruped_gui.nlp.terrain_groups import (N_SAMPLES, StanceGap, StanceSlope, SwingClearance, TerrainContact,
                                              TerrainFriction, swing_rows)
from quadruped_gui.terrain import terrain_from_dict
from quadruped_gui.trajopt import QuadrupedNLP
from quadruped_gui.verify.check import check_result

#: a plane rising 0.1 m over 1 m along +x (slope 0.1) from x = 0, 10 m wide: on it h = 0.1 x
RAMP = terrain_from_dict({"edge_smoothing": 0.02, "features": [
    {"kind": "ramp", "start": [0.0, 0.0], "direction_deg": 0, "width": 10.0, "length": 1.0, "rise": 0.1}]})
GAP = terrain_from_dict({"edge_smoothing": 0.02, "features": [
    {"kind": "gap", "start": [1.0, 0.0], "direction_deg": 0, "width": 10.0, "length": 0.4}]})


def knots(feet_of_knot):
    """xs (K, 25) with the given (K, 4, 3) feet, the rest zero."""
    feet = np.asarray(feet_of_knot, float)
    xs = np.zeros((len(feet), 25))
    xs[:, 13:25] = feet.reshape(len(feet), 12)
    return xs


def test_a_stance_foot_on_the_ramp_is_on_its_surface_and_its_slope_is_its_gradient():
    contact = np.ones((3, 4), bool)
    feet = np.zeros((3, 4, 3))
    feet[1, :, 0] = 0.5
    feet[1, :, 2] = [0.05, 0.06, 0.05, 0.04]   # h = 0.05 at x = 0.5: on, 1 cm above, on, 1 cm below
    xs = knots(feet)
    g = TerrainContact(Layout(3), contact, RAMP)
    np.testing.assert_allclose(g.values(xs, None), [0.0, 0.01, 0.0, -0.01], atol=1e-12)
    contact[:, 1:] = False
    contact[1, 0] = True
    contact2 = np.zeros((4, 4), bool)
    contact2[1:3, 0] = True
    xs4 = knots(np.concatenate([feet, feet[1:2]]))
    slope = StanceSlope(Layout(4), contact2, RAMP, 30.0)
    np.testing.assert_allclose(slope.values(xs4, None), [0.1 ** 2], atol=1e-12)  # |∇h|² = 0.01
    np.testing.assert_allclose(slope.bounds()[1], [math.tan(math.radians(30.0)) ** 2])


def test_the_friction_rows_are_the_pyramid_on_the_ramps_normal():
    contact = np.zeros((2, 4), bool)
    contact[0, 0] = True
    feet = np.zeros((2, 4, 3))
    feet[:, 0] = (0.5, 0.0, 0.05)
    xs = knots(feet)
    r = math.sqrt(1.01)
    n = np.array([-0.1, 0.0, 1.0]) / r
    t1 = np.array([1.0, 0.0, 0.1]) / r
    us = np.zeros((1, 12))
    us[0, 0:3] = 100.0 * n + 20.0 * t1 + 5.0 * np.array([0.0, 1.0, 0.0])  # f·n = 100, f·t1 = 20, f·t2 = 5
    g = TerrainFriction(Layout(2), contact, RAMP, 0.5, 1000.0)
    np.testing.assert_allclose(g.values(xs, us), [100.0, 20 - 50, -20 - 50, 5 - 50, -5 - 50], atol=1e-9)
    lo, hi = g.bounds()
    np.testing.assert_allclose(lo[0], 0.0) and np.testing.assert_allclose(hi, [1000.0, 0, 0, 0, 0])


def test_swing_rows_sample_each_segment_and_ask_the_clearance_between_free_swing_knots():
    contact = np.ones((5, 4), bool)
    contact[1:4, 0] = False                       # leg 0 swings at knots 1, 2, 3
    knot, seg = swing_rows(contact, 0.03, 0.05)
    assert [(k, i) for k, i, _ in knot] == [(1, 0), (2, 0), (3, 0)]
    assert [c for _, _, c in knot] == [0.03, 0.05, 0.03]   # the middle knot: the swing height
    assert len(seg) == 4 * N_SAMPLES and {s for _, _, s, _ in seg} == {0.2, 0.4, 0.6, 0.8}
    need = {k: c for k, _, _, c in seg}
    assert need == {0: 0.0, 1: 0.03, 2: 0.03, 3: 0.0}        # 0 from and to the stance knots
    # on the ramp h = 0.1 x
    feet = np.zeros((5, 4, 3))
    feet[:, 0] = [(0.0, 0, 0), (0.2, 0, 0.06), (0.4, 0, 0.08), (0.6, 0, 0.09), (0.8, 0, 0.08)]
    g = SwingClearance(Layout(5), contact, RAMP, 0.03, 0.05)
    v = g.values(knots(feet), None)
    np.testing.assert_allclose(v[:3], [0.06 - 0.02, 0.08 - 0.04, 0.09 - 0.06], atol=1e-12)
    # the first sample between knots 1 and 2: (0.24, 0.064) over h = 0.024
    np.testing.assert_allclose(v[3 + N_SAMPLES], 0.064 - 0.024, atol=1e-12)


def test_the_gap_row_refuses_a_foothold_over_the_gap_and_its_rims_only():
    contact = np.zeros((4, 4), bool)
    contact[1:3, 0] = True
    feet = np.zeros((4, 4, 3))
    for x, inside in ((1.2, True), (0.995, True), (1.405, True), (0.985, False), (1.415, False), (3.0, False)):
        feet[:, 0, 0] = x
        g = StanceGap(Layout(4), contact, GAP)
        v = g.values(knots(feet), None)[0]
        assert (v > 0) == inside, (x, v)  # margin: half the edge smoothing beyond each sharp edge
    np.testing.assert_allclose(v, (0.2 + 0.01) ** 2 - 1.8 ** 2, rtol=1e-12)  # at u = 2, centre 0.2


def test_a_flat_scenario_builds_no_terrain_rows_and_a_terrain_one_replaces_the_ground_rows():
    flat = QuadrupedNLP(make_scenario())
    names = [g.name for g in flat.groups]
    assert names == ["dynamics", "final_orientation", "no_slip", "friction", "kinematics"]
    kerb = {"edge_smoothing": 0.02, "features": [{"kind": "box", "center": [3.0, 1.0], "size": [2.0, 3.0],
                                                   "height": 0.08}]}
    t = QuadrupedNLP(make_scenario(terrain=kerb))
    assert [g.name for g in t.groups] == ["dynamics", "final_orientation", "no_slip", "kinematics",
                                          "terrain_contact", "stance_slope", "swing_clearance", "terrain_friction"]


# check on a verified plan over the kerb ---------------------------------------------------

class TerrainPlan:
    def __init__(self):
        self.d = solved_terrain_result()
        self.x = np.array(self.d["x"])
        self.u = np.array(self.d["u"])
        self.contact = np.array(self.d["contact"], bool)
        self.K = len(self.x)

    def report(self):
        return check_result(validate_result(dict(self.d, x=self.x.tolist(), u=self.u.tolist())))

    def feet(self):
        return self.x[:, 13:25].reshape(self.K, 4, 3)


def assert_fails_naming(rep, name, may_also=("dynamics",)):
    assert not rep.passed
    assert name in rep.violated, rep.lines()
    assert set(rep.violated) <= {name, *may_also}, rep.lines()


def test_the_verified_kerb_plan_passes_with_every_terrain_row():
    rep = TerrainPlan().report()
    assert rep.passed, rep.lines()
    for name in ("terrain contact", "terrain slope", "swing clearance", "terrain friction"):
        assert name in rep.violations


def test_a_swing_foot_cut_through_the_kerb_edge_between_knots_fails_swing_clearance():
    plan = TerrainPlan()
    feet = plan.feet()
    for k in range(1, plan.K - 2):
        for i in range(4):
            if (not plan.contact[k, i] and not plan.contact[k + 1, i]
                    and feet[k, i, 0] < 1.99 and feet[k + 1, i, 0] > 2.02):
                break
        else:
            continue
        break
    else:
        raise AssertionError("no swing segment over the edge")
    # both knots exactly 3.1 cm above the surface (the clearance is 3 cm): the knots pass,
    # the straight segment between them runs into the kerb's edge
    feet[k, i, 2] = 0.031
    feet[k + 1, i, 2] = 0.08 + 0.031
    plan.x[:, 13:25] = feet.reshape(plan.K, 12)
    rep = plan.report()
    assert_fails_naming(rep, "swing clearance", may_also=("kinematics",))
    assert f"between knots {k} and {k + 1}" in rep.where["swing clearance"]


def test_a_planted_foot_lifted_a_millimetre_fails_terrain_contact():
    plan = TerrainPlan()
    k = plan.K // 2
    i = int(np.flatnonzero(plan.contact[k])[0])
    plan.x[k, 13 + 3 * i + 2] += 1e-3
    assert_fails_naming(plan.report(), "terrain contact")


def test_a_contact_run_moved_onto_the_riser_fails_terrain_slope():
    plan = TerrainPlan()
    feet = plan.feet()
    i = 0
    c = plan.contact[:, i]
    k0 = next(k for k in range(1, plan.K) if c[k] and not c[k - 1])
    k1 = k0
    while c[k1 + 1]:
        k1 += 1
    terrain = terrain_from_dict(plan.d["scenario"]["terrain"])
    feet[k0:k1 + 1, i, 0] = 2.0                     # on the kerb's edge: 0.04 m up a 2 cm band
    feet[k0:k1 + 1, i, 2] = terrain.height(2.0, feet[k0, i, 1])
    plan.x[:, 13:25] = feet.reshape(plan.K, 12)
    assert_fails_naming(plan.report(), "terrain slope", may_also=("dynamics", "kinematics", "swing clearance",
                                                                             "terrain friction"))


def test_a_force_outside_its_pyramid_on_the_normal_fails_terrain_friction():
    plan = TerrainPlan()
    k, i = np.unravel_index(np.argmax(np.where(plan.contact[:-1], plan.u[:, 2::3], -np.inf)), (plan.K - 1, 4))
    f = plan.u[k, 3 * i:3 * i + 3]
    f[1] = -1.05 * float(plan.d["model"]["friction"]) * f[2]
    assert_fails_naming(plan.report(), "terrain friction")


def test_the_warm_start_puts_a_flat_plans_feet_on_the_new_terrain():
    from quadruped_gui.nlp import warmstart
    from plans import solved_result
    flat = solved_result()
    kerb = {"edge_smoothing": 0.02, "features": [{"kind": "box", "center": [1.7, 1.0], "size": [0.8, 3.0],
                                                   "height": 0.04}]}
    nlp = QuadrupedNLP(make_scenario(goal=(1.3, 1.1, 0.42), goal_euler=(20.0, 0.0, 0.0),
                                     model={"swing_height": 0.05}, terrain=kerb))
    start = warmstart.prepare(flat, nlp)
    feet = start.x[1:-1, 13:25].reshape(-1, 4, 3)
    h = nlp.terrain.height(feet[..., 0], feet[..., 1])
    on = nlp.contact[1:-1]
    np.testing.assert_allclose(feet[..., 2][on], h[on], atol=1e-12)
    assert (feet[..., 2][~on] >= h[~on]).all() and np.abs(h[on]).max() > 0.03  # some on the block
