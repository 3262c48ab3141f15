"""Software in the loop: the generated C controller in the closed loop of host.sim, beside the Python reference.

Two figures (issue 4):
- max_abs_diff_xi: the C controller is fed exactly the reference loop's recorded inputs (host.sim.replay, so
  both see the same states); the largest |xi_C - xi_ref| over the run.
- pos_rms_diff_mm: the C controller closes its own loop on the same plant (same seed, so the same uncertainty
  and disturbance); the RMS over the plant samples of |p_C - p_ref| (end-effector position, mm).

Laws: "resolved" (exact feedforward) and "resolved_fd" (difference feedforward, its C generated for the
simulator's 200 Hz control rate).
"""
import numpy as np

from model import laws

from . import ccontroller, sim


LAWS = tuple(laws.RESOLVED_LAWS)
# the difference feedforward's C has the rate built in: it must be the rate the loop runs at
assert laws.DEFAULT_RATE == sim.DEFAULT_CONTROL_RATE


def c_controller(variant, trajectory, law="resolved"):
    """The C controller in the state the reference starts from (initial heading, default branch and k1)."""
    return ccontroller.resolved(variant, strict=False, k1=laws.DEFAULT_K1, psi_hold=sim.initial_heading(trajectory),
                                law=law)


def reference_run(trajectory, ideal=False, seed=0, duration=None, law="resolved"):
    if law not in LAWS:
        raise ValueError(f"unknown SIL law {law!r} (expected one of {', '.join(LAWS)})")
    return sim.simulate(sim.make_controller(law, trajectory=trajectory), trajectory, duration=duration,
                        ideal=ideal, seed=seed)


def compare(variant, trajectory, ref, ideal=False, seed=0, duration=None, law="resolved"):
    """The SIL figures of one variant against a reference run ref (from reference_run with the same settings
    and law)."""
    xi_c, _ = sim.replay(c_controller(variant, trajectory, law), ref)
    run = sim.simulate(c_controller(variant, trajectory, law), trajectory, duration=duration, ideal=ideal, seed=seed)
    dp = run.rho[:, :3] - ref.rho[:, :3]
    return {
        "law": law, "variant": variant, "trajectory": ref.trajectory, "ideal": bool(ideal),
        "max_abs_diff_xi": float(np.max(np.abs(xi_c - ref.ctrl_xi))),
        "pos_rms_diff_mm": float(np.sqrt(np.mean(np.sum(dp * dp, axis=1))) * 1e3),
        "steps": int(len(ref.ctrl_t)),
        "c_status_bits": int(np.bitwise_or.reduce(run.ctrl_flags)) if len(run.ctrl_flags) else 0,
    }


def run(variant, trajectory, ideal=False, seed=0, duration=None, law="resolved"):
    ref = reference_run(trajectory, ideal, seed, duration, law)
    return compare(variant, trajectory, ref, ideal, seed, duration, law)
