"""The terrain rows of the NLP (nlp/terrain_groups.py) on cases worked out by hand, and
``check``'s terrain rows (verify/check.py) on a verified plan over a kerb broken one row
at a time (a swing foot cut through the kerb's edge between knots, a planted foot lifted,
a foothold moved onto the riser or into a gap, a force outside its pyramid)."""

import json
import math

import numpy as np

from builders import EXAMPLES as EXAMPLES_DIR, make_scenario
from plans import solved_terrain_result
from quadruped_gui.files.results import validate_result
from quadruped_gui.nlp import terrain_groups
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
    g = SwingClearance(Layout(5), contact, RAMP, 0.03, 0.05, segments="samples")
    v = g.values(knots(feet), None)
    np.testing.assert_allclose(v[:3], [0.06 - 0.02, 0.08 - 0.04, 0.09 - 0.06], atol=1e-12)
    # the first sample between knots 1 and 2: (0.24, 0.064) over h = 0.024
    np.testing.assert_allclose(v[3 + N_SAMPLES], 0.064 - 0.024, atol=1e-12)
    # the solve's rows: one per segment, the smooth minimum of its samples' clearances, at
    # most log(N)/β below the least of them (so a row at its bound keeps every sample above it)
    soft = SwingClearance(Layout(5), contact, RAMP, 0.03, 0.05)
    w = soft.values(knots(feet), None)
    assert soft.n == 3 + 4 and soft.lower.tolist()[3:] == [0.0, 0.03, 0.03, 0.0]
    np.testing.assert_allclose(w[:3], v[:3], atol=1e-15)
    samples = v[3:].reshape(4, N_SAMPLES)
    beta = terrain_groups.SWING_SOFTMIN_BETA
    np.testing.assert_allclose(w[3:], -np.log(np.exp(-beta * samples).sum(axis=1)) / beta, atol=1e-12)
    assert np.all(w[3:] <= samples.min(axis=1)) and np.all(w[3:] >= samples.min(axis=1) - np.log(N_SAMPLES) / beta)


def test_a_segment_cut_through_a_kerbs_edge_between_knots_breaks_its_one_row():
    # knots before and on an 8 cm kerb at x = 2, both 3 cm above the ground under them: the
    # straight segment between them passes through the edge, which its one row sees
    kerb = terrain_from_dict({"edge_smoothing": 0.02, "features": [
        {"kind": "box", "center": [3.0, 0.0], "size": [2.0, 10.0], "height": 0.08}]})
    contact = np.ones((4, 4), bool)
    contact[1:3, 0] = False
    feet = np.zeros((4, 4, 3))
    feet[:, 0] = [(1.8, 0, 0), (1.9, 0, 0.031), (2.1, 0, 0.111), (2.2, 0, 0.08)]
    g = SwingClearance(Layout(4), contact, kerb, 0.03)
    v = g.values(knots(feet), None)
    assert np.all(v[:2] >= 0.03)                        # the knots are clear
    assert v[g.nk + 1] < 0.0                             # the segment from knot 1 to 2 is not
    feet[1:3, 0, 2] += 0.1                               # lifted 10 cm it clears the edge
    assert g.values(knots(feet), None)[g.nk + 1] > 0.03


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
                                          "terrain_contact", "stance_slope", "stance_edge", "swing_clearance",
                                          "terrain_friction"]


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
            if (not plan.contact[k, i] and feet[k, i, 0] < 1.99 and feet[k + 1, i, 0] > 2.02):
                break
        else:
            continue
        break
    else:
        raise AssertionError("no swing segment over the edge")
    # the swing knot 3.1 cm above the ground before the kerb (the clearance is 3 cm), the
    # next knot on the kerb's top 3.1 cm above it or planted there: the knots pass, the
    # straight segment between them runs into the kerb's edge
    feet[k, i, 2] = 0.031
    feet[k + 1, i, 2] = 0.08 + (0.0 if plan.contact[k + 1, i] else 0.031)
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


# the rows written from the terrain's edge terms (nlp/terrain_terms.py) -------------------

