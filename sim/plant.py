"""The simulated robot: eta_dot = J1(eta) xi_applied + d(t), integrated by RK4 (eq. 2 plus the paper's Assumption 2),
behind the actuators and sensors a plant description (sim/plantspec.py) sets.

The plant receives the controller's actuator velocities kappa (wheel speeds, joint rates), not xi: that is where
the limits, the actuator dynamics and the model uncertainty act, as on the real robot.

1. Velocity limits (always on, also with --ideal): the robot's (model/robot.py) wheel-rate and joint-rate limits;
   jr2: |w_i| <= 3 m/s / r_w = 39.5 rad/s (the base's 3 m/s top speed), |qdot_i| <= pi rad/s (180 deg/s).
   "scale" (the kinematic profile): a command beyond a limit is scaled down as a whole (all ten actuators by the
   same factor), which keeps the direction of the motion. "clip": each actuator clips its own setpoint. Either
   way the step is then marked `limited`; a non-finite command stops the robot.
2. Actuation latency: a command reaches the actuators a whole number of plant steps after it is issued; before the
   first one arrives they are commanded to rest.
3. Actuator dynamics (when the description has a lag or an acceleration limit; the actuators then start at rest):
   per plant step each velocity moves towards its command as a first-order lag, v <- c + (v - c) exp(-dt / tau)
   (the exact response to a command held over the step), and the change is clipped to +-a dt. The velocity is held
   over the plant step. Without dynamics the velocity is the command (it jumps, also from rest at t0).
4. Joint position limits: a joint that reaches a limit stops there (its velocity is zeroed while it pushes on).
5. Model uncertainty (off with --ideal): each wheel's true radius differs from the nominal one by up to +-2 %,
   each wheel's rollers slip 0-3 % (its ground speed is r_i (1 - s_i) w_i), each joint's rate differs from the
   command by up to +-1 % (servo gain). The base velocity follows from the four wheel ground speeds by the
   least-squares forward map of the SPEC's wheel model (the wheels are over-determined).
6. Disturbance (off with --ideal): d(t) (9 components, world frame for the base) is bounded and slowly varying, as in
   Assumption 2: per component a constant bias plus three sinusoids of 0.02-0.1 Hz with random phases,
   |d_i| <= 0.02 m/s (x, y), 0.02 rad/s (psi), 0.01 rad/s (joints).
7. Measurement (`measure`): the pose of a whole number of plant steps ago (measurement latency), the base pose from
   odometry when the description says so (the nominal wheel model integrated from the actual wheel speeds, so
   radius error, slip and the disturbance make it drift), plus Gaussian noise (off with --ideal).
All random draws come from numpy's default_rng(seed): the uncertainty, then the disturbance, then the noise.
"""
import math
from dataclasses import dataclass

import numpy as np

from rmc.model import kinematics as K

from .plantspec import KINEMATIC

WHEEL_RADIUS_ERROR = KINEMATIC.wheel_radius_error
ROLLER_SLIP_MAX = KINEMATIC.roller_slip
JOINT_GAIN_ERROR = KINEMATIC.joint_gain_error
DISTURBANCE_BOUND = np.array(KINEMATIC.disturbance_bound)
DISTURBANCE_FREQ = KINEMATIC.disturbance_freq


def actuator_limits(robot):
    return np.array(robot.actuator_limits)


def saturate(kappa, limits):
    """Scale the whole command down so every actuator is within its limit. Returns (kappa, scale <= 1)."""
    kappa = np.asarray(kappa, dtype=float)
    ratio = np.max(np.abs(kappa) / limits)
    if not np.isfinite(ratio):  # a NaN/inf command from a faulty controller: stop
        return np.zeros_like(kappa), 0.0
    if ratio <= 1.0:
        return kappa, 1.0
    return kappa / ratio, 1.0 / ratio


def clip(kappa, limits):
    """Clip each actuator to its own limit. Returns (kappa, scale): scale < 1 when some actuator was clipped."""
    kappa = np.asarray(kappa, dtype=float)
    if not np.all(np.isfinite(kappa)):
        return np.zeros_like(kappa), 0.0
    ratio = np.max(np.abs(kappa) / limits)
    if ratio <= 1.0:
        return kappa, 1.0
    return np.clip(kappa, -limits, limits), 1.0 / ratio


VELOCITY_LIMIT = {"scale": saturate, "clip": clip}


class Disturbance:
    """d(t) (9,): bounded, slowly varying (Assumption 2); zero when disabled."""

    def __init__(self, rng=None, bound=DISTURBANCE_BOUND, enabled=True, freq=DISTURBANCE_FREQ):
        self.enabled = enabled
        self.bound = np.asarray(bound, dtype=float)
        if not enabled:
            return
        n = len(self.bound)
        self.bias = rng.uniform(-0.4, 0.4, n) * self.bound
        amp = rng.uniform(0.5, 1.0, (n, 3))
        self.amp = amp / amp.sum(axis=1, keepdims=True) * 0.6 * self.bound[:, None]  # |bias| + sum amp <= bound
        self.freq = 2 * math.pi * rng.uniform(*freq, (n, 3))
        self.phase = rng.uniform(0, 2 * math.pi, (n, 3))

    def __call__(self, t):
        """d at times t: (9,) for scalar t, (N, 9) for an array."""
        t = np.asarray(t, dtype=float)
        if not self.enabled:
            return np.zeros(t.shape + (len(self.bound),))
        s = np.sin(self.freq * t[..., None, None] + self.phase)
        return self.bias + np.sum(self.amp * s, axis=-1)


