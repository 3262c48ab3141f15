"""Every accuracy bound of the generated controllers, per variant, in one place: pytest, the generated example
program (which gets them printed in) and the firmware checks all read them from here.

A golden-vector element passes when |c - ref| <= atol + rtol * |ref| (angles compared modulo 2 pi); the status
word and integer state must match exactly.
- f64: the C evaluates the same SSA sequence with the same libm as CasADi, so it is expected to agree to the
  last bits; 1e-9 is the SIL bound on xi, applied to every output.
- f32: float carries 24 bits (unit roundoff 6e-8). The step is about 800 operations deep with acos near its
  clamp and a feedforward by differentiation, so allow 11 bits of loss: rtol 2^-13 ~ 1.2e-4, and atol 1e-4
  (0.1 mm, 0.1 mrad, 0.1 mm/s) for elements near zero.
- fx: per field, the error budget's predicted bound (codegen/budget.py: the step's own arithmetic plus what the
  inputs' quantization adds against a reference at real-valued inputs), at least four LSBs of the field's format;
  the command kappa is the allocation of xi (kappa = A xi), so its bound is ||A||_inf times xi's.
Every tolerance is per field (`golden(ctrl)`: field name -> Tolerance).
"""
from dataclasses import dataclass

import numpy as np

from rmc.model import kinematics

from . import fixed


@dataclass(frozen=True)
class Tolerance:
    atol: float
    rtol: float

    def ok(self, got, want):
        return abs(got - want) <= self.atol + self.rtol * abs(want)


FLOAT_GOLDEN = {
    "f64": Tolerance(atol=1e-9, rtol=1e-9),
    "f32": Tolerance(atol=1e-4, rtol=2.0 ** -13),
}
EXACT = Tolerance(atol=0.0, rtol=0.0)  # integer fields: branch signs, ff_count
FX_GOLDEN_LSBS = 4
FX_GOLDEN_RTOL = 1e-6


def golden(ctrl):
    """field name -> the golden-vector Tolerance of every output and state field of a generated controller."""
    law = ctrl.law
    exact = {fl.name: EXACT for fl in law.outputs + law.state if fl.kind in ("sign", "count")}
    reals = [fl for fl in law.outputs + law.state if fl.name not in exact]
    if not ctrl.variant.fixed:
        return {**{fl.name: FLOAT_GOLDEN[ctrl.variant.name] for fl in reals}, **exact}
    predicted = fixed.plan(law.name, ctrl.robot, ctrl.budgets).budget.field_bounds()
    cmd, scaled = law.limited[0], law.limited[1]
    gain = float(np.max(np.sum(np.abs(kinematics.allocation_matrix(ctrl.robot)), axis=1)))
    predicted[cmd] = gain * predicted[scaled]
    atol = {fl.name: max(FX_GOLDEN_LSBS * 2.0 ** -ctrl.formats[fl.name], predicted.get(fl.name, 0.0)) for fl in reals}
    return {**{name: Tolerance(atol=a, rtol=FX_GOLDEN_RTOL) for name, a in atol.items()}, **exact}


# closed-loop (software-in-the-loop) bounds
SIL_MAX_ABS_DIFF_XI = {"f64": 1e-9}
SIL_POS_RMS_DIFF_MM = {"f32": 0.05}

# closed-loop bounds of the fixed-point variant, every trajectory, default disturbance and --ideal; the same for
# both fixed-point laws (resolved, resolved_fd)
SIL_FX = {"max_joint_target_err_rad": 1e-4, "pos_rms_diff_mm": 0.1, "orient_rms_diff_rad": 1e-3, "saturations": 0}
