"""What each generated controller looks like from C (docs/c-api.md), as data: the header, the host's cffi
declarations and the example main are all written from these descriptions, so they cannot disagree.

A law names its CasADi Function and binds each Function input and output to a field of the C structs:
inputs come from `in` (the input struct) or `s` (the state); outputs go to `out`, to the status word (`flags`)
or to the next state (`next`, written back only when the step succeeds).
"""
from dataclasses import dataclass

from model import laws, resolve as los

# status word bits (docs/c-api.md); the resolved graph's own flags use the same values for bits 0x01-0x04
STATUS_BITS = (
    ("UNREACHABLE", 0x01, "arm target outside the workspace on the fixed branch: safe command, state kept"),
    ("HEADING_HELD", 0x02, "planar speed below 1e-3 m/s, heading held"),
    ("WRIST_SINGULAR", 0x04, "|sin q5| below 1e-9, q6 from the seed"),
    ("NONFINITE_INPUT", 0x08, "NaN or inf in the input or state: safe command, state kept"),
    ("BAD_STATE", 0x10, "null pointer, branch sign not +-1, or gain not finite and positive: safe, state kept"),
    ("OUT_OF_DOMAIN", 0x20, "fx: an input outside the declared domain (clamped): safe, state kept"),
    ("SATURATED", 0x40, "fx: some arithmetic saturated in this step"),
    ("NONFINITE_RESULT", 0x80, "f32/f64: a result overflowed (input too large to compute with): safe, state kept"),
)
STATUS = {name: bit for name, bit, _ in STATUS_BITS}
assert STATUS["UNREACHABLE"] == laws.FLAG_UNREACHABLE and STATUS["HEADING_HELD"] == laws.FLAG_HEADING_HELD
assert STATUS["WRIST_SINGULAR"] == laws.FLAG_WRIST_SINGULAR
assert STATUS["NONFINITE_RESULT"] == laws.FLAG_NONFINITE_RESULT
SAFE_BITS = STATUS["UNREACHABLE"] | STATUS["NONFINITE_INPUT"] | STATUS["BAD_STATE"] | STATUS["NONFINITE_RESULT"]


@dataclass(frozen=True)
class Field:
    name: str
    size: int = 0           # 0: scalar
    ctype: str = "real"     # "real" (the variant's number type) or a <stdint.h> type
    comment: str = ""
    angles: tuple = ()      # element indices holding angles (compared modulo 2 pi)


@dataclass(frozen=True)
class Gain:
    field: str              # state field that must be finite and positive
    default: float


@dataclass(frozen=True)
class Law:
    name: str
    function: object        # () -> casadi SX Function
    inputs: tuple           # Fields of the input struct
    state: tuple            # Fields of the state struct
    outputs: tuple          # Fields of the output struct
    bind_in: dict           # Function input name -> ("in" | "s", field)
    bind_out: dict          # Function output name -> ("out", field) | ("flags",) | ("next", state field)
    signs: tuple = ()       # int8 state fields whose elements must be +1 or -1
    sign_defaults: dict = None
    gains: tuple = ()
    defaults: dict = None   # other state fields' initial values
    reset_on_safe: dict = None  # state fields set to a value whenever the step returns the safe command

    def ctrl(self, variant):
        return f"{self.name}_{variant}"