STAIRS = terrain_from_dict({"edge_smoothing": 0.02, "features": [
    {"kind": "stairs", "start": [2.0, 1.0], "direction_deg": 0, "width": 3.0, "run": 0.35, "rise": 0.05, "count": 3},
    {"kind": "box", "center": [4.05, 1.0], "size": [2.0, 3.0], "height": 0.15},
    {"kind": "ramp", "start": [0.0, -3.0], "direction_deg": 35.0, "width": 1.0, "length": 1.0, "rise": 0.2},
    {"kind": "box", "center": [0.5, 3.0], "size": [0.6, 0.4], "height": -0.1, "yaw_deg": 25.0},
    {"kind": "gap", "start": [1.0, 1.0], "direction_deg": 0, "width": 3.0, "length": 0.3}]})


def test_the_edge_terms_sum_to_the_solid_terrain_and_the_stairs_top_cancels_the_landing_rise():
    from quadruped_gui.nlp.terrain_groups import solid_terrain
    from quadruped_gui.nlp.terrain_terms import Envelope, terms
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-1, 6, 50000), rng.uniform(-4, 4, 50000)
    np.testing.assert_allclose(Envelope(STAIRS, 0.0).height(x, y), solid_terrain(STAIRS).height(x, y), atol=1e-12)
    steps = sorted(round(t.at, 9) for t in terms(STAIRS) if t.kind == "step" and t.c == 1.0)
    assert 3.05 not in steps and steps[:3] == [2.0, 2.35, 2.7]  # the −0.15 at 3.05 and the +0.15 cancel


#: turned features of every kind, overlapping, with their blends under the sampled points
TURNED = {"edge_smoothing": 0.03, "features": [
    {"kind": "box", "center": [1, 1], "size": [1, 0.5], "height": 0.1, "yaw_deg": 30},
    {"kind": "ramp", "start": [0.5, 0.2], "direction_deg": 70, "width": 1.0, "length": 0.8, "rise": 0.2},
    {"kind": "stairs", "start": [1.2, 0.5], "direction_deg": -40, "width": 1.0, "run": 0.3, "rise": 0.05,
     "count": 3},
    {"kind": "gap", "start": [0.2, 1.5], "direction_deg": 120, "width": 0.7, "length": 0.3}]}


def test_the_terms_summed_at_once_are_the_terrains_height_and_its_derivatives_to_rounding():
    # (the stance rows' FeetCache evaluates the terrain so, gaps included; e = 0 is the sharp terrain)
    from quadruped_gui.nlp.terrain_terms import TermSum, terms
    rng = np.random.default_rng(7)
    x, y = rng.uniform(-1, 3, 40000), rng.uniform(-1, 3, 40000)
    for e in (0.03, 0.0):
        terrain = terrain_from_dict(dict(TURNED, edge_smoothing=e))
        h, g, hess, third = TermSum(terms(terrain, gaps=True), e, e).evaluate(x, y, third=True)
        h0, g0, hess0 = terrain.evaluate(x, y)
        for a, b in ((h, h0), (g, g0), (hess, hess0), (third, terrain.third(x, y))):
            assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max())


def test_the_convex_part_in_closed_form_is_the_eigen_decompositions():
    from quadruped_gui.nlp.terrain_groups import convex_part
    rng = np.random.default_rng(8)
    m = rng.standard_normal((2000, 2, 2))
    m = m + np.swapaxes(m, 1, 2)
    m[:4] = [np.zeros((2, 2)), np.diag([1.0, 2.0]), np.diag([-1.0, -2.0]), np.diag([0.0, -1.0])]
    w, v = np.linalg.eigh(m)
    np.testing.assert_allclose(convex_part(m), np.einsum("nij,nj,nkj->nik", v, np.maximum(w, 0.0), v),
                               atol=1e-13)


