"""Processor in the loop: the closed-loop simulator (host/sim.py) with the emulated ARM binary as the controller.

Every step's inputs and outputs, in the target's own numbers, are recorded; afterwards the host build of the
same variant is fed exactly those inputs, and `bit_exact` says whether every output integer (fixed point) or
every output bit (float) is the same, every step. The tracking errors are those `rmc simulate` prints.
"""
import numpy as np

from . import build as fwbuild
from .measure import codec_for
from .target import EmulatedController


class Unavailable(RuntimeError):
    """A part PIL needs (the simulator, the host build of the variant) is not on this branch yet."""


def _need(module):
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise Unavailable(f"processor in the loop needs {module} ({e})") from None


class Recording:
    """Wraps the emulated controller; keeps each step's raw inputs and outputs."""

    def __init__(self, ctrl):
        self.ctrl, self.inputs, self.outputs = ctrl, [], []

    def step(self, eta, rho_d, rho_dot_d, rho_ddot_d):
        c = self.ctrl.codec
        raw_in = (c.encode("eta", eta), c.encode("rho_d", rho_d), c.encode("rho_dot_d", rho_dot_d),
                  c.encode("rho_ddot_d", rho_ddot_d))
        xi, kappa, eta_d, status = self.ctrl.step_raw(*raw_in, price=False)
        self.inputs.append(raw_in)
        self.outputs.append((list(xi), list(kappa), list(eta_d), int(status)))
        return c.decode("xi", xi), c.decode("kappa", kappa), c.decode("eta_d", eta_d), int(status)


SUFFIX = {"double": "f64", "float": "f32", "fixed": "fx"}


class HostRaw:
    """The host (cffi) build of the same generated controller, stepping in the target's own numbers."""

    def __init__(self, variant, psi_hold_raw, law="resolved"):
        self.fixed = variant == "fixed"
        if self.fixed:
            self.c = _need("host.fx").FxController(law=law)
            self.c.state.psi_hold = int(psi_hold_raw)
        else:
            self.c = _need("host.ccontroller").resolved(SUFFIX[variant], strict=False, psi_hold=psi_hold_raw,
                                                        law=law)

    def step_raw(self, *raw_in):
        if not self.fixed:
            (xi, kappa, eta_d), status = self.c.call(*raw_in)
            return xi.tolist(), kappa.tolist(), eta_d.tolist(), int(status)
        c = self.c
        for name, values in zip(("eta", "rho_d", "rho_dot_d", "rho_ddot_d"), raw_in):
            getattr(c.inp, name)[0:len(values)] = [int(v) for v in values]
        status = int(c._step(c.inp, c.state, c.out))
        return (list(c.out.xi[0:9]), list(c.out.kappa[0:10]), list(c.out.eta_d[0:9]), status)


def compare(host, recording):
    """(first step where the host build's raw outputs differ from the emulated ones or None, largest |xi
    difference| in reals). Float variants are not expected to be bit-exact: newlib's and glibc's libm differ."""
    first, worst, codec = None, 0.0, recording.ctrl.codec
    for m, (raw_in, out) in enumerate(zip(recording.inputs, recording.outputs)):
        got = tuple(host.step_raw(*raw_in))
        if got != tuple(out) and first is None:
            first = m
        worst = max(worst, float(np.max(np.abs(codec.decode("xi", got[0]) - codec.decode("xi", out[0])))))
    return first, worst


def run(cpu, trajectory, variant="fixed", ideal=False, duration=None, law="resolved"):
    sim = _need("host.sim")
    metrics = _need("host.metrics")
    trajectories = _need("model.trajectories")
    traj = trajectories.get(trajectory)
    psi0 = sim.initial_heading(traj)
    laws = _need("model.laws")
    if law not in laws.RESOLVED_LAWS:
        raise ValueError(f"processor in the loop runs the resolved laws ({', '.join(laws.RESOLVED_LAWS)}), "
                         f"not {law!r}")
    image = fwbuild.build(cpu, variant, law)
    ctrl = EmulatedController(cpu, variant, law, codec=codec_for(image), image=image, psi_hold=psi0)
    rec = Recording(ctrl)
    result = sim.simulate(rec, traj, duration=duration, ideal=ideal)
    psi_raw = ctrl.codec.encode("psi_hold", [psi0])[0]
    first_diff, worst = compare(HostRaw(variant, psi_raw, law), rec)
    out = {"cpu": cpu, "variant": variant, "law": law, "trajectory": getattr(traj, "name", trajectory), "ideal": bool(ideal),
           "steps": len(rec.outputs), "bit_exact": first_diff is None, "first_difference_step": first_diff,
           "max_abs_diff_xi_vs_host": worst,
           "statuses": sorted({o[3] for o in rec.outputs})}
    out.update(metrics.summary(result))
    return out
