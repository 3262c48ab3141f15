"""Closed-loop simulator: a sampled controller with zero-order hold driving the plant of sim/plant.py.

API
---
`simulate(robot, controller, trajectory, ...) -> SimResult` accepts any controller with the protocol of
model/laws.py (the Python references, the C wrappers of rmc.host, the emulated firmware of rmc.firmware):

    controller.step(eta, rho_d, rho_dot_d, rho_ddot_d) -> (xi (9,), kappa (10,), eta_d (9,) or None, status)

The plant acts on kappa (actuator velocities); xi is recorded as given. A controller with a `rate` attribute that
is not None was made for that control rate (the difference feedforward): another control rate is refused.

Per control step m (time ctrl_t[m]) the result records exactly what went in and out:
    ctrl_eta[m]        eta measured (the plant state at ctrl_t[m]; no sensor noise)
    ctrl_rho_d[m], ctrl_rho_dot_d[m], ctrl_rho_ddot_d[m]   the reference fed to the controller
    ctrl_xi[m], ctrl_kappa[m], ctrl_eta_d[m] (NaN when None), ctrl_flags[m]   its outputs
    ctrl_kappa_applied[m], ctrl_scale[m]                   after the plant's actuator limits (scale < 1: limited)
so `replay(other_controller, result)` feeds a second controller exactly the reference loop's inputs.
At plant rate (t[0] = t0 .. t[-1] = t0 + duration): t, eta (N, 9), rho (end-effector pose, by FK), rho_d.

Defaults: controller 200 Hz, plant 1 kHz RK4 (5 plant steps per control step). 200 Hz because (a) the
zero-order hold turns the continuous decay exp(-k1 t) into (1 - k1 h)^n, a rate error of about k1 h / 2: 1.3 % at
k1 = 5 and 2.6 % at the sweep's k1 = 10; (b) 5 ms is a period a Cortex-M controller meets with the resolved step;
(c) the eight Table 2 runs stay well within a minute.
Initial error (INITIAL_ERROR): the robot starts at eta_d(t0) + (0.05 m, -0.05 m, -0.05 rad, then 0.05, 0.05,
0.05, -0.05, 0.05, 0.05 rad on the six joints), on the default IK branch, for every law.
"""
import math
import sys
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from rmc.model import contract
from rmc.model import kinematics as K
from rmc.model import laws
from rmc.model import resolve as los

from .plant import Plant
from .plantspec import KINEMATIC

DEFAULT_CONTROL_RATE = laws.DEFAULT_RATE  # Hz
DEFAULT_PLANT_RATE = 1000.0  # Hz
INITIAL_ERROR = np.array([0.05, -0.05, -0.05, 0.05, 0.05, 0.05, -0.05, 0.05, 0.05])
LAWS = tuple(contract.LAWS)


def initial_heading(trajectory):
    """Line-of-sight heading at the first instant the planar speed is above the hold threshold (0 if never)."""
    t = np.linspace(trajectory.t0, trajectory.t_end, 2001)
    rd = trajectory.sample(t)[1]
    moving = np.hypot(rd[:, 0], rd[:, 1]) >= los.HEADING_SPEED_EPS
    if not moving.any():
        return 0.0
    k = int(np.argmax(moving))
    return float(math.atan2(rd[k, 1], rd[k, 0]))


def initial_state(robot, trajectory, initial_error=INITIAL_ERROR, branch=los.DEFAULT_BRANCH):
    """eta_d(t0) on the branch plus the stated initial error. Raises ValueError if t0's pose is unreachable."""
    rho, rd, rdd = trajectory.sample(trajectory.t0)
    eta_d, _, flags = los.resolve(robot, rho, rd, rdd, branch, initial_heading(trajectory), 0.0)
    if flags & los.FLAG_UNREACHABLE:
        raise ValueError(f"the start pose {np.round(rho, 4).tolist()} is outside the arm's workspace")
    return eta_d + np.asarray(initial_error, dtype=float)


def controller_state(law, trajectory=None, gain=None, gains=None):
    """The initial state fields the simulator sets: the held heading at the trajectory's initial heading (laws
    that hold one), every gain of the law to `gain` when given, then the gains named in `gains`."""
    spec = contract.law(law)
    state = {}
    if trajectory is not None and any(f.name == "psi_hold" for f in spec.state):
        state["psi_hold"] = initial_heading(trajectory)
    if gain is not None:
        state.update({g.name: float(gain) for g in spec.gains()})
    for name, value in (gains or {}).items():
        if name not in {g.name for g in spec.gains()}:
            raise ValueError(f"law {law} has no gain {name!r} (its gains: "
                             f"{', '.join(g.name for g in spec.gains())})")
        state[name] = float(value)
    return state


