"""The two control laws of model/laws.py: eq. 5 (pinv, DLS) and eq. 6 (resolved), checked by their defining
equations with numbers computed outside the law's own graph."""
import numpy as np
import pytest

from conftest import JR2, plain_rpy, plain_world_fk, wrap
from rmc.model import kinematics as K
from rmc.model import laws
from rmc.model import resolve as los
from rmc.model import trajectories as T


def reachable_etas(rng, n):
    """Configurations the simulator visits: resolved poses of the four shapes, perturbed."""
    out = []
    for k in range(n):
        tr = T.SHAPES[T.SHAPE_NAMES[k % 4]]
        t = rng.uniform(tr.t0, tr.t_end)
        eta_d, _, flags = los.resolve(JR2, *tr.sample(t))
        assert flags == 0
        out.append(eta_d + rng.uniform(-0.05, 0.05, 9))
    return out


def plain_pose(eta):
    Tm = plain_world_fk(eta)
    return np.concatenate([Tm[:3, 3], plain_rpy(Tm[:3, :3])])


def test_pinv_law_solves_J_xi_equals_feedforward_plus_feedback(rng):
    """eq. 5: J(eta) xi = rho_dot_d + K wrap(rho_d - rho), K = diag(k2 I3, k2_orient I3), J = J2 J1, rho from an
    independent FK."""
    worst = 0.0
    for eta in reachable_etas(rng, 40):
        rho = plain_pose(eta)
        rho_d = rho + rng.uniform(-0.03, 0.03, 6)
        v = rng.uniform(-0.3, 0.3, 6)
        k2, k2_orient = rng.uniform(1, 10, 2)
        c = laws.PinvController(JR2, k2=k2, k2_orient=k2_orient)
        xi, kappa, _, _ = c.step(eta, rho_d, v, np.zeros(6))
        e = rho_d - rho
        e[3:] = wrap(e[3:])
        J = K.jacobians(JR2, eta)[2]
        worst = max(worst, np.max(np.abs(J @ xi - (v + np.repeat([k2, k2_orient], 3) * e))))
        assert np.allclose(kappa, K.allocation_matrix(JR2) @ xi, atol=1e-12)
        # minimum norm: xi lies in the row space of J
        assert np.allclose(xi, np.linalg.pinv(J) @ (J @ xi), atol=1e-9)
    assert worst <= 1e-9, worst


def test_pinv_error_wraps_angles():
    """rho_d's alpha = pi - 0.01 and rho's alpha = -pi + 0.01 differ by -0.02 rad, not 2 pi - 0.02."""
    eta_d, _, _ = los.resolve(JR2, *T.SHAPES["eight"].sample(3.0))
    rho = plain_pose(eta_d)
    f = laws.pinv_step_function(JR2)
    rho_d = rho.copy()
    rho_d[3] = rho[3] - 0.02 if rho[3] > 0 else rho[3] + 2 * np.pi - 0.02
    e = np.asarray(f(eta_d, rho_d, np.zeros(6), 5.0, 5.0)[2]).ravel()
    assert abs(e[3] + 0.02) < 1e-9


def test_dls_equals_pinv_away_from_singularity(rng):
    worst = 0.0
    for eta in reachable_etas(rng, 30):
        rho_d = plain_pose(eta) + rng.uniform(-0.02, 0.02, 6)
        v = rng.uniform(-0.3, 0.3, 6)
        w = float(laws.pinv_step_function(JR2)(eta, rho_d, v, 5.0, 5.0)[3])
        assert w > laws.DLS_W0  # the shapes stay far from singular configurations
        a = laws.PinvController(JR2, damped=False).step(eta, rho_d, v)[0]
        b = laws.PinvController(JR2, damped=True).step(eta, rho_d, v)[0]
        worst = max(worst, np.max(np.abs(a - b)))
    assert worst == 0.0  # lambda = 0 exactly: the same arithmetic


def arm_up(d):
    """Arm stretched straight up (q2 = -pi/2 + d, q3 = 0): the z velocity is lost, J is singular at d = 0."""
    return np.array([0.3, 0.2, 0.3, 0.4, -np.pi / 2 + d, 0.0, -np.pi / 2, 1.2, 0.3])


@pytest.mark.parametrize("d", [1e-4, 1e-3])
def test_dls_stays_bounded_near_singularity(d):
    eta = arm_up(d)
    rho = plain_pose(eta)
    v = np.array([0.1, 0.0, 0.05, 0.1, 0.1, 0.1])
    f, g = laws.pinv_step_function(JR2), laws.pinv_step_function(JR2, damped=True)
    xi_p, _, _, w = f(eta, rho, v, 5.0, 5.0)
    xi_d = np.asarray(g(eta, rho, v, 5.0, 5.0)[0]).ravel()
    xi_p = np.asarray(xi_p).ravel()
    assert float(w) < laws.DLS_W0
    assert np.linalg.norm(xi_p) > 50  # the plain pseudo-inverse explodes
    assert np.linalg.norm(xi_d) < 1.0  # damping keeps the command of the order of the demand
    # damped least squares minimises |J xi - v|^2 + lambda^2 |xi|^2: its residual is J J^T + lambda^2 I solved
    J = K.jacobians(JR2, eta)[2]
    wv = float(w)
    lam2 = laws.DLS_LAMBDA0 ** 2 * (1 - wv / laws.DLS_W0) ** 2
    ref = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), v)
    assert np.allclose(xi_d, ref, atol=1e-9)


