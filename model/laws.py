"""The two control laws, same inputs (measured eta, rho_d, rho_dot_d, rho_ddot_d), outputs xi and kappa.

Resolved motion (eq. 6): xi = J1^T (eta_dot_d + k1 wrap(eta_d - eta)), with eta_d, eta_dot_d from the
line-of-sight resolution on a fixed IK branch. No matrix is inverted: J1^T is a rotation transpose.
Conventional (eq. 5): xi = pinv(J) (rho_dot_d + K wrap(rho_d - rho)), pinv(J) = J^T (J J^T)^-1, with
K = diag(k2 I3, k2_orient I3): a position and an orientation gain (the paper's "k and omega").
Damped least squares (option): pinv replaced by J^T (J J^T + lambda^2 I)^-1, with the manipulability rule
lambda^2 = LAMBDA0^2 (1 - w / W0)^2 when w = sqrt(det(J J^T)) < W0, else 0 (exact pinv away from singularity).

Feedforward eta_dot_d of the resolved law, two formulations of the same derivative:
- "exact": forward-mode AD (jtimes) of the resolution along (rho_dot_d, rho_ddot_d); about half the step's graph.
- "difference": from the eta_d of the last two steps, the second-order backward difference
  eta_dot_d(t_k) ~ rate (1.5 D_k - 0.5 D_(k-1)), D_k = wrap(eta_d(t_k) - eta_d(t_(k-1))), error O(h^2). The step
  then costs the resolution only (the point of the paper on a small MCU). It needs the control rate at generation
  time and two values of state; the first step after a start or a safe command has no history (feedforward 0),
  the second uses the first-order difference. Each difference enters clamped to the largest step of a tracking
  task (`history_limits`), so a jump of the target does not give a spike.

Safe command: when the target is unreachable (resolved law) the step returns xi = 0 and kappa = 0 (stop).
Command limit (every law): a command with some |kappa_i| above the robot's actuator limit is scaled down as a whole,
xi with it (the direction of the motion is kept), and FLAG_LIMITED is set (`limit_command`).

Every controller here has the protocol the simulator and the generated C wrappers share:
step(eta, rho_d, rho_dot_d, rho_ddot_d) -> (xi[9], kappa[10], eta_d[9] or None, status int).
"""
from functools import lru_cache

import casadi as ca
import numpy as np

from . import kinematics as K
from . import resolve as los
from .ops import CasadiOps, wrap

DEFAULT_K1 = 5.0  # paper: "k and omega values are chosen as 5 and 4"; see docs/simulation.md
DEFAULT_K2 = 5.0
DLS_LAMBDA0 = 0.05  # damping at w = 0 (a J J^T eigenvalue floor of 2.5e-3)
DLS_W0 = 0.02  # manipulability below which damping starts

# state and flags are shared by every variant of the resolved step (Python reference and generated C)
FLAG_UNREACHABLE = los.FLAG_UNREACHABLE
FLAG_HEADING_HELD = los.FLAG_HEADING_HELD
FLAG_WRIST_SINGULAR = los.FLAG_WRIST_SINGULAR
FLAG_NONFINITE_RESULT = 0x80  # e.g. the feedforward at the exact wrist singularity (acos' at +-1): safe command
FLAG_LIMITED = 0x100  # the command exceeded an actuator limit and was scaled down as a whole

FEEDFORWARDS = ("exact", "difference")
DEFAULT_RATE = 200.0  # Hz: the control rate the difference feedforward is generated for (the simulator's default)


def limit_command(xi, kappa, limits):
    """(xi, kappa, limited): when some |kappa_i| > limits_i, both scaled by 1 / max_i(|kappa_i| / limits_i) (so the
    largest lands on its limit and the direction is kept), each kappa_i then clipped to its limit against a last
    rounding; else unchanged."""
    ratio = float(np.max(np.abs(kappa) / limits))
    if not ratio > 1.0:
        return xi, kappa, False
    s = 1.0 / ratio
    return xi * s, np.clip(kappa * s, -limits, limits), True