def make_controller(robot, law, gain=None, trajectory=None, gains=None):
    """The Python reference controller of a law (model/contract.py), its state from `controller_state` (default
    gains 5)."""
    return contract.reference(law, robot, **controller_state(law, trajectory, gain, gains))


@dataclass
class SimResult:
    robot: str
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
    plant: str = KINEMATIC.name
    kappa_actual: np.ndarray = None  # actuator velocities over each plant step (N - 1, 10)

    @property
    def limited(self):
        """Per control step: was the command over an actuator limit (scaled by the controller, RMC_STATUS_LIMITED,
        or by the plant)?"""
        return (self.ctrl_scale < 1.0) | ((self.ctrl_flags & contract.STATUS["LIMITED"]) != 0)


def first_unreachable(robot, trajectory, rate=100.0, branch=los.DEFAULT_BRANCH):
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
def _fk_map(robot, n):
    return K.functions(robot)["fk"].map(n)


def poses(robot, eta):
    """End-effector poses (N, 6) of configurations (N, 9), by the model's FK."""
    eta = np.atleast_2d(np.asarray(eta, dtype=float))
    return np.asarray(_fk_map(robot, len(eta))(eta.T)[0]).T


def domain_violation(robot, law, trajectory, rate=100.0):
    """None, or a message naming the first sample (time, field, element) of the trajectory outside the law's
    declared domain (model/contract.py): there every variant of the step refuses to compute."""
    spec = contract.law(law)
    n = max(4, int(round((trajectory.t_end - trajectory.t0) * rate)) + 1)
    t = np.linspace(trajectory.t0, trajectory.t_end, n)
    samples = dict(zip(("rho_d", "rho_dot_d", "rho_ddot_d"), trajectory.sample(t)))
    for fl in spec.inputs:
        if fl.name not in samples:
            continue
        iv = np.array(fl.intervals(robot))
        bad = (samples[fl.name] < iv[:, 0]) | (samples[fl.name] > iv[:, 1])
        if bad.any():
            k, j = np.argwhere(bad)[0]
            return (f"at t = {t[k]:.3f} s {fl.name}[{j}] = {samples[fl.name][k, j]:.6g} is outside the declared "
                    f"domain [{iv[j, 0]:.6g}, {iv[j, 1]:.6g}] of law {law} for robot {robot.name}")
    return None


def check_rate(controller, control_rate):
    """Refuse a controller made for another control rate (the difference feedforward has its rate built in)."""
    rate = getattr(controller, "rate", None)
    if rate is not None and abs(rate - control_rate) > 1e-9 * control_rate:
        raise ValueError(f"the controller is made for a control rate of {rate:g} Hz, not {control_rate:g} Hz")