def test_the_swing_envelope_is_never_below_the_terrain_and_smooths_its_edges():
    from quadruped_gui.nlp.terrain_groups import solid_terrain
    from quadruped_gui.nlp.terrain_terms import Envelope
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-1, 6, 200000), rng.uniform(-4, 4, 200000)
    solid = solid_terrain(STAIRS)
    env = Envelope(STAIRS, 0.1)
    assert (env.height(x, y) - solid.height(x, y)).min() >= -1e-12
    # along the stairs' line the curvature is that of a 10 cm blend, not a 2 cm one
    xs = np.linspace(1.5, 3.5, 4001)
    ys = np.full_like(xs, 1.0)
    assert np.abs(env.evaluate(xs, ys)[2][:, 0, 0]).max() < 0.1 * np.abs(solid.evaluate(xs, ys)[2][:, 0, 0]).max()
    # far from every edge it is the terrain (on the stairs' treads and the landing)
    for px in (2.2, 2.5, 2.9, 3.5):
        np.testing.assert_allclose(env.height([px], [1.0]), solid.height([px], [1.0]), atol=1e-12)


def _fd_check(g, lay, xs, lam, eps=1e-6):
    """The group's Jacobian and Hessian against central differences in the feet's
    coordinates (its only variables)."""
    from scipy import sparse as sp

    def dense(blocks, raw):
        rows = np.concatenate([b.rows() for b in blocks.values()])
        cols = np.concatenate([b.cols() for b in blocks.values()])
        return sp.coo_matrix((np.concatenate(raw), (rows, cols)), shape=(g.n if blocks is g.jac else lay.n,
                                                                          lay.n)).toarray()

    def jac(xs):
        return dense(g.jac, g.jac_values(xs, None))

    j = jac(xs)
    a = dense(g.hess, g.hess_values(xs, None, lam))
    hess = a + a.T - np.diag(np.diag(a))
    for k in range(len(xs)):
        for c in range(13, 25):
            d = np.zeros_like(xs)
            d[k, c] = eps
            col = lay.x(np.array([k]), c)[0]
            fd = (g.values(xs + d, None) - g.values(xs - d, None)) / (2 * eps)
            np.testing.assert_allclose(j[:, col], fd, atol=1e-6 * max(1.0, np.abs(fd).max()))
            hfd = (jac(xs + d).T @ lam - jac(xs - d).T @ lam) / (2 * eps)
            np.testing.assert_allclose(hess[:, col], hfd, atol=1e-5 * max(1.0, np.abs(hfd).max()))


def test_the_edge_rows_refuse_footholds_on_a_steep_edge_and_their_derivatives_match_differences():
    from quadruped_gui.nlp.terrain_groups import EDGE_MARGIN, StanceEdge
    from quadruped_gui.nlp.terrain_terms import edge_zones
    zones = edge_zones(STAIRS, 30.0, EDGE_MARGIN)
    # the three risers, the landing's far edge, the ramp's fall at its end and the pit's two
    # edges (the ramp's foot and top are kinks; its side edges and the boxes' sides are left
    # to the slope rows)
    assert len(zones) == 7
    contact = np.zeros((4, 4), bool)
    contact[1:3, 0] = True
    feet = np.zeros((4, 4, 3))
    feet[:, 0, 1] = 1.0
    half = 0.01 + EDGE_MARGIN
    for x, inside in ((2.35, True), (2.35 + 0.99 * half, True), (2.35 - 0.99 * half, True),
                      (2.35 + 1.01 * half, False), (2.2, False), (5.0, False)):
        feet[:, 0, 0] = x
        g = StanceEdge(Layout(4), contact, STAIRS, zones)
        v = g.values(knots(feet), None)
        assert (v.max() > 0) == inside, (x, v)
    assert v.min() > -0.75  # bounded far from the edges
    rng = np.random.default_rng(4)
    feet = np.zeros((4, 4, 3))
    feet[:, :, 0] = rng.uniform(1.9, 2.8, (4, 4))
    feet[:, :, 1] = rng.uniform(-0.8, 2.8, (4, 4))
    contact = np.zeros((4, 4), bool)
    contact[1:3] = True
    g = StanceEdge(Layout(4), contact, STAIRS, zones)
    _fd_check(g, Layout(4), knots(feet), rng.standard_normal(g.n))


