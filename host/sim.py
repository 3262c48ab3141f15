"""Closed-loop simulator: a sampled controller with zero-order hold driving the plant of host/plant.py.

API (stable; the C-in-the-loop work builds on it)
-------------------------------------------------
`simulate(controller, trajectory, ...) -> SimResult` accepts ANY controller object with

    controller.step(eta, rho_d, rho_dot_d, rho_ddot_d) -> tuple (xi (9,), kappa (10,), *extra)

(numpy arrays or anything np.asarray turns into them). If the tuple has four or more elements, the third is
taken as eta_d (9,) and the fourth as integer flags (the ResolvedController's (xi, kappa, eta_d, flags)); others
are recorded as NaN / -1. The plant acts on kappa (actuator velocities); xi is recorded as given.

Per control step m (time ctrl_t[m]) the result records exactly what went in and out:
    ctrl_eta[m]        eta measured (the plant state at ctrl_t[m]; no sensor noise)
    ctrl_rho_d[m], ctrl_rho_dot_d[m], ctrl_rho_ddot_d[m]   the reference fed to the controller
    ctrl_xi[m], ctrl_kappa[m]                              its outputs (ctrl_eta_d, ctrl_flags if given)
    ctrl_kappa_applied[m], ctrl_scale[m]                   after the actuator limits (scale < 1: limited)
so `replay(other_controller, result)` feeds a second controller exactly the reference loop's inputs.
At plant rate (t[0] = t0 .. t[-1] = t0 + duration): t, eta (N, 9), rho (end-effector pose, by FK), rho_d.

Defaults: controller 200 Hz, plant 1 kHz RK4 (5 plant steps per control step). 200 Hz because (a) the
zero-order hold turns the continuous decay exp(-k1 t) into (1 - k1 h)^n, a rate error of about k1 h / 2: 1.3 % at
k1 = 5 and 2.6 % at the sweep's k1 = 10, well inside the 5 % the issue asks; (b) 5 ms is a period a Cortex-M
controller meets with the ~750-operation resolved step; (c) the eight Table 2 runs stay well within a minute.
Initial error (INITIAL_ERROR): the robot starts at eta_d(t0) + (0.05 m, -0.05 m, -0.05 rad, then 0.05, 0.05,
0.05, -0.05, 0.05, 0.05 rad on the six joints), on the default IK branch, for both laws.
"""
import math
import sys
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from model import kinematics as K
from model import laws
from model import params as P
from model import resolve as los

from .plant import Plant

DEFAULT_CONTROL_RATE = 200.0  # Hz
DEFAULT_PLANT_RATE = 1000.0  # Hz
INITIAL_ERROR = np.array([0.05, -0.05, -0.05, 0.05, 0.05, 0.05, -0.05, 0.05, 0.05])
LAWS = ("resolved", "resolved_fd", "pinv", "dls")  # resolved_fd: difference feedforward (model.laws)


def initial_heading(trajectory):
    """Line-of-sight heading at the first instant the planar speed is above the hold threshold (0 if never)."""
    t = np.linspace(trajectory.t0, trajectory.t_end, 2001)
    rd = trajectory.sample(t)[1]
    moving = np.hypot(rd[:, 0], rd[:, 1]) >= los.HEADING_SPEED_EPS
    if not moving.any():
        return 0.0
    k = int(np.argmax(moving))
    return float(math.atan2(rd[k, 1], rd[k, 0]))


def initial_state(trajectory, initial_error=INITIAL_ERROR, branch=los.DEFAULT_BRANCH, robot=P.DEFAULT):
    """eta_d(t0) on the branch plus the stated initial error. Raises ValueError if t0's pose is unreachable."""
    rho, rd, rdd = trajectory.sample(trajectory.t0)
    eta_d, _, flags = los.resolve(rho, rd, rdd, branch, initial_heading(trajectory), 0.0, robot)
    if flags & los.FLAG_UNREACHABLE:
        raise ValueError(f"the start pose {np.round(rho, 4).tolist()} is outside the arm's workspace")
    return eta_d + np.asarray(initial_error, dtype=float)


