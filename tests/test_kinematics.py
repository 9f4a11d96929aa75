"""model/kinematics.py: the 3-DoF leg's forward and inverse kinematics, Jacobian, torques, speeds."""

from __future__ import annotations

import numpy as np
import pytest

from quadruped_gui.model.kinematics import (foot_jacobian, foot_position, inverse_kinematics, joint_speeds,
                                            joint_torques, knee_position, singularity)
from quadruped_gui.model.robot import Joint, Leg, library_ids, library_robot


def make_leg(name="LF", knee="backward", d=0.08, hfe=(0.0, 0.0), l1=0.25, l2=0.22, ranges=None):
    ranges = ranges or [(-0.8, 0.8), (-1.5, 3.5), (-2.7, -0.3) if knee == "backward" else (0.3, 2.7)]
    joints = tuple(Joint(lower=a, upper=b, torque=30.0, speed=20.0) for a, b in ranges)
    return Leg(name=name, hip=(0.2, 0.05, 0.0), foot=(0.2, 0.13, -0.4), hfe_offset=hfe, abduction_offset=d,
               thigh=l1, shank=l2, knee=knee, foot_radius=0.02, joints=joints)


LEGS = [make_leg(n, k, hfe=h) for n in ("LF", "RH") for k in ("backward", "forward")
        for h in ((0.0, 0.0), (0.06, -0.02))]
IDS = [f"{g.name}-{g.knee}-{'offset' if g.hfe_offset[0] else 'plain'}" for g in LEGS]