def wrap_angles(ops, e):
    """Wrap the angle components of a configuration difference (psi and the six joints)."""
    return [e[0], e[1]] + [wrap(ops, e[i]) for i in range(2, 9)]


# The fastest motion of eta_d a tracking task makes (the task margins the fixed-point range analysis samples):
# a heading rate up to HEADING_RATE_MAX, angles up to HISTORY_RATE_ANGLE, with HISTORY_SLACK.
HEADING_RATE_MAX = 20.0    # rad/s: line-of-sight heading rate
HISTORY_RATE_ANGLE = 60.0  # rad/s: any angle of eta_d (3 x HEADING_RATE_MAX)
HISTORY_SLACK = 1.1        # 10 % above


def history_limits(robot, rate):
    """Per eta_d component: the largest step between two control periods of a tracking task, (top speed + R_min
    HEADING_RATE_MAX) / rate for the base position, HISTORY_RATE_ANGLE / rate for the angles (with HISTORY_SLACK)."""
    pos = HISTORY_SLACK * (robot.top_speed + robot.r_min * HEADING_RATE_MAX) / rate
    return (pos,) * 2 + (HISTORY_SLACK * HISTORY_RATE_ANGLE / rate,) * 7


def _clamp(ops, x, lim):
    return ops.fmin(ops.fmax(x, -lim), lim)


def difference_feedforward(ops, eta_d, eta_d_prev, d_prev, ff_count, rate, limits):
    """(eta_dot_d, D_k): the backward-difference feedforward from the stored history (ff_count steps of it). Each
    difference enters clamped to its history limit (a jump of the target, e.g. a new trajectory, gives the
    feedforward of the fastest tracking motion, not a spike); D_k is stored as it is."""
    d = wrap_angles(ops, [eta_d[i] - eta_d_prev[i] for i in range(9)])
    two, one = ff_count > 1.5, ff_count > 0.5
    c1 = ops.if_else(two, 1.5 * rate, ops.if_else(one, rate, 0.0))  # weights times the rate, as constants
    c0 = ops.if_else(two, 0.5 * rate, 0.0)
    return [c1 * _clamp(ops, d[i], limits[i]) - c0 * _clamp(ops, d_prev[i], limits[i]) for i in range(9)], d


