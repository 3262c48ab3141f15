"""Line-of-sight resolution (eqs. 8-10): eta_d reproduces rho_d, eta_dot_d is its time derivative."""
import numpy as np

from conftest import JR2, plain_dh, plain_rpy, plain_world_fk, wrap
from rmc.model import resolve as los


def helix(t):
    """A smooth spatial test path with an orientation profile: rho, rho_dot, rho_ddot at time t."""
    w = 0.4
    rho = np.array([1.5 * np.cos(w * t), 1.0 * np.sin(2 * w * t), 0.55 + 0.1 * np.sin(w * t),
                    np.pi - 0.1 * np.sin(w * t), 0.05 * np.cos(w * t), 0.2 * np.sin(w * t)])
    rd = np.array([-1.5 * w * np.sin(w * t), 2 * w * np.cos(2 * w * t), 0.1 * w * np.cos(w * t),
                   -0.1 * w * np.cos(w * t), -0.05 * w * np.sin(w * t), 0.2 * w * np.cos(w * t)])
    rdd = np.array([-1.5 * w * w * np.cos(w * t), -4 * w * w * np.sin(2 * w * t), -0.1 * w * w * np.sin(w * t),
                    0.1 * w * w * np.sin(w * t), -0.05 * w * w * np.cos(w * t), -0.2 * w * w * np.sin(w * t)])
    return rho, rd, rdd


def test_eta_d_reproduces_rho_d():
    worst = 0.0
    for t in np.linspace(0, 15, 300):
        rho, rd, rdd = helix(t)
        eta_d, _, flags = los.resolve(JR2, rho, rd, rdd)
        assert flags == 0
        T = plain_world_fk(eta_d)
        worst = max(worst, np.max(np.abs(T[:3, 3] - rho[:3])), np.max(np.abs(wrap(plain_rpy(T[:3, :3]) - rho[3:]))))
        assert abs(wrap(eta_d[2] - np.arctan2(rd[1], rd[0]))) < 1e-12
    assert worst <= 1e-9, worst


def test_eta_dot_d_is_the_time_derivative():
    h, worst = 1e-5, 0.0
    for t in np.linspace(0.1, 15, 200):
        _, eta_dot_d, _ = los.resolve(JR2, *helix(t))
        ep = los.resolve(JR2, *helix(t + h))[0]
        em = los.resolve(JR2, *helix(t - h))[0]
        d = ep - em
        d[2:] = wrap(d[2:])
        worst = max(worst, np.max(np.abs(d / (2 * h) - eta_dot_d)))
    assert worst <= 1e-5, worst


def test_heading_held_at_zero_planar_speed():
    rho = np.array([1.0, 0.5, 0.55, np.pi, 0.0, 0.3])
    rd = np.array([0.0, 0.0, 0.05, 0.0, 0.0, 0.1])
    eta_d, eta_dot_d, flags = los.resolve(JR2, rho, rd, np.zeros(6), psi_hold=0.7)
    assert flags & los.FLAG_HEADING_HELD
    assert eta_d[2] == 0.7
    assert eta_dot_d[2] == 0.0
    T = plain_world_fk(eta_d)
    assert np.max(np.abs(T[:3, 3] - rho[:3])) < 1e-9


def test_unreachable_target_is_flagged():
    rho = np.array([1.0, 0.5, 3.0, np.pi, 0.0, 0.3])  # 2.6 m above the mount
    _, _, flags = los.resolve(JR2, rho, np.array([0.2, 0.1, 0, 0, 0, 0]))
    assert flags & los.FLAG_UNREACHABLE


def test_vehicle_stands_off_by_r_min():
    rho, rd, rdd = helix(2.0)
    eta_d, _, _ = los.resolve(JR2, rho, rd, rdd)
    assert abs(np.hypot(rho[0] - eta_d[0], rho[1] - eta_d[1]) - JR2.r_min) < 1e-12


def test_reference_step_never_returns_nan_at_the_wrist_singularity():
    """At q5 = 0 the acos feedforward is unbounded: the reference gives a finite command or the safe one."""
    from rmc.model import kinematics as K, laws
    q = np.array([0.3, -1.0, 1.2, -1.4, 0.0, 0.4])
    eta = np.concatenate([[0.2, -0.1, 0.3], q])
    rho = K.fk(JR2, eta)[0]
    rd = np.array([0.2 * np.cos(0.3), 0.2 * np.sin(0.3), 0.0, 0.0, 0.01, 0.0])
    c = laws.ResolvedController(JR2, branch=(1, 1, 1), psi_hold=0.3)
    for branch in ((1, 1, 1), (1, -1, 1), (-1, 1, -1)):
        c.branch = branch
        xi, kappa, _, flags = c.step(eta, rho, rd, np.zeros(6))
        assert np.all(np.isfinite(xi)) and np.all(np.isfinite(kappa))
        if flags & laws.FLAG_NONFINITE_RESULT:
            assert not xi.any() and not kappa.any()


def test_rewritten_formulas_equal_the_textbook_ones(rng):
    """The resolution's algebraic rewrites (model/resolve.py arm_target, model/ik.py q2 and q4) give the eta_d of
    the textbook formulas: Rz(-psi) R(alpha, beta, gamma) as a product, q2 and q4 as atan2 differences wrapped."""
    from rmc.model import ik
    from rmc.model.ops import NumpyOps, rpy_rows, wrap_np
    worst = 0.0
    for _ in range(2000):
        rho = np.r_[rng.uniform(-3, 3, 2), rng.uniform(0.3, 0.8), np.pi + rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6, 2)]
        rd = np.r_[rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.1, 0.1, 4)]
        branch = tuple(rng.choice([-1, 1], 3))
        eta_d, _, flags = los.resolve(JR2, rho, rd, branch=branch)
        if flags & los.FLAG_UNREACHABLE:
            continue
        psi = eta_d[2]
        R = np.array(rpy_rows(NumpyOps, *rho[3:]))
        Rz = np.array([[np.cos(-psi), -np.sin(-psi), 0], [np.sin(-psi), np.cos(-psi), 0], [0, 0, 1]])
        RA = Rz @ R
        p = np.array([JR2.r_min - JR2.mount_x, 0.0, rho[2] - JR2.mount_z])
        assert np.allclose(np.array(los.arm_target(NumpyOps, rho, psi, JR2)[1]), RA, atol=1e-15)
        q = np.array(ik.solve(NumpyOps, p, RA, *branch, 0.0, JR2)[0], dtype=float)
        # textbook q2, q4 from the same q1, q3, q5, q6 (the 2R problem's atan2 differences)
        a2, a3 = JR2.a[1], JR2.a[2]
        T06 = np.eye(4)
        T06[:3, :3], T06[:3, 3] = RA, p
        T46 = plain_dh(q[4], JR2.d[4], 0, -np.pi / 2) @ plain_dh(q[5], JR2.d6, 0, 0)
        T14 = np.linalg.inv(plain_dh(q[0], JR2.d[0], 0, np.pi / 2)) @ T06 @ np.linalg.inv(T46)
        x14, y14 = T14[0, 3], T14[1, 3]
        q2 = wrap_np(np.arctan2(y14, x14) - np.arctan2(a3 * np.sin(q[2]), a2 + a3 * np.cos(q[2])))
        q4 = wrap_np(np.arctan2(T14[1, 0], T14[0, 0]) - q2 - q[2])
        worst = max(worst, abs(wrap_np(q2 - q[1])), abs(wrap_np(q4 - q[3])))
    assert worst <= 1e-12, worst
