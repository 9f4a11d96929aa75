"""Each constraint group (and the regulariser) on small cases worked out by hand.

The expected numbers are written out here from the equations (a robot at rest carries
its weight, a force on a friction face, a foot on its box's corner, a known quaternion
product…), not taken from the code.  Groups with compiled kernels are checked on both
paths: the numpy blocks and the kernels (which the solves in the window use).
"""

import math

import numpy as np
import pytest

from quadruped_gui.nlp.accurate import N_MID, AccurateDynamics
from quadruped_gui.nlp.groups import (Dynamics, FinalOrientation, Friction, Kinematics, NoSlip, Regulariser,
                                      UnitQuaternion)
from quadruped_gui.nlp.sparse import Layout
from quadruped_gui.srbd import Model

R = math.sqrt(0.5)

#: a robot whose numbers are easy by hand: m g = 100 N, I = diag(1, 2, 3), the LF foot
#: at (0.3, 0.2, −0.4) from the CoM, the four feet symmetric about it
MODEL = Model(mass=10.0, gravity=10.0, inertia=((1.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 3.0)),
              body_size=(1.0, 0.5, 0.2), lf_xy=(0.3, 0.2), leg_height=0.3, lf_to_lh=0.6, lf_to_rf=0.4,
              friction=0.5)
#: the nominal feet (LF LH RF RH) relative to the CoM, by hand from the fields above
FEET = np.array([[0.3, 0.2, -0.4], [-0.3, 0.2, -0.4], [0.3, -0.2, -0.4], [-0.3, -0.2, -0.4]])
DT = 0.1


def state(p=(1.0, 2.0, 0.4), v=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0), feet=None):
    """One knot's 25 states; feet (4, 3) world, default the nominal stance of an unrotated body."""
    p = np.asarray(p, float)
    feet = p + FEET if feet is None else np.asarray(feet, float)
    return np.concatenate([p, v, q, w, feet.ravel()])


def forces(*legs):
    """u (12,) from up to four (fx, fy, fz); missing legs push nothing."""
    u = np.zeros(12)
    for i, f in enumerate(legs):
        u[3 * i:3 * i + 3] = f
    return u


def both_paths(group, *args):
    """The group's values from its numpy blocks and, if it has them, from its kernels."""
    out = [group.values(*args)]
    if group.has_kernels:
        buf = np.full(group.n, np.nan)
        group.fill_values(*args, buf)
        out.append(buf)
    return out


def assert_rows(group, args, expected, rows=slice(None)):
    for values in both_paths(group, *args):
        np.testing.assert_allclose(values[rows], expected, rtol=0.0, atol=1e-12)


def test_model_numbers_used_here():
    np.testing.assert_allclose(MODEL.nominal_feet, FEET, atol=1e-15)
    assert MODEL.weight == 100.0


# Dynamics (explicit Euler, exponential quaternion step) --------------------------------

def dyn():
    return Dynamics(Layout(2), MODEL, DT)


def test_dynamics_of_a_robot_at_rest_is_its_weight_shared_by_the_feet():
    x = state()
    xs = np.stack([x, x])
    us = forces(*[(0.0, 0.0, 25.0)] * 4)[None]
    assert_rows(dyn(), (xs, us), np.zeros(13))
    # twice the weight: the velocity row is short of the 10 m/s² upward acceleration by dt
    us2 = forces(*[(0.0, 0.0, 50.0)] * 4)[None]
    assert_rows(dyn(), (xs, us2), [0.0, 0.0, -1.0], rows=slice(3, 6))
    # no force at all: free fall, v_{k+1} = v_k − g dt; p moves with v_k
    x1 = state(p=(1.0 + 0.1, 2.0, 0.4 + 0.2), v=(1.0, 0.0, 2.0 - 1.0))
    assert_rows(dyn(), (np.stack([state(v=(1.0, 0.0, 2.0)), x1]), np.zeros((1, 12))), np.zeros(13))