def make_controller(law, gain=None, trajectory=None, robot=P.DEFAULT):
    """The Python reference controller of a law ('resolved', 'resolved_fd', 'pinv', 'dls') with gain k1 or k2."""
    if law in laws.RESOLVED_LAWS:
        psi0 = initial_heading(trajectory) if trajectory is not None else 0.0
        return laws.ResolvedController(k1=laws.DEFAULT_K1 if gain is None else gain, psi_hold=psi0, robot=robot,
                                       feedforward=laws.RESOLVED_LAWS[law], rate=DEFAULT_CONTROL_RATE)
    if law in ("pinv", "dls"):
        return laws.PinvController(k2=laws.DEFAULT_K2 if gain is None else gain, damped=law == "dls", robot=robot)
    raise ValueError(f"unknown law {law!r} (expected one of {', '.join(LAWS)})")


@dataclass
class SimResult:
    trajectory: str
    ideal: bool
    seed: int
    control_rate: float
    plant_rate: float
    eta0: np.ndarray
    # plant rate
    t: np.ndarray
    eta: np.ndarray
    rho: np.ndarray
    rho_d: np.ndarray
    # control rate: inputs and outputs of every controller step
    ctrl_t: np.ndarray
    ctrl_eta: np.ndarray
    ctrl_rho_d: np.ndarray
    ctrl_rho_dot_d: np.ndarray
    ctrl_rho_ddot_d: np.ndarray
    ctrl_xi: np.ndarray
    ctrl_kappa: np.ndarray
    ctrl_kappa_applied: np.ndarray
    ctrl_scale: np.ndarray
    ctrl_eta_d: np.ndarray
    ctrl_flags: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def limited(self):
        """Per control step: was any actuator limit active?"""
        return self.ctrl_scale < 1.0


def first_unreachable(trajectory, rate=100.0, branch=los.DEFAULT_BRANCH, robot=P.DEFAULT):
    """The first sampled time at which the resolved target is outside the arm's workspace, or None."""
    n = max(4, int(round((trajectory.t_end - trajectory.t0) * rate)) + 1)
    t = np.linspace(trajectory.t0, trajectory.t_end, n)
    rho, rd, rdd = trajectory.sample(t)
    moving = np.hypot(rd[:, 0], rd[:, 1]) >= los.HEADING_SPEED_EPS
    psi = np.where(moving, np.arctan2(rd[:, 1], rd[:, 0]), np.nan)
    psi[0] = initial_heading(trajectory) if not moving[0] else psi[0]
    for k in range(1, n):  # a held heading is the last defined one
        if np.isnan(psi[k]):
            psi[k] = psi[k - 1]
    flags = np.asarray(los.resolve_function(robot).map(n)(rho.T, rd.T, rdd.T, psi[None, :], 0.0,
                                                           np.array(branch, dtype=float))[2]).ravel()
    bad = np.nonzero(flags.astype(int) & los.FLAG_UNREACHABLE)[0]
    return float(t[bad[0]]) if len(bad) else None


@lru_cache(maxsize=None)
def _fk_map(n, robot=P.DEFAULT):
    return K.functions(robot)["fk"].map(n)


def poses(eta, robot=P.DEFAULT):
    """End-effector poses (N, 6) of configurations (N, 9), by the model's FK."""
    eta = np.atleast_2d(np.asarray(eta, dtype=float))
    return np.asarray(_fk_map(len(eta), robot)(eta.T)[0]).T