def test_the_initial_guess_stands_every_foothold_off_the_steep_edges():
    from quadruped_gui.nlp.terrain_groups import EDGE_MARGIN
    from quadruped_gui.nlp.terrain_terms import edge_zones
    d = json.loads((EXAMPLES_DIR / "stairs.json").read_text())
    from quadruped_gui.files.scenario import scenario_from_dict
    nlp = QuadrupedNLP(scenario_from_dict(d))
    xs, _ = nlp.lay.split(nlp.initial_guess())
    feet = xs[1:-1, 13:25].reshape(-1, 4, 3)
    on = nlp.contact[1:-1]
    for z in edge_zones(nlp.terrain, 30.0, EDGE_MARGIN):
        assert not z.inside(feet[..., 0][on], feet[..., 1][on]).any()
    # and the swing feet above the swing rows' surface with the clearance
    from quadruped_gui.nlp.terrain_groups import swing_surface
    hs = swing_surface(nlp.terrain).height(feet[..., 0], feet[..., 1])
    assert (feet[..., 2][~on] - hs[~on] >= nlp.model.swing_clearance - 1e-12).all()


def test_the_swing_rows_give_the_hessian_the_convex_part_of_their_exact_blocks():
    """IPOPT corrected the inertia of every iteration's KKT matrix for the swing rows'
    curvature over the edges (nothing else bends a swing foot's x, y): the solve takes each
    row's 2 × 2 block without its negative eigenvalue."""
    from quadruped_gui.nlp import terrain_groups
    from quadruped_gui.nlp.terrain_groups import convex_part, swing_surface
    contact = np.ones((5, 4), bool)
    contact[1:4, 0] = False
    rng = np.random.default_rng(2)
    feet = np.zeros((5, 4, 3))
    feet[:, :, 0] = rng.uniform(1.9, 3.2, (5, 4))
    feet[:, :, 1] = rng.uniform(0.0, 2.0, (5, 4))
    feet[1:4, 0, 0] = [1.93, 1.96, 2.33]  # in the first two risers' 10 cm blends
    xs = knots(feet)
    g = SwingClearance(Layout(5), contact, swing_surface(STAIRS), 0.03)
    lam = np.abs(rng.standard_normal(g.n))
    convex = g.hess_parts(xs, None, lam)
    try:
        terrain_groups.SWING_HESSIAN = "exact"
        exact = g.hess_parts(xs, None, lam)
    finally:
        terrain_groups.SWING_HESSIAN = "convex"
    np.testing.assert_allclose(convex["knot"], convex_part(exact["knot"]), atol=1e-12)
    for block in convex["knot"]:
        w = np.linalg.eigvalsh(block)
        assert w.min() >= -1e-9
    assert any(np.linalg.eigvalsh(b).min() < -1e-6 for b in exact["knot"])  # some were indefinite
    psd = np.array([[2.0, 0.5], [0.5, 1.0]])
    np.testing.assert_allclose(convex_part(psd[None])[0], psd, atol=1e-12)


def test_the_swing_envelopes_gradient_and_hessian_match_differences():
    from quadruped_gui.nlp.terrain_terms import Envelope
    env = Envelope(STAIRS, 0.1)
    rng = np.random.default_rng(6)
    x, y = rng.uniform(-1, 6, 20000), rng.uniform(-4, 4, 20000)
    e = 1e-6
    _, g, H = env.evaluate(x, y)
    gfd = np.stack([env.height(x + e, y) - env.height(x - e, y), env.height(x, y + e) - env.height(x, y - e)], -1)
    Hfd = np.stack([env.gradient(x + e, y) - env.gradient(x - e, y), env.gradient(x, y + e) - env.gradient(x, y - e)], -1)
    np.testing.assert_allclose(g, gfd / (2 * e), atol=1e-6 * np.abs(g).max())
    np.testing.assert_allclose(H, Hfd / (2 * e), atol=1e-6 * np.abs(H).max())
    assert np.abs(H).max() > 10.0  # the points reach the blends