def test_dynamics_torque_of_one_foot_and_its_body_frame():
    # The LF foot alone carries the weight: τ = r × f = (0.2·100, −0.3·100, 0) = (20, −30, 0),
    # ω̇ = I⁻¹ τ = (20, −15, 0); with ω_{k+1} = ω_k the ω rows are −dt ω̇.
    x = state()
    us = forces((0.0, 0.0, 100.0))[None]
    assert_rows(dyn(), (np.stack([x, x]), us), [0.0] * 10 + [-2.0, 1.5, 0.0])
    # The body turned 90° about z (the feet kept in the world): Rᵀτ = (−30, −20, 0) in
    # the body, ω̇ = (−30, −10, 0).
    xr = state(q=(R, 0.0, 0.0, R), feet=np.array([1.0, 2.0, 0.4]) + FEET)
    assert_rows(dyn(), (np.stack([xr, xr]), us), [3.0, 1.0, 0.0], rows=slice(10, 13))


def test_dynamics_gyroscopic_term():
    # ω = (1, 1, 0): Iω = (1, 2, 0), ω × Iω = (0, 0, 1), ω̇ = −I⁻¹(0, 0, 1) = (0, 0, −1/3)
    x = state(w=(1.0, 1.0, 0.0))
    assert_rows(dyn(), (np.stack([x, x]), np.zeros((1, 12))), [0.0, 0.0, DT / 3.0], rows=slice(10, 13))


def test_dynamics_quaternion_step_is_a_known_product():
    # q_k = 90° about x, ω = (0, 0, 2): exp(½ ω dt) = (cos 0.1, 0, 0, sin 0.1) and
    # (a0, a1, 0, 0) ⊗ (b0, 0, 0, b3) = (a0 b0, a1 b0, −a1 b3, a0 b3).
    c, s = math.cos(0.1), math.sin(0.1)
    q1 = (R * c, R * c, -R * s, R * s)
    x0 = state(q=(R, R, 0.0, 0.0), w=(0.0, 0.0, 2.0))
    x1 = state(q=q1, w=(0.0, 0.0, 2.0))
    us = np.zeros((1, 12))
    x1[0:6] = x0[0:6] + [0.0, 0.0, 0.0, 0.0, 0.0, -1.0]  # (free fall from rest)
    assert_rows(dyn(), (np.stack([x0, x1]), us), np.zeros(13))
    # q_{k+1} left at q_k: the rows are q_k minus that product
    x1[6:10] = x0[6:10]
    assert_rows(dyn(), (np.stack([x0, x1]), us), [R - R * c, R - R * c, R * s, -R * s], rows=slice(6, 10))


# The accurate transcription ----------------------------------------------------------

def acc():
    return AccurateDynamics(Layout(2, N_MID), MODEL, DT)


def test_accurate_rest_free_fall_and_a_steady_spin_are_exact():
    x = state()
    rest = np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    assert_rows(acc(), (np.stack([x, x]), forces(*[(0.0, 0.0, 25.0)] * 4)[None], rest), np.zeros(20))
    # Free fall with v_k = (1, 0, 2): p_{k+1} = p_k + v_k h − ½ g h² = p_k + (0.1, 0, 0.15),
    # v_{k+1} = (1, 0, 1); spinning about the principal axis z at 2 rad/s (no gyroscopic
    # term): q_{k+1} = (cos 0.1, 0, 0, sin 0.1), the midpoint (cos 0.05, 0, 0, sin 0.05).
    w = (0.0, 0.0, 2.0)
    x0 = state(v=(1.0, 0.0, 2.0), w=w)
    x1 = state(p=(1.1, 2.0, 0.55), v=(1.0, 0.0, 1.0), q=(math.cos(0.1), 0.0, 0.0, math.sin(0.1)), w=w,
               feet=x0[13:].reshape(4, 3))
    mid = np.array([[math.cos(0.05), 0.0, 0.0, math.sin(0.05), *w]])
    assert_rows(acc(), (np.stack([x0, x1]), np.zeros((1, 12)), mid), np.zeros(20))