def simulate(controller, trajectory, duration=None, ideal=False, seed=0, control_rate=DEFAULT_CONTROL_RATE,
             plant_rate=DEFAULT_PLANT_RATE, eta0=None, initial_error=INITIAL_ERROR, robot=P.DEFAULT,
             progress=None):
    """Run the closed loop from trajectory.t0 for `duration` s (default: the whole trajectory).

    eta0 defaults to initial_state(trajectory, initial_error). progress: None, or a callable(fraction).
    """
    n_sub = plant_rate / control_rate
    if not (control_rate > 0 and plant_rate >= 1000 and abs(n_sub - round(n_sub)) < 1e-9):
        raise ValueError(f"plant rate {plant_rate} Hz must be >= 1000 Hz and a multiple of the control rate "
                         f"{control_rate} Hz")
    n_sub = int(round(n_sub))
    rate = getattr(controller, "rate", None)  # a difference feedforward is generated for one control rate
    if getattr(controller, "feedforward", "exact") == "difference" and abs(rate - control_rate) > 1e-9 * control_rate:
        raise ValueError(f"the controller's difference feedforward is made for {rate:g} Hz, not the control rate "
                         f"{control_rate:g} Hz")
    duration = trajectory.t_end - trajectory.t0 if duration is None else float(duration)
    n_ctrl = int(round(duration * control_rate))
    if n_ctrl < 1:
        raise ValueError(f"duration {duration} s is shorter than one control period")
    eta0 = initial_state(trajectory, initial_error, robot=robot) if eta0 is None else np.asarray(eta0, dtype=float)
    t0 = trajectory.t0
    ctrl_t = t0 + np.arange(n_ctrl) / control_rate
    ref = trajectory.sample(ctrl_t)
    plant = Plant(eta0, t0, 1.0 / plant_rate, ideal, seed, robot)

    n_plant = n_ctrl * n_sub
    eta = np.empty((n_plant + 1, 9))
    eta[0] = eta0
    log = {k: np.empty((n_ctrl, n)) for k, n in (("eta", 9), ("xi", 9), ("kappa", 10), ("kappa_applied", 10),
                                                   ("eta_d", 9))}
    scale = np.empty(n_ctrl)
    flags = np.full(n_ctrl, -1, dtype=np.int64)
    report = max(1, n_ctrl // 20)
    for m in range(n_ctrl):
        measured = plant.eta.copy()
        out = controller.step(measured, ref[0][m], ref[1][m], ref[2][m])
        xi = np.asarray(out[0], dtype=float).reshape(9)
        kappa = np.asarray(out[1], dtype=float).reshape(10)
        xi_applied, kappa_applied, scale[m] = plant.applied_xi(kappa)
        eta[1 + m * n_sub: 1 + (m + 1) * n_sub] = plant.advance(xi_applied, n_sub)
        log["eta"][m], log["xi"][m], log["kappa"][m], log["kappa_applied"][m] = measured, xi, kappa, kappa_applied
        if len(out) >= 4:
            log["eta_d"][m] = np.asarray(out[2], dtype=float).reshape(9)
            flags[m] = int(out[3])
        else:
            log["eta_d"][m] = np.nan
        if progress is not None and (m + 1) % report == 0:
            progress((m + 1) / n_ctrl)

    t = t0 + np.arange(n_plant + 1) / plant_rate
    return SimResult(
        trajectory=getattr(trajectory, "name", "trajectory"), ideal=bool(ideal), seed=int(seed),
        control_rate=float(control_rate), plant_rate=float(plant_rate), eta0=eta0,
        t=t, eta=eta, rho=poses(eta, robot), rho_d=trajectory.sample(t)[0],
        ctrl_t=ctrl_t, ctrl_eta=log["eta"], ctrl_rho_d=ref[0], ctrl_rho_dot_d=ref[1], ctrl_rho_ddot_d=ref[2],
        ctrl_xi=log["xi"], ctrl_kappa=log["kappa"], ctrl_kappa_applied=log["kappa_applied"], ctrl_scale=scale,
        ctrl_eta_d=log["eta_d"], ctrl_flags=flags,
        info={"uncertainty": plant.uncertainty, "n_sub": n_sub})


def replay(controller, result):
    """Feed a controller exactly the recorded inputs of a run. Returns (xi (M, 9), kappa (M, 10))."""
    xi, kappa = np.empty_like(result.ctrl_xi), np.empty_like(result.ctrl_kappa)
    for m in range(len(result.ctrl_t)):
        out = controller.step(result.ctrl_eta[m], result.ctrl_rho_d[m], result.ctrl_rho_dot_d[m],
                              result.ctrl_rho_ddot_d[m])
        xi[m], kappa[m] = np.asarray(out[0]).reshape(9), np.asarray(out[1]).reshape(10)
    return xi, kappa


def stderr_progress(label):
    """A progress callable that writes `label: NN%` on stderr."""
    def report(fraction):
        end = "\n" if fraction >= 1 else ""
        print(f"\r{label}: {fraction * 100:3.0f}%", end=end, file=sys.stderr, flush=True)
    return report
