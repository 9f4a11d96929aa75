import numpy as np
import pytest

from quadruped_gui import srbd
from quadruped_gui.errors import InputError
from quadruped_gui.srbd import Model


def random_state(rng, k):
    x = rng.standard_normal((k, 25))
    q = rng.standard_normal((k, 4))
    x[:, 6:10] = q / np.linalg.norm(q, axis=1, keepdims=True)
    return x


def rot(axis, deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_jacobians_match_finite_differences(seed):
    rng = np.random.default_rng(seed)
    model = Model()
    x = random_state(rng, 5)
    u = 50.0 * rng.standard_normal((5, 12))
    a, b = srbd.jacobians(model, x, u)
    assert a.shape == (5, 13, 25) and b.shape == (5, 13, 12)
    eps = 1e-6
    for j in range(25):
        dx = np.zeros(25)
        dx[j] = eps
        fd = (srbd.dynamics(model, x + dx, u) - srbd.dynamics(model, x - dx, u)) / (2 * eps)
        np.testing.assert_allclose(a[:, :, j], fd, atol=1e-6 * (1 + np.abs(fd).max()), err_msg=f"A column {j}")
    for j in range(12):
        du = np.zeros(12)
        du[j] = eps
        fd = (srbd.dynamics(model, x, u + du) - srbd.dynamics(model, x, u - du)) / (2 * eps)
        np.testing.assert_allclose(b[:, :, j], fd, atol=1e-7 * (1 + np.abs(fd).max()), err_msg=f"B column {j}")


def test_jacobian_blocks_have_the_reports_closed_forms():
    rng = np.random.default_rng(3)
    model = Model()
    x = random_state(rng, 1)
    u = rng.standard_normal((1, 12))
    a, b = srbd.jacobians(model, x, u)
    q, w = x[0, 6:10], x[0, 10:13]
    np.testing.assert_allclose(a[0, 0:3, 3:6], np.eye(3))
    np.testing.assert_allclose(b[0, 3:6, 0:3], np.eye(3) / model.mass)
    np.testing.assert_allclose(a[0, 6:10, 6:10], 0.5 * np.block([[np.zeros((1, 1)), -w[None]],
                                                                  [w[:, None], -srbd.hat(w)]]))
    np.testing.assert_allclose(a[0, 6:10, 10:13], 0.5 * srbd.quat_left(q)[:, 1:])
    r = srbd.quat_to_rot(q)
    f0 = u[0, 0:3]
    np.testing.assert_allclose(a[0, 10:13, 13:16], -model.inertia_inv @ r.T @ srbd.hat(f0), atol=1e-12)


def test_dynamics_at_rest_on_four_feet_balances_gravity():
    model = Model()
    x = np.zeros((1, 25))
    x[0, 0:3] = [1.0, 1.0, 0.42]
    x[0, 6] = 1.0
    x[0, 13:] = model.stance(x[0, 0:3], x[0, 6:10]).ravel()
    u = np.tile([0.0, 0.0, model.weight / 4], 4)[None]
    np.testing.assert_allclose(srbd.dynamics(model, x, u), 0.0, atol=1e-12)


def test_euler_convention_is_rx_ry_rz():
    for z, y, x in [(45, 0, 0), (30, 20, -10), (-120, 60, 170)]:
        expected = rot("x", x) @ rot("y", y) @ rot("z", z)
        np.testing.assert_allclose(srbd.euler_zyx_to_rot([z, y, x]), expected, atol=1e-12)
        np.testing.assert_allclose(srbd.quat_to_euler_zyx(srbd.euler_zyx_to_quat([z, y, x])), [z, y, x], atol=1e-9)


def test_quaternion_helpers():
    rng = np.random.default_rng(4)
    a, b = rng.standard_normal((2, 4))
    a /= np.linalg.norm(a)
    b /= np.linalg.norm(b)
    np.testing.assert_allclose(srbd.quat_to_rot(srbd.quat_mul(a, b)), srbd.quat_to_rot(a) @ srbd.quat_to_rot(b), atol=1e-12)
    np.testing.assert_allclose(srbd.quat_mul(a, b), srbd.quat_right(b) @ a)
    phi = np.array([0.3, -0.2, 0.5])
    np.testing.assert_allclose(srbd.quat_log(srbd.quat_exp(phi)), phi, atol=1e-12)
    np.testing.assert_allclose(srbd.quat_exp(np.zeros(3)), [1, 0, 0, 0])
    s = srbd.slerp(a, b, np.array([0.0, 1.0]))
    assert srbd.quat_angle(s[0], a) < 1e-6 and srbd.quat_angle(s[1], b) < 1e-6


def test_default_model_geometry():
    m = Model()
    np.testing.assert_allclose(m.nominal_feet, [[0.34, 0.19, -0.42], [-0.34, 0.19, -0.42],
                                                [0.34, -0.19, -0.42], [-0.34, -0.19, -0.42]])
    np.testing.assert_allclose(m.foot_lower[0], [0.34 - 0.51, 0.19 - 0.285, -1.3 * 0.42])
    np.testing.assert_allclose(m.foot_upper[3], [-0.34 + 0.51, -0.19 + 0.285, -0.7 * 0.42])
    assert m.force_limit == pytest.approx(10 * m.mass * 9.81)


def test_box_inertia_adjust():
    m = Model(mass=12.0, body_size=(0.6, 0.3, 0.1)).with_box_inertia()
    i = m.inertia_matrix
    assert i[0, 0] == pytest.approx(12 * (0.3 ** 2 + 0.1 ** 2) / 12)
    assert i[1, 1] == pytest.approx(12 * (0.6 ** 2 + 0.1 ** 2) / 12)
    assert i[2, 2] == pytest.approx(12 * (0.6 ** 2 + 0.3 ** 2) / 12)
    assert i[0, 1] == 0.0


@pytest.mark.parametrize("kw, words", [
    (dict(mass=-1.0), "mass"),
    (dict(mass="heavy"), "mass"),
    (dict(gravity=0.0), "gravity"),
    (dict(inertia=((1, 0, 0), (0, 1, 0), (0, 0, -1))), "positive definite"),
    (dict(inertia=((1, 2, 0), (2, 1, 0), (0, 0, 1))), "positive definite"),
    (dict(inertia=((1, 0.1, 0), (0, 1, 0), (0, 0, 1))), "symmetric"),
    (dict(body_size=(1.0, 0.0, 0.1)), "width"),
    (dict(friction=0.0), "friction"),
    (dict(leg_height=float("nan")), "leg height"),
])
def test_model_validation_names_the_problem(kw, words):
    with pytest.raises(InputError, match=words):
        Model(**kw)


def test_from_entries_builds_symmetric_inertia():
    m = Model.from_entries(ixx=1.0, iyy=2.0, izz=3.0, ixy=0.1, ixz=-0.2, iyz=0.05)
    np.testing.assert_allclose(m.inertia_matrix, m.inertia_matrix.T)
    assert m.inertia_matrix[0, 2] == -0.2
    with pytest.raises(InputError, match="Ixy"):
        Model.from_entries(ixx=1.0, iyy=2.0, izz=3.0, ixy="x")


@pytest.mark.parametrize("seed", [0, 1])
def test_rotation_derivatives_match_finite_differences(seed):
    # the contractions of R(q)_ij = qᵀ C_ij q that the NLP's groups use (srbd.rot_t_dq,
    # rot_qq, rot_wq), on a non-unit q (the quadratic form as it is), per knot of a batch
    rng = np.random.default_rng(seed)
    q, w, u = rng.normal(size=(5, 4)), rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    h = 1e-6
    eye4 = np.eye(4)
    fd_dq = np.stack([(srbd.rot_t_apply(q + h * e, w) - srbd.rot_t_apply(q - h * e, w)) / (2 * h) for e in eye4], axis=-1)
    np.testing.assert_allclose(srbd.rot_t_dq(w, q), fd_dq, atol=1e-8)

    def urw(qq):  # uᵀ R(q) w per knot
        return np.einsum("ki,kij,kj->k", u, srbd.quat_to_rot(qq), w)
    fd_qq = np.empty((5, 4, 4))
    s = 0.1  # uᵀ R(q) w is quadratic in q: central differences are exact for any step
    for a in range(4):
        for b in range(4):
            ea, eb = s * eye4[a], s * eye4[b]
            fd_qq[:, a, b] = (urw(q + ea + eb) - urw(q + ea - eb) - urw(q - ea + eb) + urw(q - ea - eb)) / (4 * s * s)
    np.testing.assert_allclose(2.0 * srbd.rot_qq(u, w), fd_qq, atol=1e-9)
    # rot_wq: ∂²(τᵀ R(q) w)/∂q∂τ over 2 = ∂(R(q) w)/∂q transposed, R(q) w = (R(q)ᵀ)ᵀ w
    fd_rw = np.stack([(np.einsum("kij,kj->ki", srbd.quat_to_rot(q + h * e), w)
                       - np.einsum("kij,kj->ki", srbd.quat_to_rot(q - h * e), w)) / (2 * h) for e in eye4], axis=1)
    np.testing.assert_allclose(2.0 * srbd.rot_wq(w, q), fd_rw, atol=1e-8)
