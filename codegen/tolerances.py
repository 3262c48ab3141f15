"""Every accuracy bound of the generated controllers, per variant, in one place: pytest, the generated example
main.c (which gets them printed in) and the firmware checks all read them from here.

A golden-vector element passes when |c - ref| <= atol + rtol * |ref| (angles compared modulo 2 pi); the status
word and integer state must match exactly.
- f64: the C evaluates the same SSA sequence with the same libm as CasADi, so it is expected to agree to the
  last bits; 1e-9 is the issue's SIL bound on xi, applied to every output.
- f32: float carries 24 bits (unit roundoff 6e-8). The step is about 800 operations deep with acos near its
  clamp and a feedforward by differentiation, so allow 11 bits of loss: rtol 2^-13 ~ 1.2e-4, and atol 1e-4
  (0.1 mm, 0.1 mrad, 0.1 mm/s) for elements near zero.
- fx: its interface formats (docs/fixed-point.md) give output LSBs of 2^-16 (xi), 2^-12 (kappa, wheel speeds up
  to 4e4 rad/s over the declared domain) and 2^-24 (eta_d); atol 1e-3 is four kappa LSBs, rtol 1e-6 covers the
  internal roundings on large values. Golden vectors outside the declared domain return OUT_OF_DOMAIN (safe)
  and are checked for that instead.
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerance:
    atol: float
    rtol: float

    def ok(self, got, want):
        return abs(got - want) <= self.atol + self.rtol * abs(want)


GOLDEN = {
    "f64": Tolerance(atol=1e-9, rtol=1e-9),
    "f32": Tolerance(atol=1e-4, rtol=2.0 ** -13),
    "fx": Tolerance(atol=1e-3, rtol=1e-6),
}

# fx of law resolved_fd (golden vectors): the same rule, four kappa LSBs, at its kappa format 2^-11 (one bit coarser:
# the history widens the feedback sum's range); tests/test_fixed.py checks the format still matches
GOLDEN_FX_LAW = {"resolved_fd": Tolerance(atol=2e-3, rtol=1e-6)}

# closed-loop (software-in-the-loop) bounds of issue 4
SIL_MAX_ABS_DIFF_XI = {"f64": 1e-9}
SIL_POS_RMS_DIFF_MM = {"f32": 0.05}

# closed-loop bounds of the fixed-point variant (issue 5), every trajectory, default disturbance and --ideal; the
# same for both fixed-point laws (resolved, resolved_fd)
SIL_FX = {"max_joint_target_err_rad": 1e-4, "pos_rms_diff_mm": 0.1, "orient_rms_diff_rad": 1e-3, "saturations": 0}