@lru_cache(maxsize=None)
def resolved_step_function(robot, feedforward="exact", rate=DEFAULT_RATE):
    """CasADi Function of one resolved-motion step.

    inputs:  eta[9], rho_d[6], rho_dot_d[6], rho_ddot_d[6], psi_hold, q6_seed, branch[3], k1
             and, for feedforward="difference": eta_d_prev[9], d_prev[9], ff_count (0, 1 or 2)
    outputs: xi[9], kappa[10], eta_d[9], flags, psi_next (heading to hold next), q6_next (seed next)
             and, for "difference": eta_d_next[9] (= eta_d), d_next[9], ff_count_next
    """
    if feedforward not in FEEDFORWARDS:
        raise ValueError(f"unknown feedforward {feedforward!r} (expected one of {', '.join(FEEDFORWARDS)})")
    if not rate > 0:
        raise ValueError(f"control rate {rate!r} Hz must be positive")
    eta = ca.SX.sym("eta", 9)
    rho, rho_dot, rho_ddot = ca.SX.sym("rho_d", 6), ca.SX.sym("rho_dot_d", 6), ca.SX.sym("rho_ddot_d", 6)
    psi_hold, q6_seed, branch, k1 = ca.SX.sym("psi_hold"), ca.SX.sym("q6_seed"), ca.SX.sym("branch", 3), ca.SX.sym("k1")
    eta_d, valid, held, wrist = los.resolution(CasadiOps, rho, rho_dot, psi_hold, branch, q6_seed, robot)
    eta_d = ca.vertcat(*eta_d)
    ins = [eta, rho, rho_dot, rho_ddot, psi_hold, q6_seed, branch, k1]
    in_names = ["eta", "rho_d", "rho_dot_d", "rho_ddot_d", "psi_hold", "q6_seed", "branch", "k1"]
    extra_out, extra_names = [], []
    if feedforward == "exact":
        eta_dot_d = ca.jtimes(eta_d, ca.vertcat(rho, rho_dot), ca.vertcat(rho_dot, rho_ddot))
    else:
        prev, d_prev, count = ca.SX.sym("eta_d_prev", 9), ca.SX.sym("d_prev", 9), ca.SX.sym("ff_count")
        ff, d = difference_feedforward(CasadiOps, [eta_d[i] for i in range(9)], prev, d_prev, count, float(rate),
                                       history_limits(robot, float(rate)))
        eta_dot_d = ca.vertcat(*ff)
        ins += [prev, d_prev, count]
        in_names += ["eta_d_prev", "d_prev", "ff_count"]
        extra_out = [eta_d, ca.vertcat(*d), ca.fmin(count + 1, 2)]
        extra_names = ["eta_d_next", "d_next", "ff_count_next"]
    err = ca.vertcat(*wrap_angles(CasadiOps, eta_d - eta))
    xi = K.j1_transpose_apply(eta[2], eta_dot_d + k1 * err)
    xi = ca.if_else(valid, xi, ca.DM.zeros(9))
    kappa = ca.mtimes(ca.DM(K.allocation_matrix(robot)), xi)
    flags = (1 - valid) * FLAG_UNREACHABLE + held * FLAG_HEADING_HELD + wrist * FLAG_WRIST_SINGULAR
    name = "resolved_step" if feedforward == "exact" else "resolved_fd_step"
    return ca.Function(
        name, ins, [xi, kappa, eta_d, flags, eta_d[2], eta_d[8]] + extra_out, in_names,
        ["xi", "kappa", "eta_d", "flags", "psi_next", "q6_next"] + extra_names, {"cse": True})


@lru_cache(maxsize=None)
def pinv_step_function(robot, damped=False):
    """CasADi Function of one conventional step (eq. 5), or its damped least-squares variant.

    inputs:  eta[9], rho_d[6], rho_dot_d[6], k2 (position gain), k2_orient (orientation gain)
    outputs: xi[9], kappa[10], rho_err[6], manipulability w
    """
    eta, rho_d, rho_dot = ca.SX.sym("eta", 9), ca.SX.sym("rho_d", 6), ca.SX.sym("rho_dot_d", 6)
    k2, k2_orient = ca.SX.sym("k2"), ca.SX.sym("k2_orient")
    rho = K.pose_of(K.world_fk(eta, robot))
    J = ca.jacobian(rho, eta) @ K.j1(eta)
    e = rho_d - rho
    e = ca.vertcat(e[0:3], *[wrap(CasadiOps, e[i]) for i in range(3, 6)])
    JJt = J @ J.T
    w = ca.sqrt(ca.fmax(ca.det(JJt), 0))
    if damped:
        lam2 = ca.if_else(w < DLS_W0, DLS_LAMBDA0 ** 2 * (1 - w / DLS_W0) ** 2, 0)
        JJt = JJt + lam2 * ca.SX.eye(6)
    xi = J.T @ ca.solve(JJt, rho_dot + ca.vertcat(k2 * e[0:3], k2_orient * e[3:6]))
    kappa = ca.mtimes(ca.DM(K.allocation_matrix(robot)), xi)
    name = "dls_step" if damped else "pinv_step"
    return ca.Function(name, [eta, rho_d, rho_dot, k2, k2_orient], [xi, kappa, e, w],
                       ["eta", "rho_d", "rho_dot_d", "k2", "k2_orient"], ["xi", "kappa", "rho_err", "w"], {"cse": True})


