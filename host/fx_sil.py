"""Fixed-point controller in the closed loop beside the double reference (host.sim), and open loop on the
reference's recorded inputs. The figures of issue 5:

- max_joint_target_err_rad: largest |q_d fixed - q_d double| (joints q1..q6, wrapped) with both fed the reference
  loop's inputs (replay);
- max_abs_diff_xi: largest |xi fixed - xi double| on the same replay;
- pos_rms_diff_mm, orient_rms_diff_rad: RMS over the plant samples of the difference between the two closed loops'
  end-effector positions (norm, mm) and orientations (norm of the wrapped angle differences, rad);
- saturations: control steps of the fixed-point controller that reported RMC_STATUS_SATURATED (both loops).
law: "resolved" (exact feedforward) or "resolved_fd" (difference feedforward), each against its own double reference
(host.sim.make_controller(law)).
"""
import numpy as np

from model import laws
from model.ops import wrap_np

from . import sim
from .fx import STATUS, FxController

SATURATED = STATUS["RMC_STATUS_SATURATED"]


def controller_for(trajectory, instrument=False, law="resolved"):
    return FxController(k1=laws.DEFAULT_K1, psi_hold=sim.initial_heading(trajectory), instrument=instrument, law=law)


def run(trajectory, ideal=False, duration=None, seed=0, law="resolved"):
    ref = sim.simulate(sim.make_controller(law, trajectory=trajectory), trajectory, duration, ideal, seed)
    fxc = controller_for(trajectory, law=law)
    fx = sim.simulate(fxc, trajectory, duration, ideal, seed)
    closed_sat = int(np.sum((fx.ctrl_flags & SATURATED) != 0))
    replay = controller_for(trajectory, law=law)
    eta_d = np.empty_like(ref.ctrl_eta_d)
    xi = np.empty_like(ref.ctrl_xi)
    replay_sat = 0
    for m in range(len(ref.ctrl_t)):
        xi[m], _, eta_d[m], status = replay.step(ref.ctrl_eta[m], ref.ctrl_rho_d[m], ref.ctrl_rho_dot_d[m],
                                                 ref.ctrl_rho_ddot_d[m])
        replay_sat += bool(status & SATURATED)
    dq = np.abs(wrap_np(eta_d[:, 3:] - ref.ctrl_eta_d[:, 3:]))
    dpsi = np.abs(wrap_np(eta_d[:, 2] - ref.ctrl_eta_d[:, 2]))
    dpos = np.linalg.norm(fx.rho[:, 0:3] - ref.rho[:, 0:3], axis=1) * 1000.0
    dori = np.linalg.norm(wrap_np(fx.rho[:, 3:6] - ref.rho[:, 3:6]), axis=1)
    return {
        "variant": "fx", "law": law, "trajectory": ref.trajectory, "ideal": bool(ideal), "steps": int(len(ref.ctrl_t)),
        "max_joint_target_err_rad": float(dq.max()),
        "max_heading_target_err_rad": float(dpsi.max()),
        "max_base_target_err_m": float(np.abs(eta_d[:, :2] - ref.ctrl_eta_d[:, :2]).max()),
        "max_abs_diff_xi": float(np.abs(xi - ref.ctrl_xi).max()),
        "pos_rms_diff_mm": float(np.sqrt(np.mean(dpos ** 2))),
        "orient_rms_diff_rad": float(np.sqrt(np.mean(dori ** 2))),
        "saturations": closed_sat + replay_sat,
        "c_status_bits": int(np.bitwise_or.reduce(fx.ctrl_flags)),
    }
