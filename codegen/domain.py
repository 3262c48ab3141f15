"""The declared input domain of the fixed-point resolved step: the one place its ranges and formats come from.

Every input element gets an interval (SI units); the generated C clamps each input to it and reports
RMC_STATUS_OUT_OF_DOMAIN (and returns the safe command). The interface format of each field (fraction bits of
its int32 elements) is chosen so the whole interval fits. The defaults cover the paper's task: a mobile base in
a 100 m x 100 m hall at up to 3 m/s (v_max), the end effector between 0 and 1.5 m high, any orientation.

TASK_MARGINS describe where range analysis may rely on samples (see codegen/ranges.py and docs/fixed-point.md):
the IK's derivative terms are unbounded at the wrist and elbow singularities and the line-of-sight heading rate
is unbounded as the planar speed goes to zero, so sampled ranges are taken over in-domain inputs that keep
|sin q5|, |sin q3| >= SINGULAR_MARGIN and a heading rate <= HEADING_RATE_MAX (or a held heading). Outside those
margins the step still has no UB: a node that overflows saturates and sets RMC_STATUS_SATURATED. resolved_fd adds
its history (eta_d_prev, d_prev, ff_count) to the domain and history margins to the task margins (below).
"""
import math

WORLD = 50.0          # m: |x|, |y| of the vehicle and of the target
Z_RANGE = (-0.5, 1.5)  # m: target height
ANGLE = 8 * math.pi   # rad: measured and desired angles (unwrapped, four turns either way)
SPEED = 3.0           # m/s per axis (the base's v_max)
ANG_SPEED = math.pi   # rad/s per orientation axis
ACCEL = 10.0          # m/s^2 per axis
ANG_ACCEL = 20.0      # rad/s^2 per axis
STATE_ANGLE = 2 * math.pi  # rad: held heading and q6 seed (the step writes wrapped angles)
K1_RANGE = (0.1, 20.0)     # 1/s
# difference feedforward (law resolved_fd) history, stored by the step itself: eta_d of the last step (base
# position within WORLD + R_min, the heading and q6 possibly the held / seeded values within STATE_ANGLE, other
# joints wrapped) and the last wrapped difference (positions: any two stored eta_d, angles: wrapped to pi)
HISTORY_POS = WORLD + 1.0    # m: > WORLD + R_min (0.75), so rounding at the edge stays in the domain
HISTORY_ANGLE = 6.3          # rad: > STATE_ANGLE (2 pi) by 0.017, the held heading and q6 seed after rounding
DIFF_POS = 2 * HISTORY_POS   # m: the difference of any two stored positions
DIFF_ANGLE = 3.15            # rad: a wrapped angle, pi plus 0.008 for the rounding of the fixed-point wrap
FF_COUNT_RANGE = (0.0, 2.0)  # steps of history: 0, 1 or 2
# history margins (task margins of resolved_fd): where the step uses its history, each component of the wrapped
# eta_d - eta_d_prev (and with ff_count = 2 of d_prev) is at most one step of 20 m/s (base: 3 m/s plus R_min
# times 20 rad/s of heading rate) or 60 rad/s at the control rate laws.DEFAULT_RATE (200 Hz). A jump beyond
# (a discontinuous trajectory, a heading flip) can saturate the feedforward: RMC_STATUS_SATURATED.
HISTORY_STEP_POS = 0.1     # m per step
HISTORY_STEP_ANGLE = 0.3   # rad per step

SINGULAR_MARGIN = 0.05   # |sin q5|, |sin q3| kept by the sampled task domain (joint-rate gain <= 20)
HEADING_RATE_MAX = 20.0  # rad/s: line-of-sight heading rate kept by the sampled task domain wherever the planar
#                          speed is at least 0.99 x the hold threshold (fixed-point rounding may flip the hold test)


def _field(frac_bits, *intervals):
    return {"frac_bits": frac_bits, "intervals": tuple(intervals)}


HISTORY_LAWS = ("resolved_fd",)  # laws whose state holds the difference feedforward's history


def input_fields(law="resolved"):
    """name -> {frac_bits, intervals}, in the order of the law's Function inputs: the step's inputs (eta, rho_d,
    rho_dot_d, rho_ddot_d), the state scalars and, for resolved_fd, the history (eta_d_prev, d_prev, ff_count)."""
    if law not in ("resolved",) + HISTORY_LAWS:
        raise ValueError(f"no fixed-point domain for law {law!r}")
    pos = (-WORLD, WORLD)
    ang = (-ANGLE, ANGLE)
    fields = {
        "eta": _field(24, pos, pos, *[ang] * 7),
        "rho_d": _field(24, pos, pos, Z_RANGE, ang, ang, ang),
        "rho_dot_d": _field(27, *[(-SPEED, SPEED)] * 3, *[(-ANG_SPEED, ANG_SPEED)] * 3),
        "rho_ddot_d": _field(25, *[(-ACCEL, ACCEL)] * 3, *[(-ANG_ACCEL, ANG_ACCEL)] * 3),
        "psi_hold": _field(28, (-STATE_ANGLE, STATE_ANGLE)),
        "q6_seed": _field(28, (-STATE_ANGLE, STATE_ANGLE)),
        "branch": _field(0, *[(-1.0, 1.0)] * 3),
        "k1": _field(24, K1_RANGE),
    }
    if law in HISTORY_LAWS:
        hp, ha = (-HISTORY_POS, HISTORY_POS), (-HISTORY_ANGLE, HISTORY_ANGLE)
        dp, da = (-DIFF_POS, DIFF_POS), (-DIFF_ANGLE, DIFF_ANGLE)
        fields["eta_d_prev"] = _field(24, hp, hp, *[ha] * 7)
        fields["d_prev"] = _field(24, dp, dp, *[da] * 7)
        fields["ff_count"] = _field(0, FF_COUNT_RANGE)
    return fields


def check_formats():
    """Each interval must fit its field's format (a test calls this)."""
    for name, fld in {**input_fields(), **input_fields(HISTORY_LAWS[0])}.items():
        for lo, hi in fld["intervals"]:
            assert lo <= hi and max(abs(lo), abs(hi)) * 2 ** fld["frac_bits"] < 2 ** 31 - 1, name