RESOLVED = Law(
    name="resolved",
    function=laws.resolved_step_function,
    inputs=(Field("eta", 9, comment="measured configuration x, y, psi, q1..q6"),
            Field("rho_d", 6, comment="desired pose x, y, z, alpha, beta, gamma"),
            Field("rho_dot_d", 6, comment="its first time derivative"),
            Field("rho_ddot_d", 6, comment="its second time derivative")),
    state=(Field("psi_hold", comment="heading held when the planar speed is near zero", angles=(0,)),
           Field("q6_seed", comment="q6 used at the wrist singularity", angles=(0,)),
           Field("branch", 3, "int8_t", "IK branch signs: shoulder, wrist, elbow, each +1 or -1"),
           Field("k1", comment="gain Lambda = k1 I9 (1/s)")),
    outputs=(Field("xi", 9, comment="body-frame command u, v, r, q1dot..q6dot"),
             Field("kappa", 10, comment="wheel speeds FL, FR, RL, RR (rad/s), then joint rates"),
             Field("eta_d", 9, comment="resolved desired configuration (telemetry, checks)",
                   angles=tuple(range(2, 9)))),
    bind_in={"eta": ("in", "eta"), "rho_d": ("in", "rho_d"), "rho_dot_d": ("in", "rho_dot_d"),
             "rho_ddot_d": ("in", "rho_ddot_d"), "psi_hold": ("s", "psi_hold"), "q6_seed": ("s", "q6_seed"),
             "branch": ("s", "branch"), "k1": ("s", "k1")},
    bind_out={"xi": ("out", "xi"), "kappa": ("out", "kappa"), "eta_d": ("out", "eta_d"), "flags": ("flags",),
              "psi_next": ("next", "psi_hold"), "q6_next": ("next", "q6_seed")},
    signs=("branch",),
    sign_defaults={"branch": tuple(los.DEFAULT_BRANCH)},
    gains=(Gain("k1", laws.DEFAULT_K1),),
    defaults={"psi_hold": 0.0, "q6_seed": 0.0},
)

RESOLVED_FD = Law(
    name="resolved_fd",
    function=lambda: laws.resolved_step_function(feedforward="difference", rate=laws.DEFAULT_RATE),
    inputs=RESOLVED.inputs,
    state=RESOLVED.state + (
        Field("eta_d_prev", 9, comment="eta_d of the last step (difference feedforward)", angles=tuple(range(2, 9))),
        Field("d_prev", 9, comment="the last step's wrapped difference of eta_d"),
        Field("ff_count", comment="steps of history held: 0, 1 or 2 (0 after init or a safe command)")),
    outputs=RESOLVED.outputs,
    bind_in={**RESOLVED.bind_in, "eta_d_prev": ("s", "eta_d_prev"), "d_prev": ("s", "d_prev"),
             "ff_count": ("s", "ff_count")},
    bind_out={**RESOLVED.bind_out, "eta_d_next": ("next", "eta_d_prev"), "d_next": ("next", "d_prev"),
              "ff_count_next": ("next", "ff_count")},
    signs=RESOLVED.signs,
    sign_defaults=RESOLVED.sign_defaults,
    gains=RESOLVED.gains,
    defaults={**RESOLVED.defaults, "eta_d_prev": 0.0, "d_prev": 0.0, "ff_count": 0.0},
    reset_on_safe={"ff_count": 0.0},
)

PINV = Law(
    name="pinv",
    function=lambda: laws.pinv_step_function(damped=False),
    inputs=(Field("eta", 9, comment="measured configuration x, y, psi, q1..q6"),
            Field("rho_d", 6, comment="desired pose x, y, z, alpha, beta, gamma"),
            Field("rho_dot_d", 6, comment="its first time derivative")),
    state=(Field("k2", comment="gain K = k2 I6 (1/s)"),),
    outputs=(Field("xi", 9, comment="body-frame command u, v, r, q1dot..q6dot"),
             Field("kappa", 10, comment="wheel speeds FL, FR, RL, RR (rad/s), then joint rates")),
    bind_in={"eta": ("in", "eta"), "rho_d": ("in", "rho_d"), "rho_dot_d": ("in", "rho_dot_d"), "k2": ("s", "k2")},
    bind_out={"xi": ("out", "xi"), "kappa": ("out", "kappa")},  # rho_err and w are not part of the C contract
    gains=(Gain("k2", laws.DEFAULT_K2),),
    defaults={},
)

LAWS = {"resolved": RESOLVED, "resolved_fd": RESOLVED_FD, "pinv": PINV}

# variant -> (law names it exists for); fx is generated elsewhere (fixed-point generator)
VARIANT_ALIASES = {"double": "f64", "float": "f32", "fixed": "fx"}


def canonical_variant(name):
    return VARIANT_ALIASES.get(name, name)