@dataclass
class Uncertainty:
    wheel_radius: np.ndarray  # true radii (4,)
    slip: np.ndarray  # roller slip (4,)
    joint_gain: np.ndarray  # true rate / commanded rate (6,)


def draw_uncertainty(rng, robot, ideal=False, spec=KINEMATIC):
    r = robot.wheel_radius
    if ideal:
        return Uncertainty(np.full(4, r), np.zeros(4), np.ones(6))
    e, s, g = spec.wheel_radius_error, spec.roller_slip, spec.joint_gain_error
    return Uncertainty(r * (1 + rng.uniform(-e, e, 4)), rng.uniform(0, s, 4), 1 + rng.uniform(-g, g, 6))


@dataclass
class Draws:
    """Everything random of one run, in the order it is drawn from default_rng(seed)."""
    uncertainty: Uncertainty
    disturbance: Disturbance
    rng: np.random.Generator  # what is left: the measurement noise comes from it


def draw(robot, seed, ideal=False, spec=KINEMATIC):
    rng = np.random.default_rng(seed)
    u = draw_uncertainty(rng, robot, ideal, spec)
    d = Disturbance(rng, spec.disturbance_bound, not ideal, spec.disturbance_freq)
    return Draws(u, d, rng)


def noise_sigma(spec, ideal):
    """The nine measurement-noise standard deviations, or None when the controller sees the pose exactly."""
    return None if ideal or not spec.noisy else np.array(spec.noise_sigma())


