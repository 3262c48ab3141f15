"""Error measures of a run, eqs. 25-26 (SPEC): per axis RMS and ITAE, position and orientation error norms.

Errors are rho_d - rho at the plant's samples (1 kHz) with angle differences wrapped to (-pi, pi].
RMS: position in mm, angles in rad. ITAE = integral of (t - t0) |e| dt by the trapezoidal rule, in SI units
(m s^2 for position, rad s^2 for angles): the paper's "units" are not defined; these SI figures are the same
order as its Table 2 for runs of 30-40 s. Norms (eq. 25): position in mm, orientation in rad.

Post-transient RMS: over t >= t0 + min(TRANSIENT_S, half the run), the paper's "after initial transient point".
Peaks: the largest commanded actuator velocity (controller output), the largest actual actuator velocity and the
largest actuator acceleration (difference quotient of the actual velocity over a plant step, from rest before t0),
wheels and joints apart (rad/s, rad/s^2).

Instability is a result, not a number (`stability`): a run is unstable when its state or command is not finite
("non-finite"), when its position error exceeds DIVERGED_POS_MM or its orientation error DIVERGED_ORIENT_RAD at
any sample ("diverged"), or when its command is limited on more than SATURATED_FRACTION of the control steps
("saturated"). Its figures are still reported, marked; statistics over runs leave it out.
"""
import numpy as np

from rmc.model.ops import wrap_np

AXES = ("x", "y", "z", "alpha", "beta", "gamma")
RMS_SCALE = np.array([1000.0, 1000.0, 1000.0, 1.0, 1.0, 1.0])  # position m -> mm
RMS_UNITS = ("mm",) * 3 + ("rad",) * 3
ITAE_UNITS = ("m_s2",) * 3 + ("rad_s2",) * 3  # m s^2, rad s^2
TRANSIENT_S = 5.0  # s: ten time constants at the sweep's lowest gain, 2
DIVERGED_POS_MM = 500.0  # five times the stated initial error (about 100 mm)
DIVERGED_ORIENT_RAD = 1.0
SATURATED_FRACTION = 0.10
GROUPS = {"wheel": slice(0, 4), "joint": slice(4, 10)}
PEAK_QUANTITIES = ("command_rad_s", "rate_rad_s", "accel_rad_s2")
PEAK_NAMES = tuple(f"peak_{g}_{q}" for g in GROUPS for q in PEAK_QUANTITIES)


def pose_error(rho_d, rho):
    """rho_d - rho (N, 6), angles wrapped."""
    e = np.asarray(rho_d, dtype=float) - np.asarray(rho, dtype=float)
    e[..., 3:] = wrap_np(e[..., 3:])
    return e


def config_error(eta_d, eta):
    """eta_d - eta (N, 9), psi and joints wrapped."""
    e = np.asarray(eta_d, dtype=float) - np.asarray(eta, dtype=float)
    e[..., 2:] = wrap_np(e[..., 2:])
    return e


def rms(e):
    return np.sqrt(np.mean(np.asarray(e) ** 2, axis=0))


def itae(t, e):
    """integral of (t - t0) |e| dt, trapezoidal, per column."""
    t = np.asarray(t, dtype=float)
    f = (t - t[0])[:, None] * np.abs(e)
    return np.sum((f[1:] + f[:-1]) * np.diff(t)[:, None] / 2, axis=0)


def norms(e):
    """Eq. 25: position error norm (mm) and orientation error norm (rad), per sample."""
    return np.linalg.norm(e[:, 0:3], axis=1) * 1000.0, np.linalg.norm(e[:, 3:6], axis=1)


def decay_rate(t, err_norm, decades=2.0):
    """Exponential decay rate of an error norm: least-squares slope of -log|e| from the start until |e| first
    drops below 10^-decades of its initial value."""
    err_norm = np.asarray(err_norm, dtype=float)
    below = err_norm < err_norm[0] * 10.0 ** (-decades)
    end = int(np.argmax(below)) if below.any() else len(err_norm)
    if end < 3:
        raise ValueError("too few samples before the error decayed")
    return float(-np.polyfit(np.asarray(t[:end]) - t[0], np.log(err_norm[:end]), 1)[0]), end


def post_transient(t):
    """The samples after the initial transient: t >= t0 + min(TRANSIENT_S, half the run)."""
    t = np.asarray(t)
    return t >= t[0] + min(TRANSIENT_S, (t[-1] - t[0]) / 2)


def stability(finite, max_pos_err_mm, max_orient_err_rad, limited_steps, steps):
    """(unstable, reason or None) of a run from its extremes (see the module's docstring)."""
    if not finite:
        return True, "non-finite"
    if max_pos_err_mm > DIVERGED_POS_MM or max_orient_err_rad > DIVERGED_ORIENT_RAD:
        return True, "diverged"
    if limited_steps > SATURATED_FRACTION * steps:
        return True, "saturated"
    return False, None