def test_resolved_law_is_equation_6(rng):
    """J1(psi) xi = eta_dot_d + k1 wrap(eta_d - eta), with eta_d, eta_dot_d from the resolution."""
    worst = 0.0
    for k in range(40):
        tr = T.SHAPES[T.SHAPE_NAMES[k % 4]]
        t = rng.uniform(tr.t0, tr.t_end)
        rho, rd, rdd = tr.sample(t)
        eta_d, eta_dot_d, flags = los.resolve(JR2, rho, rd, rdd)
        eta = eta_d + rng.uniform(-0.1, 0.1, 9)
        eta[2:] += 2 * np.pi * rng.integers(-2, 3, 7)  # multiples of 2 pi in the measurement change nothing
        k1 = rng.uniform(1, 10)
        c = laws.ResolvedController(JR2, k1=k1)
        xi, kappa, eta_d2, fl = c.step(eta, rho, rd, rdd)
        assert fl == 0
        assert np.allclose(eta_d2, eta_d, atol=1e-12)
        psi = eta[2]
        J1 = np.eye(9)
        J1[:2, :2] = [[np.cos(psi), -np.sin(psi)], [np.sin(psi), np.cos(psi)]]
        err = eta_d - eta
        err[2:] = wrap(err[2:])
        worst = max(worst, np.max(np.abs(J1 @ xi - (eta_dot_d + k1 * err))))
        # kappa: the SPEC's wheel formula w = (1/r_w) M [u, v, r], then the joint rates
        l, r_w = JR2.l, JR2.wheel_radius
        M = np.array([[1, -1, -l], [1, 1, l], [1, 1, -l], [1, -1, l]])
        assert np.allclose(kappa[:4], M @ xi[:3] / r_w, atol=1e-10)
        assert np.allclose(kappa[4:], xi[3:], atol=1e-15)
    assert worst <= 1e-10, worst


def test_resolved_unreachable_commands_a_stop_and_keeps_state():
    c = laws.ResolvedController(JR2, psi_hold=0.4, q6_seed=0.2)
    rho = np.array([1.0, 0.5, 3.0, np.pi, 0.0, 0.0])  # 2.6 m above the mount
    xi, kappa, _, flags = c.step(np.zeros(9), rho, np.array([0.2, 0.1, 0, 0, 0, 0]), np.zeros(6))
    assert flags & laws.FLAG_UNREACHABLE
    assert not xi.any() and not kappa.any()
    assert (c.psi_hold, c.q6_seed) == (0.4, 0.2)


def test_resolved_controller_holds_heading_when_planar_speed_vanishes():
    tr = T.SHAPES["circle"]
    rho, rd, rdd = tr.sample(2.0)
    c = laws.ResolvedController(JR2)
    _, _, eta_d, _ = c.step(np.zeros(9), rho, rd, rdd)
    psi = np.arctan2(rd[1], rd[0])
    assert abs(wrap(eta_d[2] - psi)) < 1e-12 and abs(c.psi_hold - eta_d[2]) < 1e-15
    still = rd.copy()
    still[:2] = 0.0
    _, _, eta_d2, flags = c.step(np.zeros(9), rho, still, np.zeros(6))
    assert flags & laws.FLAG_HEADING_HELD
    assert eta_d2[2] == eta_d[2]


def _feedforward_error(rate, name="eight", seconds=2.0):
    """Largest |xi_difference - xi_exact| along a trajectory with eta = eta_d (feedback term zero), from step 2."""
    tr = T.get(name)
    exact = laws.ResolvedController(JR2, psi_hold=0.0)
    diff = laws.ResolvedController(JR2, psi_hold=0.0, feedforward="difference", rate=rate)
    worst = 0.0
    for k in range(int(seconds * rate)):
        rho, rd, rdd = tr.sample(tr.t0 + k / rate)
        _, _, eta_d, _ = exact.step(np.zeros(9), rho, rd, rdd)
        xe, _, _, _ = exact.step(eta_d, rho, rd, rdd)
        xd, _, eta_dd, flags = diff.step(eta_d, rho, rd, rdd)
        assert flags == 0 and np.allclose(eta_dd, eta_d, atol=1e-12)
        if k >= 2:
            worst = max(worst, float(np.max(np.abs(xd - xe))))
    return worst


def test_difference_feedforward_is_the_derivative_to_second_order():
    e200, e400 = _feedforward_error(200.0), _feedforward_error(400.0)
    assert e200 < 1e-5  # rad/s or m/s (measured 2.3e-7), against feedforward values of order 1
    assert 3.0 < e200 / e400 < 5.0  # halving h quarters the error: second order


def test_difference_feedforward_history_restarts_after_a_safe_command():
    tr = T.get("circle")
    c = laws.ResolvedController(JR2, feedforward="difference")
    rho, rd, rdd = tr.sample(tr.t0)
    xi0, _, eta_d, _ = c.step(np.zeros(9), rho, rd, rdd)
    assert c.ff_count == 1
    xi_first, _, _, _ = laws.ResolvedController(JR2, feedforward="difference").step(eta_d, rho, rd, rdd)
    assert np.allclose(xi_first, 0.0, atol=1e-12)  # no history: feedback only, and eta = eta_d
    c.step(np.zeros(9), rho, rd, rdd)
    assert c.ff_count == 2
    far = np.array(rho, dtype=float)
    far[2] = 5.0  # out of reach
    xi, kappa, _, flags = c.step(np.zeros(9), far, rd, rdd)
    assert flags & laws.FLAG_UNREACHABLE and not np.any(xi) and not np.any(kappa)
    assert c.ff_count == 0


def test_difference_feedforward_refuses_bad_settings():
    with pytest.raises(ValueError, match="feedforward"):
        laws.resolved_step_function(JR2, feedforward="central")
    with pytest.raises(ValueError, match="rate"):
        laws.resolved_step_function(JR2, feedforward="difference", rate=0.0)
