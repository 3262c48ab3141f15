"""Processor in the loop: the closed-loop simulator (rmc.sim) with the emulated ARM binary as the controller.

Every step's inputs and outputs, in the target's own numbers, are recorded. Given `host`, a factory that builds the
same generated controller for the host from its codegen.controller.Controller (rmc.host.ccontroller.CController
has the interface: set_raw_state, call_raw), the host build is then fed exactly those inputs from the same initial
state, and `bit_exact` says whether every output number and status word is the same, every step (fixed point and
f32 are expected to be: f32 calls no libm but sqrtf; f64 need not be: newlib's and glibc's libm differ). The
tracking errors are those `rmc simulate` prints.
"""
import numpy as np

from rmc.sim import loop, metrics

from . import build as fwbuild
from . import toolchain as tc
from .target import EmulatedController


class Recording:
    """Wraps the emulated controller; keeps each step's raw inputs and outputs."""

    def __init__(self, ctrl):
        self.ctrl, self.inputs, self.outputs = ctrl, [], []
        self.rate = ctrl.rate

    def step(self, eta, rho_d, rho_dot_d, rho_ddot_d=None):
        raw = tuple(self.ctrl.codec.encode_inputs(eta, rho_d, rho_dot_d, rho_ddot_d))
        outputs, status = self.ctrl.step_raw(*raw, price=False)
        self.inputs.append(raw)
        self.outputs.append((tuple(np.asarray(o).tolist() for o in outputs), int(status)))
        return (*self.ctrl.codec.decode_outputs(outputs), int(status))


def compare(host, recording):
    """(first step where the host build's raw outputs differ from the emulated ones or None, largest |xi
    difference| in SI)."""
    first, worst, codec = None, 0.0, recording.ctrl.codec
    for m, (raw_in, (out, status)) in enumerate(zip(recording.inputs, recording.outputs)):
        got, got_status = host.call_raw(*raw_in)
        got = tuple(np.asarray(o).tolist() for o in got)
        if (got, int(got_status)) != (out, status) and first is None:
            first = m
        worst = max(worst, float(np.max(np.abs(codec.decode("xi", got[0]) - codec.decode("xi", out[0])))))
    return first, worst


def run(cpu, trajectory, robot, law="resolved", variant="fixed", ideal=False, duration=None, host=None,
        progress=None, opt=tc.OPT):
    """A closed-loop run with the emulated controller (built at opt, default the toolchain's); the host build
    (factory `host`) checks bit-exactness."""
    image = fwbuild.build(cpu, variant, law, robot, opt)
    state = {"psi_hold": loop.initial_heading(trajectory)} if any(
        f.name == "psi_hold" for f in image.law.state) else {}
    ctrl = EmulatedController(cpu, variant, law, robot, image=image, **state)
    initial = {fl.name: ctrl.raw_state(fl.name) for fl in image.law.state}
    rec = Recording(ctrl)
    result = loop.simulate(robot, rec, trajectory, duration=duration, ideal=ideal, progress=progress)
    out = {"cpu": cpu, "opt": opt, "variant": image.variant.alias, "law": image.law.name, "robot": robot.name,
           "trajectory": getattr(trajectory, "name", "trajectory"), "ideal": bool(ideal), "steps": len(rec.outputs),
           "statuses": sorted({o[1] for o in rec.outputs})}
    if host is not None:
        reference = host(image.controller)
        for name, raw in initial.items():
            reference.set_raw_state(name, raw)
        first_diff, worst = compare(reference, rec)
        out.update({"bit_exact": first_diff is None, "first_difference_step": first_diff,
                    "max_abs_diff_xi_vs_host": worst})
    out.update(metrics.summary(result))
    return out
