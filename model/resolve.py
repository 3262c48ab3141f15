"""Line-of-sight resolution (eqs. 8-10): the desired end-effector motion becomes a desired configuration.

psi_d = atan2(ydot_d, xdot_d) (held at psi_hold when the planar speed is below HEADING_SPEED_EPS),
(x_vd, y_vd) = (x_d, y_d) - R_min (cos psi_d, sin psi_d), and the arm target in frame A is the position
(R_min - Lv, 0, z_d - dv) with orientation Rz(-psi_d) R(alpha_d, beta_d, gamma_d), solved by the closed-form IK
on a fixed branch. eta_dot_d is the exact time derivative of eta_d along the trajectory, by forward-mode AD
(CasADi jtimes) of the same graph with the direction (rho_dot_d, rho_ddot_d).
"""
from functools import lru_cache

import casadi as ca
import numpy as np

from . import ik
from .ops import CasadiOps, rpy_rows

HEADING_SPEED_EPS = 1e-3  # m/s: below this planar speed the line-of-sight heading is undefined and held

# flag bits of the resolution
FLAG_UNREACHABLE = 1
FLAG_HEADING_HELD = 2
FLAG_WRIST_SINGULAR = 4


def arm_target(ops, rho, psi, robot):
    """Eqs. 9-10: the flange target in frame A for heading psi. Rz(-psi) R(alpha, beta, gamma) =
    R(alpha, beta, gamma - psi) (R = Rz(gamma) Ry(beta) Rx(alpha)): the rows of one rotation, no product."""
    RA = rpy_rows(ops, rho[3], rho[4], rho[5] - psi)
    return [robot.r_min - robot.mount_x, 0.0, rho[2] - robot.mount_z], RA


def heading(ops, rho_dot, psi_hold):
    speed2 = rho_dot[0] * rho_dot[0] + rho_dot[1] * rho_dot[1]
    held = speed2 < HEADING_SPEED_EPS ** 2
    # When held, atan2 is fed (1, 0): its value is unused then, but its derivative (jtimes) no longer divides by
    # a near-zero speed^2 in the branch not taken (the fixed-point variant needs every node bounded). Same values.
    vx, vy = ops.if_else(held, 1.0, rho_dot[0]), ops.if_else(held, 0.0, rho_dot[1])
    return ops.if_else(held, psi_hold, ops.atan2(vy, vx)), held


def resolution(ops, rho, rho_dot, psi_hold, branch, q6_seed, robot):
    """eta_d (9) on one branch, with the unreachable / heading-held / wrist-singular conditions."""
    psi, held = heading(ops, rho_dot, psi_hold)
    p, R = arm_target(ops, rho, psi, robot)
    q, valid, wrist = ik.solve(ops, p, R, branch[0], branch[1], branch[2], q6_seed, robot)
    x_v = rho[0] - robot.r_min * ops.cos(psi)
    y_v = rho[1] - robot.r_min * ops.sin(psi)
    return [x_v, y_v, psi] + q, valid, held, wrist


@lru_cache(maxsize=None)
def resolve_function(robot):
    """CasADi Function (rho, rho_dot, rho_ddot, psi_hold, q6_seed, branch[3]) -> (eta_d, eta_dot_d, flags)."""
    rho, rho_dot, rho_ddot = ca.SX.sym("rho", 6), ca.SX.sym("rho_dot", 6), ca.SX.sym("rho_ddot", 6)
    psi_hold, q6_seed, branch = ca.SX.sym("psi_hold"), ca.SX.sym("q6_seed"), ca.SX.sym("branch", 3)
    eta_d, valid, held, wrist = resolution(CasadiOps, rho, rho_dot, psi_hold, branch, q6_seed, robot)
    eta_d = ca.vertcat(*eta_d)
    eta_dot_d = ca.jtimes(eta_d, ca.vertcat(rho, rho_dot), ca.vertcat(rho_dot, rho_ddot))
    flags = (1 - valid) * FLAG_UNREACHABLE + held * FLAG_HEADING_HELD + wrist * FLAG_WRIST_SINGULAR
    return ca.Function("resolve", [rho, rho_dot, rho_ddot, psi_hold, q6_seed, branch],
                       [eta_d, eta_dot_d, flags],
                       ["rho", "rho_dot", "rho_ddot", "psi_hold", "q6_seed", "branch"],
                       ["eta_d", "eta_dot_d", "flags"], {"cse": True})


def resolve(robot, rho, rho_dot, rho_ddot=None, branch=None, psi_hold=0.0, q6_seed=0.0):
    """Numeric resolution: (eta_d[9], eta_dot_d[9], flags int)."""
    rho_ddot = np.zeros(6) if rho_ddot is None else rho_ddot
    branch = DEFAULT_BRANCH if branch is None else branch
    eta_d, eta_dot_d, flags = resolve_function(robot)(rho, rho_dot, rho_ddot, psi_hold, q6_seed, branch)
    return np.asarray(eta_d).ravel(), np.asarray(eta_dot_d).ravel(), int(flags)


# The branch used unless one is given. For tool-down targets 0.45 m ahead of the mount (the paper's task) every
# branch is reachable with |sin q5| ~ 1 and |sin q3| >= 0.8; (+1, +1, +1) is among those with the largest
# elbow margin (|sin q3| >= 0.96 over z_d = 0.3 .. 0.8 m). See docs/model.md.
DEFAULT_BRANCH = (1, 1, 1)