class Plant:
    """State eta (9,), time t, actuator velocities (10,). The loop calls `measure()`, `command(kappa)` and
    `run(n_steps)` once per control step; `applied_xi` and `advance` are the kinematic plant's two halves."""

    def __init__(self, robot, eta0, t0=0.0, dt=1e-3, ideal=False, seed=0, spec=KINEMATIC):
        draws = draw(robot, seed, ideal, spec)
        self.eta = np.array(eta0, dtype=float)
        self.t, self.dt, self.robot, self.spec = float(t0), float(dt), robot, spec
        self.limits = actuator_limits(robot)
        self.limit = VELOCITY_LIMIT[spec.velocity_limit]
        self.uncertainty, self.disturbance, self.rng = draws.uncertainty, draws.disturbance, draws.rng
        self.sigma = noise_sigma(spec, ideal)
        self.wheel_forward = np.linalg.pinv(K.wheel_geometry(robot.l))
        self.odometry_map = K.actuator_matrix(robot)  # nominal radius: what the robot believes
        u = self.uncertainty
        self.ground_speed = u.wheel_radius * (1 - u.slip)
        self.meas_lag, self.act_lag = spec.latency_steps(1.0 / dt)
        self.max_change = np.array(spec.accel_limits(robot)) * dt
        taus = np.array(spec.lags())
        self.keep = np.where(taus > 0, np.exp(-dt / np.where(taus > 0, taus, 1.0)), 0.0)
        self.joint_min, self.joint_max = np.array(spec.joint_min), np.array(spec.joint_max)
        self.velocity = np.zeros(10)  # at rest
        self.step_index = 0
        self.pending = []  # (plant step it takes effect, command)
        self.active = np.zeros(10)  # the command the actuators follow
        self.true_history = [self.eta.copy()]
        self.odometry = self.eta[0:3].copy()
        self.odometry_history = [self.odometry.copy()]
        self.accel_limited_steps = 0
        self.joint_limit_steps = 0

    # ---- the kinematic plant: command held, velocities equal to it ----
    def applied_xi(self, kappa):
        """The body velocity the actuators really produce: (xi (9,), kappa after limits, scale)."""
        kappa, scale = self.limit(kappa, self.limits)
        return self.actuator_xi(kappa), kappa, scale

    def actuator_xi(self, velocity):
        """xi the actuator velocities produce (true radii, slip, joint gains)."""
        xi = np.empty(9)
        xi[0:3] = self.wheel_forward @ (self.ground_speed * velocity[0:4])
        xi[3:9] = self.uncertainty.joint_gain * velocity[4:10]
        return xi

    def advance(self, xi, n_steps):
        """RK4 over n_steps plant steps with xi held. Returns the states after each step (n_steps, 9)."""
        dt, out = self.dt, np.empty((n_steps, 9))
        u, v, r = float(xi[0]), float(xi[1]), float(xi[2])
        qdot = np.asarray(xi[3:9], dtype=float)
        x, y, psi = (float(e) for e in self.eta[0:3])
        q = self.eta[3:9].copy()
        t = self.t
        times = t + dt * np.arange(2 * n_steps + 1) / 2  # stage times: t, t + dt/2, t + dt, ...
        dist = self.disturbance(times)
        dist_base = dist[:, 0:3].tolist()  # python floats: the base loop is scalar math
        dist_arm = dist[:, 3:9]
        for k in range(n_steps):
            x, y, psi = _rk4_base(x, y, psi, u, v, r, dt, dist_base[2 * k], dist_base[2 * k + 1],
                                  dist_base[2 * k + 2])
            # arm: q_dot = qdot + d_q(t) does not depend on the state, RK4 is Simpson's rule
            q += dt * qdot + dt / 6 * (dist_arm[2 * k] + 4 * dist_arm[2 * k + 1] + dist_arm[2 * k + 2])
            out[k, 0], out[k, 1], out[k, 2] = x, y, psi
            out[k, 3:] = q
        self.eta = out[-1].copy()
        self.t = t + n_steps * dt
        return out

    # ---- the loop's interface ----
    def measure(self):
        """The configuration the controller sees now (latency, odometry, noise)."""
        if self.spec.kinematic:
            return self.eta.copy()
        k = max(0, len(self.true_history) - 1 - self.meas_lag)
        seen = self.true_history[k].copy()
        if self.spec.odometry:
            seen[0:3] = self.odometry_history[k]
        if self.sigma is not None:
            seen += self.rng.normal(size=9) * self.sigma
        return seen

    def command(self, kappa):
        """Issue a command: (kappa after the velocity limits, scale). It takes effect after the actuation latency."""
        kappa, scale = self.limit(np.asarray(kappa, dtype=float).reshape(10), self.limits)
        self.pending.append((self.step_index + self.act_lag, kappa))
        return kappa, scale

    def run(self, n_steps):
        """Advance n_steps plant steps under the commands issued. Returns (eta after each step (n, 9), actuator
        velocity over each step (n, 10))."""
        if self.spec.kinematic:  # the kinematic plant: velocities follow the command at once
            kappa = self.pending.pop()[1]
            self.step_index += n_steps
            velocity = np.tile(kappa, (n_steps, 1))
            return self.advance(self.actuator_xi(kappa), n_steps), velocity
        out, velocity = np.empty((n_steps, 9)), np.empty((n_steps, 10))
        for k in range(n_steps):
            while self.pending and self.pending[0][0] <= self.step_index:
                self.active = self.pending.pop(0)[1]
            self._actuators()
            out[k] = self._integrate(self.actuator_xi(self.velocity))
            velocity[k] = self.velocity
            self.step_index += 1
        return out, velocity

    def _actuators(self):
        """The actuator velocities over this plant step: the command, or the lag and acceleration limit towards it."""
        if self.spec.dynamic:
            target = self.active + (self.velocity - self.active) * self.keep
            change = np.clip(target - self.velocity, -self.max_change, self.max_change)
            self.accel_limited_steps += bool(np.any(change != target - self.velocity))
            self.velocity = self.velocity + change
        else:
            self.velocity = self.active.copy()
        self._stop_at_joint_limits()

    def _stop_at_joint_limits(self):
        q = self.eta[3:9]
        stopped = ((q >= self.joint_max) & (self.velocity[4:] > 0)) | ((q <= self.joint_min) & (self.velocity[4:] < 0))
        if stopped.any():
            self.velocity[4:][stopped] = 0.0
            self.joint_limit_steps += 1

    def _integrate(self, xi):
        """One plant step with xi held: the true state (RK4 with the disturbance) and the odometry."""
        eta = self.advance(xi, 1)[0]
        eta[3:9] = np.clip(eta[3:9], self.joint_min, self.joint_max)
        self.eta = eta.copy()
        self.true_history.append(self.eta.copy())
        if self.spec.odometry:
            u, v, r = (float(e) for e in self.odometry_map @ self.velocity[0:4])
            x, y, psi = (float(e) for e in self.odometry)
            self.odometry = np.array(_rk4_base(x, y, psi, u, v, r, self.dt, (0, 0, 0), (0, 0, 0), (0, 0, 0)))
            self.odometry_history.append(self.odometry.copy())
        return eta


def _rk4_base(x, y, psi, u, v, r, dt, d0, d1, d2):
    """One RK4 step of the base: x_dot = c u - s v + d_x, y_dot = s u + c v + d_y, psi_dot = r + d_psi, with the
    disturbance at the step's start, middle and end."""
    k1 = _base_rate(psi, u, v, r, d0)
    k2 = _base_rate(psi + dt / 2 * k1[2], u, v, r, d1)
    k3 = _base_rate(psi + dt / 2 * k2[2], u, v, r, d1)
    k4 = _base_rate(psi + dt * k3[2], u, v, r, d2)
    return (x + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            y + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
            psi + dt / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2]))


def _base_rate(psi, u, v, r, d):
    c, s = math.cos(psi), math.sin(psi)
    return (c * u - s * v + d[0], s * u + c * v + d[1], r + d[2])