def test_accurate_torque_follows_the_com_through_the_step():
    # The LF foot carries the weight (no net acceleration) while the CoM moves at 1 m/s
    # along x: r(t) = (0.3 − t, 0.2, −0.4), τ(t) = (20, −30 + 100 t, 0),
    # g(t) = I⁻¹τ = (20, −15 + 50 t, 0): g_0 = (20, −15, 0), g_m = (20, −12.5, 0),
    # g_1 = (20, −10, 0).  With ω held at 0: ω rows −h/6 (g_0 + 4 g_m + g_1) = (−2, 1.25, 0),
    # ω_m rows −h/8 (g_0 − g_1) = (0, 0.0625, 0); the rest is exact.
    x0 = state(v=(1.0, 0.0, 0.0))
    x1 = state(p=(1.1, 2.0, 0.4), v=(1.0, 0.0, 0.0), feet=x0[13:].reshape(4, 3))
    rest = np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    expected = [0.0] * 10 + [-2.0, 1.25, 0.0] + [0.0, 0.0625, 0.0] + [0.0] * 4
    assert_rows(acc(), (np.stack([x0, x1]), forces((0.0, 0.0, 100.0))[None], rest), expected)


# The other groups --------------------------------------------------------------------

def test_final_orientation_is_the_vector_part_of_the_remaining_turn():
    q_goal = np.array([R, 0.0, 0.0, R])  # 90° about z
    g = FinalOrientation(Layout(2), q_goal)
    xs = np.stack([state(), state(q=q_goal)])
    assert_rows(g, (xs, None), np.zeros(3))
    xs[1, 6:10] = -q_goal  # the same rotation
    assert_rows(g, (xs, None), np.zeros(3))
    xs[1, 6:10] = (1.0, 0.0, 0.0, 0.0)  # q_goal⁻¹ ⊗ 1 = (√½, 0, 0, −√½)
    assert_rows(g, (xs, None), [0.0, 0.0, -R])


def test_no_slip_rows_only_for_feet_down_at_both_knots():
    contact = np.array([[True, True, False, True], [True, False, False, True], [True, True, True, True]])
    g = NoSlip(Layout(3), contact)
    assert g.n == 2 * 4  # (k 0: LF, RH) (k 1: LF, RH)
    xs = np.stack([state(), state(), state()])
    assert_rows(g, (xs, None), np.zeros(8))
    xs[1, 13:16] += (0.01, -0.02, 0.5)  # LF slides at knot 1 (z is the ground's business)
    xs[1, 16:19] += (0.3, 0.3, 0.0)  # LH in the air at knot 1: no rows
    assert_rows(g, (xs, None), [0.01, -0.02, 0.0, 0.0, -0.01, 0.02, 0.0, 0.0])


def test_friction_on_a_face_is_zero_inside_negative():
    contact = np.array([[True, False, False, True], [True, True, True, True]])
    g = Friction(Layout(2), contact, MODEL.friction)
    assert g.n == 8
    lo, hi = g.bounds()
    assert (lo <= -1e19).all() and (hi == 0.0).all()  # (IPOPT reads ≤ −1e19 as no bound)
    # rows per leg: f_x − μ f_z, −f_x − μ f_z, f_y − μ f_z, −f_y − μ f_z with μ = 0.5
    us = forces((50.0, 0.0, 100.0), (9.0, 9.0, 9.0), (9.0, 9.0, 9.0), (10.0, -20.0, 100.0))[None]
    assert_rows(g, (None, us), [0.0, -100.0, -50.0, -50.0, -40.0, -60.0, -70.0, -30.0])
    us = forces((0.0, -51.0, 100.0))[None]  # 2 % outside the −y face
    assert_rows(g, (None, us), [-50.0, -50.0, -101.0, 1.0], rows=slice(0, 4))