def peaks(kappa_cmd, velocity, dt):
    """Peak commanded and actual actuator velocities and the peak acceleration, wheels and joints apart
    (PEAK_NAMES)."""
    accel = np.abs(np.diff(np.vstack([np.zeros((1, 10)), velocity]), axis=0)) / dt
    values = [float(np.max(np.abs(x[:, cols]))) for cols in GROUPS.values() for x in (kappa_cmd, velocity, accel)]
    return dict(zip(PEAK_NAMES, values))


def _finite_or_none(x):
    if isinstance(x, dict):
        return {k: _finite_or_none(v) for k, v in x.items()}
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


# A summary's figures besides the per-axis RMS and ITAE and the peaks (the C loop of rmc.host lays them out so)
FIGURES = ("final_pos_err_mm", "max_pos_err_mm_last_half", "final_orient_err_rad", "rms_pos_norm_mm",
           "rms_orient_norm_rad", "post_transient_pos_rms_mm", "post_transient_orient_rms_rad", "max_pos_err_mm",
           "max_orient_err_rad")
COUNTS = ("limited_steps", "unreachable_steps", "accel_limited_steps", "joint_limit_steps")


def assemble(rms_, itae_, figures, counts, finite, steps, duration, peak_values=None):
    """A summary from its parts (a non-finite figure becomes None); instability decided by `stability`."""
    unstable, reason = stability(finite, figures["max_pos_err_mm"], figures["max_orient_err_rad"],
                                 counts["limited_steps"], steps)
    out = {"rms": {a: float(v) for a, v in zip(AXES, rms_)}, "itae": {a: float(v) for a, v in zip(AXES, itae_)}}
    out.update({k: float(figures[k]) for k in FIGURES})
    out.update({k: int(counts[k]) for k in COUNTS})
    out.update({"duration_s": float(duration), "unstable": unstable, "unstable_reason": reason})
    if peak_values is not None:
        out.update({k: float(v) for k, v in zip(PEAK_NAMES, peak_values)})
    return _finite_or_none(out)


def summary(result):
    """The figures `rmc simulate --json` reports for a SimResult (a non-finite figure is None)."""
    e = pose_error(result.rho_d, result.rho)
    p, o = norms(e)
    half = result.t >= result.t[0] + (result.t[-1] - result.t[0]) / 2
    post = post_transient(result.t)
    figures = {"final_pos_err_mm": p[-1], "max_pos_err_mm_last_half": np.max(p[half]), "final_orient_err_rad": o[-1],
               "rms_pos_norm_mm": np.sqrt(np.mean(p ** 2)), "rms_orient_norm_rad": np.sqrt(np.mean(o ** 2)),
               "post_transient_pos_rms_mm": np.sqrt(np.mean(p[post] ** 2)),
               "post_transient_orient_rms_rad": np.sqrt(np.mean(o[post] ** 2)),
               "max_pos_err_mm": np.max(p), "max_orient_err_rad": np.max(o)}
    counts = {"limited_steps": np.sum(result.limited),
              "unreachable_steps": np.sum((result.ctrl_flags >= 0) & ((result.ctrl_flags & 1) != 0)),
              "accel_limited_steps": result.info.get("accel_limited_steps", 0),
              "joint_limit_steps": result.info.get("joint_limit_steps", 0)}
    finite = bool(np.all(np.isfinite(result.eta)) and np.all(np.isfinite(result.ctrl_kappa)))
    peak_values = None
    if result.kappa_actual is not None:
        peak_values = list(peaks(result.ctrl_kappa, result.kappa_actual, 1.0 / result.plant_rate).values())
    return assemble(rms(e) * RMS_SCALE, itae(result.t, e), figures, counts, finite, len(result.ctrl_t),
                    result.t[-1] - result.t[0], peak_values)


# The per-run figures of a Monte-Carlo batch: name -> how it is read from a summary.
RUN_METRICS = dict(
    [(f"{a}_rms_{u}", (lambda s, a=a: s["rms"][a])) for a, u in zip(AXES, RMS_UNITS)]
    + [("pos_rms_mm", lambda s: s["rms_pos_norm_mm"]), ("orient_rms_rad", lambda s: s["rms_orient_norm_rad"]),
       ("pos_rms_post_mm", lambda s: s["post_transient_pos_rms_mm"]),
       ("orient_rms_post_rad", lambda s: s["post_transient_orient_rms_rad"])]
    + [(f"{a}_itae_{u}", (lambda s, a=a: s["itae"][a])) for a, u in zip(AXES, ITAE_UNITS)]
    + [(k, (lambda s, k=k: s[k])) for k in ("final_pos_err_mm", "max_pos_err_mm_last_half")]
    + [(k, (lambda s, k=k: s[k])) for k in PEAK_NAMES])


def run_metrics(summary_):
    """The flat per-run figures (RUN_METRICS) of a summary."""
    return {name: get(summary_) for name, get in RUN_METRICS.items()}