class ResolvedController:
    """The Python reference controller: holds the state (heading, branch, q6 seed, and for the difference
    feedforward the last eta_d, the last difference and how many steps of history there are) between steps.
    The command follows the C contract (model/contract.py): on a safe command xi = kappa = 0 and eta_d is the
    measured eta; an over-limit command is scaled (FLAG_LIMITED)."""

    def __init__(self, robot, branch=los.DEFAULT_BRANCH, k1=DEFAULT_K1, psi_hold=0.0, q6_seed=0.0,
                 feedforward="exact", rate=DEFAULT_RATE, eta_d_prev=None, d_prev=None, ff_count=0):
        self.f = resolved_step_function(robot, feedforward, float(rate))
        self.limits = np.array(robot.actuator_limits)
        self.feedforward = feedforward
        self.rate = float(rate) if feedforward == "difference" else None  # the rate the step is made for
        self.branch, self.k1, self.psi_hold, self.q6_seed = tuple(branch), float(k1), float(psi_hold), float(q6_seed)
        self.eta_d_prev = np.zeros(9) if eta_d_prev is None else np.array(eta_d_prev, dtype=float)
        self.d_prev = np.zeros(9) if d_prev is None else np.array(d_prev, dtype=float)
        self.ff_count = ff_count

    def step(self, eta, rho_d, rho_dot_d, rho_ddot_d):
        """Returns (xi[9], kappa[10], eta_d[9], flags) and advances the state."""
        args = [eta, rho_d, rho_dot_d, rho_ddot_d, self.psi_hold, self.q6_seed, self.branch, self.k1]
        if self.feedforward == "difference":
            args += [self.eta_d_prev, self.d_prev, self.ff_count]
        res = self.f(*args)
        xi, kappa, eta_d, flags, psi_next, q6_next = res[:6]
        flags = int(flags)
        xi, kappa, eta_d = np.asarray(xi).ravel(), np.asarray(kappa).ravel(), np.asarray(eta_d).ravel()
        if not all(np.all(np.isfinite(np.asarray(v))) for v in [xi, kappa, eta_d, psi_next, q6_next] + list(res[6:])):
            flags |= FLAG_NONFINITE_RESULT  # as the C: every output and next-state value must be finite
        if flags & (FLAG_UNREACHABLE | FLAG_NONFINITE_RESULT):
            self.ff_count = 0  # a safe command breaks the history: the next step starts it again
            return np.zeros(9), np.zeros(10), np.array(eta, dtype=float), flags
        xi, kappa, limited = limit_command(xi, kappa, self.limits)
        self.psi_hold, self.q6_seed = float(psi_next), float(q6_next)
        if self.feedforward == "difference":
            self.eta_d_prev, self.d_prev = np.asarray(res[6]).ravel(), np.asarray(res[7]).ravel()
            self.ff_count = int(res[8])
        return xi, kappa, eta_d, flags | (FLAG_LIMITED if limited else 0)


class PinvController:
    """The conventional law (eq. 5), or with damped=True its damped least-squares variant. Same protocol as
    ResolvedController; eta_d is None (the law resolves no configuration)."""

    def __init__(self, robot, k2=DEFAULT_K2, damped=False, k2_orient=DEFAULT_K2):
        self.f = pinv_step_function(robot, damped)
        self.limits = np.array(robot.actuator_limits)
        self.k2, self.k2_orient = float(k2), float(k2_orient)

    def step(self, eta, rho_d, rho_dot_d, rho_ddot_d=None):
        xi, kappa, _, _ = self.f(eta, rho_d, rho_dot_d, self.k2, self.k2_orient)
        xi, kappa = np.asarray(xi).ravel(), np.asarray(kappa).ravel()
        if not (np.all(np.isfinite(xi)) and np.all(np.isfinite(kappa))):
            return np.zeros(9), np.zeros(10), None, FLAG_NONFINITE_RESULT
        xi, kappa, limited = limit_command(xi, kappa, self.limits)
        return xi, kappa, None, FLAG_LIMITED if limited else 0