def simulate(robot, controller, trajectory, duration=None, ideal=False, seed=0, control_rate=None,
             plant_rate=DEFAULT_PLANT_RATE, eta0=None, initial_error=INITIAL_ERROR, progress=None, plant=KINEMATIC):
    """Run the closed loop from trajectory.t0 for `duration` s (default: the whole trajectory).

    plant: a PlantSpec (sim/plantspec.py); control_rate defaults to its rate. eta0 defaults to
    initial_state(robot, trajectory, initial_error). progress: None, or a callable(fraction).
    """
    control_rate = plant.control_rate if control_rate is None else float(control_rate)
    n_sub = check_rates(control_rate, plant_rate)
    check_rate(controller, control_rate)
    duration = trajectory.t_end - trajectory.t0 if duration is None else float(duration)
    n_ctrl = control_steps(duration, control_rate)
    eta0 = initial_state(robot, trajectory, initial_error) if eta0 is None else np.asarray(eta0, dtype=float)
    t0 = trajectory.t0
    ctrl_t = t0 + np.arange(n_ctrl) / control_rate
    ref = trajectory.sample(ctrl_t)
    sim_plant = Plant(robot, eta0, t0, 1.0 / plant_rate, ideal, seed, plant)

    n_plant = n_ctrl * n_sub
    eta = np.empty((n_plant + 1, 9))
    eta[0] = eta0
    velocity = np.empty((n_plant, 10))
    log = {k: np.empty((n_ctrl, n)) for k, n in (("eta", 9), ("xi", 9), ("kappa", 10), ("kappa_applied", 10),
                                                   ("eta_d", 9))}
    scale = np.empty(n_ctrl)
    flags = np.empty(n_ctrl, dtype=np.int64)
    report = max(1, n_ctrl // 20)
    for m in range(n_ctrl):
        measured = sim_plant.measure()
        xi, kappa, eta_d, flags[m] = controller.step(measured, ref[0][m], ref[1][m], ref[2][m])
        kappa = np.asarray(kappa, dtype=float).reshape(10)
        kappa_applied, scale[m] = sim_plant.command(kappa)
        span = slice(m * n_sub, (m + 1) * n_sub)
        eta[1 + m * n_sub: 1 + (m + 1) * n_sub], velocity[span] = sim_plant.run(n_sub)
        log["eta"][m], log["xi"][m], log["kappa"][m], log["kappa_applied"][m] = measured, xi, kappa, kappa_applied
        log["eta_d"][m] = np.nan if eta_d is None else eta_d
        if progress is not None and (m + 1) % report == 0:
            progress((m + 1) / n_ctrl)

    t = t0 + np.arange(n_plant + 1) / plant_rate
    return SimResult(
        robot=robot.name, trajectory=getattr(trajectory, "name", "trajectory"), ideal=bool(ideal), seed=int(seed),
        control_rate=float(control_rate), plant_rate=float(plant_rate), eta0=eta0,
        t=t, eta=eta, rho=poses(robot, eta), rho_d=trajectory.sample(t)[0],
        ctrl_t=ctrl_t, ctrl_eta=log["eta"], ctrl_rho_d=ref[0], ctrl_rho_dot_d=ref[1], ctrl_rho_ddot_d=ref[2],
        ctrl_xi=log["xi"], ctrl_kappa=log["kappa"], ctrl_kappa_applied=log["kappa_applied"], ctrl_scale=scale,
        ctrl_eta_d=log["eta_d"], ctrl_flags=flags, plant=plant.name, kappa_actual=velocity,
        info={"uncertainty": sim_plant.uncertainty, "n_sub": n_sub,
              "accel_limited_steps": sim_plant.accel_limited_steps, "joint_limit_steps": sim_plant.joint_limit_steps})


def check_rates(control_rate, plant_rate):
    """Plant steps per control step; ValueError unless the plant rate is >= 1 kHz and a multiple of the control
    rate."""
    n_sub = plant_rate / control_rate
    if not (control_rate > 0 and plant_rate >= 1000 and abs(n_sub - round(n_sub)) < 1e-9):
        raise ValueError(f"plant rate {plant_rate} Hz must be >= 1000 Hz and a multiple of the control rate "
                         f"{control_rate} Hz")
    return int(round(n_sub))


def control_steps(duration, control_rate):
    n_ctrl = int(round(duration * control_rate))
    if n_ctrl < 1:
        raise ValueError(f"duration {duration} s is shorter than one control period")
    return n_ctrl


@dataclass
class Replay:
    """A controller's outputs on the recorded inputs of a run, per control step."""
    xi: np.ndarray
    kappa: np.ndarray
    eta_d: np.ndarray     # NaN where the controller gives none
    status: np.ndarray


def replay(controller, result):
    """Feed a controller exactly the recorded inputs of a run."""
    n = len(result.ctrl_t)
    out = Replay(np.empty((n, 9)), np.empty((n, 10)), np.full((n, 9), np.nan), np.empty(n, dtype=np.int64))
    for m in range(n):
        xi, kappa, eta_d, out.status[m] = controller.step(result.ctrl_eta[m], result.ctrl_rho_d[m],
                                                          result.ctrl_rho_dot_d[m], result.ctrl_rho_ddot_d[m])
        out.xi[m], out.kappa[m] = xi, kappa
        if eta_d is not None:
            out.eta_d[m] = eta_d
    return out


def stderr_progress(label):
    """A progress callable that writes `label: NN%` on stderr."""
    def report(fraction):
        end = "\n" if fraction >= 1 else ""
        print(f"\r{label}: {fraction * 100:3.0f}%", end=end, file=sys.stderr, flush=True)
    return report