def random_q(leg, n, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(leg.lower, leg.upper, size=(n, 3))
    return q[(np.abs(np.sin(q[:, 2])) > 0.1)]


@pytest.mark.parametrize("leg", LEGS, ids=IDS)
def test_inverse_of_forward_is_the_identity_within_the_ranges(leg):
    q = random_q(leg, 400)
    p = foot_position(leg, q)
    below = (leg.hfe_offset[1] - leg.thigh * np.cos(q[:, 1]) - leg.shank * np.cos(q[:, 1] + q[:, 2])) < -0.02
    ik = inverse_kinematics(leg, p[below])
    assert below.sum() > 100
    assert ik.reachable.all() and ik.in_range.all()
    np.testing.assert_allclose(ik.q, q[below], atol=1e-9)
    np.testing.assert_allclose(foot_position(leg, ik.q), p[below], atol=1e-12)


@pytest.mark.parametrize("leg", LEGS, ids=IDS)
def test_jacobian_against_finite_differences(leg):
    q = random_q(leg, 50, seed=1)
    J = foot_jacobian(leg, q)
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (foot_position(leg, q + e) - foot_position(leg, q - e)) / (2 * h)
        np.testing.assert_allclose(J[:, :, k], fd, atol=1e-8)


@pytest.mark.parametrize("leg", LEGS, ids=IDS)
def test_torques_do_the_virtual_work_of_the_force(leg):
    """τ·dq = F·dp with F = −Rᵀ f the foot's force on the ground in the base frame."""
    rng = np.random.default_rng(2)
    q = random_q(leg, 40, seed=2)
    f = rng.normal(size=(len(q), 3)) * 100
    angles = rng.normal(size=(len(q), 3)) * 0.3
    R = np.stack([rotation(a) for a in angles])
    tau = joint_torques(leg, q, f, R)
    dq = rng.normal(size=q.shape) * 1e-7
    dp = foot_position(leg, q + dq) - foot_position(leg, q)
    F = -np.einsum("kji,kj->ki", R, f)
    np.testing.assert_allclose(np.sum(tau * dq, axis=1), np.sum(F * dp, axis=1), rtol=1e-5, atol=1e-12)


def rotation(a):
    cx, sx, cy, sy, cz, sz = np.cos(a[0]), np.sin(a[0]), np.cos(a[1]), np.sin(a[1]), np.cos(a[2]), np.sin(a[2])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


@pytest.mark.parametrize("leg", LEGS, ids=IDS)
def test_joint_speeds_move_the_foot_at_the_velocity(leg):
    q = random_q(leg, 30, seed=3)
    v = np.random.default_rng(3).normal(size=q.shape)
    qd = joint_speeds(leg, q, v)
    h = 1e-7
    np.testing.assert_allclose((foot_position(leg, q + h * qd) - foot_position(leg, q - h * qd)) / (2 * h), v,
                               atol=1e-6)


def test_a_straight_leg_under_the_hip():
    leg = make_leg("LF", d=0.08, l1=0.25, l2=0.22, ranges=[(-0.8, 0.8), (-1.5, 3.5), (-2.7, 0.1)])
    np.testing.assert_allclose(foot_position(leg, [0, 0, 0]), [0.0, 0.08, -0.47], atol=1e-15)
    right = make_leg("RF", d=0.08)
    np.testing.assert_allclose(foot_position(right, [0, 0, 0]), [0.0, -0.08, -0.47], atol=1e-15)
    assert singularity(leg, [0, 0, 0]) == "stretched"
    ik = inverse_kinematics(leg, [0.0, 0.08, -0.47])
    assert ik.reachable and ik.singular == "stretched"
    np.testing.assert_allclose(ik.q, [0, 0, 0], atol=1e-7)
    # a straight leg holding 100 N: the force passes through the hip flexion and knee axes; the
    # ground's push 8 cm outwards of the abduction axis (+8 N·m about x) is held by −8 N·m there
    tau = joint_torques(leg, [0, 0, 0], [0, 0, 100.0])
    np.testing.assert_allclose(tau, [-100.0 * 0.08, 0.0, 0.0], atol=1e-12)


def test_a_90_degree_knee():
    """Thigh straight down, knee at −90°: the shank points forward (a backward knee)."""
    leg = make_leg("LF", d=0.0, l1=0.3, l2=0.2)
    q = [0.0, 0.0, -np.pi / 2]
    np.testing.assert_allclose(knee_position(leg, q), [0, 0, -0.3], atol=1e-15)
    np.testing.assert_allclose(foot_position(leg, q), [0.2, 0, -0.3], atol=1e-15)
    ik = inverse_kinematics(leg, [0.2, 0.0, -0.3])
    np.testing.assert_allclose(ik.q, q, atol=1e-12)
    # a vertical ground force of 100 N: the knee holds 100 N × 0.2 m, the hip the same arm
    tau = joint_torques(leg, q, [0, 0, 100.0])
    np.testing.assert_allclose(tau, [0.0, 20.0, 20.0], atol=1e-12)
    # the forward knee reaches the same foot with the knee in front
    fwd = make_leg("LF", knee="forward", d=0.0, l1=0.3, l2=0.2)
    ik = inverse_kinematics(fwd, [0.0, 0.0, -0.36])
    assert ik.q[2] > 0 and knee_position(fwd, ik.q)[0] > 0
    np.testing.assert_allclose(foot_position(fwd, ik.q), [0.0, 0.0, -0.36], atol=1e-12)


def test_unreachable_feet_are_reported_with_their_excess_not_nan():
    leg = make_leg("LF", d=0.08, l1=0.25, l2=0.22)
    p = np.array([[0.0, 0.08, -0.60], [0.0, 0.03, 0.0], [0.0, 0.08, -0.01]])
    ik = inverse_kinematics(leg, p)
    assert np.isfinite(ik.q).all()
    assert list(ik.reachable) == [False, False, False]
    np.testing.assert_allclose(ik.excess[0], 0.60 - 0.47, atol=1e-12)
    assert ik.excess[1] > 0 and ik.excess[2] > 0


def test_a_foot_on_the_abduction_axis_is_reported():
    leg = make_leg("LF", d=0.08, l1=0.25, l2=0.22)
    # knee at −0.8 rad, the leg swung up until the foot is level with the hip in the leg's plane
    q3 = -0.8
    q = np.array([0.2, -np.pi / 2 - np.arctan2(0.22 * np.sin(q3), 0.25 + 0.22 * np.cos(q3)), q3])
    assert abs(-0.25 * np.cos(q[1]) - 0.22 * np.cos(q[1] + q[2])) < 1e-12
    assert singularity(leg, q) == "foot on the abduction axis"
    assert abs(np.linalg.det(foot_jacobian(leg, q))) < 1e-12
    assert singularity(leg, [0.2, 0.6, -1.2]) == ""


@pytest.mark.parametrize("robot_id", library_ids())
def test_the_library_legs_match_their_hand_written_determinant(robot_id):
    for leg in library_robot(robot_id).legs:
        q = inverse_kinematics(leg, leg.nominal_foot_from_hip).q
        w = leg.hfe_offset[1] - leg.thigh * np.cos(q[1]) - leg.shank * np.cos(q[1] + q[2])
        np.testing.assert_allclose(np.linalg.det(foot_jacobian(leg, q)), -w * leg.thigh * leg.shank * np.sin(q[2]),
                                   rtol=1e-10)