def test_kinematic_box_corner_and_a_turned_body():
    g = Kinematics(Layout(1), MODEL)
    lo, hi = g.bounds()
    # LF: nominal (0.3, 0.2, −0.4) ± half the body (0.5, 0.25) in x, y; z from −1.3 to
    # −0.7 times the standing height 0.4
    np.testing.assert_allclose(lo[:3], [-0.2, -0.05, -0.52], atol=1e-15)
    np.testing.assert_allclose(hi[:3], [0.8, 0.45, -0.28], atol=1e-15)
    np.testing.assert_allclose(lo[9:], [-0.8, -0.45, -0.52], atol=1e-15)  # RH
    p = np.array([1.0, 2.0, 0.4])
    feet = p + FEET
    feet[0] = p + (0.8, 0.45, -0.28)  # LF exactly at its box's upper corner
    assert_rows(g, (state(feet=feet)[None], None), [0.8, 0.45, -0.28], rows=slice(0, 3))
    # turned 90° about z: a world offset d is (d_y, −d_x, d_z) in the body
    feet[0] = p + (-0.2, 0.3, -0.4)
    assert_rows(g, (state(q=(R, 0.0, 0.0, R), feet=feet)[None], None), [0.3, 0.2, -0.4], rows=slice(0, 3))


def test_unit_quaternion_rows_from_the_second_knot():
    g = UnitQuaternion(Layout(3))
    xs = np.stack([state(q=(2.0, 0.0, 0.0, 0.0)), state(q=(0.6, 0.8, 0.0, 0.0)), state(q=(1.0, 0.0, 0.0, 1.0))])
    assert_rows(g, (xs, None), [0.0, 1.0])
    xs[1, 6:10] = (0.6, 0.0, 0.0, 0.0)
    assert_rows(g, (xs, None), [-0.64, 1.0])


@pytest.mark.parametrize("weights, expected", [
    ((1.0, 0, 0, 0, 0), DT * (1.0 + 0.25)),   # w_f dt Σ|f/mg|²: f_z = 100 then 50 N, m g = 100 N
    ((0, 1.0, 0, 0, 0), 0.25),                # w_df Σ|Δf/mg|²: one change of 50 N
    ((0, 0, 1.0, 0, 0), DT * (1.0 + 4.0)),    # w_ω dt Σ|ω|²: ω = (1, 0, 0), (0, 2, 0), 0
    ((0, 0, 0, 1.0, 0), 1.0 + 4.0 + 4.0),     # w_dω Σ|Δω|²: (−1, 2, 0), (0, −2, 0)
    ((0, 0, 0, 0, 1.0), DT * 0.8),            # w_q dt Σ|q − q̄|²: (0.6, 0.8, 0, 0) against 1
])
def test_regulariser_terms(weights, expected):
    lay = Layout(3)
    q_ref = np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))
    reg = Regulariser(lay, MODEL, DT, *weights, q_ref=q_ref)
    xs = np.stack([state(w=(1.0, 0.0, 0.0)), state(q=(0.6, 0.8, 0.0, 0.0), w=(0.0, 2.0, 0.0)), state()])
    us = np.stack([forces((0.0, 0.0, 100.0)), forces((0.0, 0.0, 50.0))])
    z = np.concatenate([xs.ravel(), us.ravel()])
    assert reg.value(z) == pytest.approx(expected, abs=1e-12)
    # a quadratic: its value is ½ (z − z_ref)ᵀ H (z − z_ref), and its gradient H (z − z_ref)
    h = np.zeros((lay.n, lay.n))
    np.add.at(h, (reg.h_rows, reg.h_cols), reg.h_vals)
    h = h + np.tril(h, -1).T  # (the declared entries are the lower triangle)
    ref = np.zeros(lay.n)
    ref[lay.x(np.arange(3))[:, None] + 6 + np.arange(4)] = q_ref if weights[4] else 0.0
    e = z - ref
    assert 0.5 * e @ h @ e == pytest.approx(expected, abs=1e-12)
    np.testing.assert_allclose(reg.gradient(z), h @ e, atol=1e-12)
