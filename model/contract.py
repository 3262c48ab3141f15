"""The controller contract: each law described once, as data, and every consumer derived from it.

A Law names its CasADi Function (model/laws.py) and its Python reference controller, and describes the C step's
structs field by field: sizes, units, which elements are angles, the declared domain of every input and state
element, the state's initial values, which Function input reads which field and where each Function output goes
(the output struct, the status word or the next state), the safe command and the command limit. The generated
headers and sources of every variant (codegen/), the cffi declarations and wrappers (host/), the golden vectors,
the firmware's layout table and the emulator's offsets (firmware/) are all written from it. Adding a law is its
model function plus one entry of LAWS; tests/test_architecture.py walks LAWS and checks every consumer.

The declared domain is the same for every variant: an input or state element outside it gives
RMC_STATUS_OUT_OF_DOMAIN and the safe command (docs/c-api.md). It depends on the robot (its top speed, reach and
R_min) and on task constants stated here (a 100 m x 100 m hall, angles within four turns either way).
"""
from dataclasses import dataclass, field
import math

import numpy as np

from . import laws
from . import resolve as los

# ---- status word ------------------------------------------------------------------------------------------------
# (name, bit, meaning); the C macros are RMC_STATUS_<name>. Bits 0x01-0x04 are the resolution's own flags.
STATUS_BITS = (
    ("UNREACHABLE", 0x01, "arm target outside the workspace on the fixed branch: safe command, state kept"),
    ("HEADING_HELD", 0x02, "planar speed below 1e-3 m/s: heading held from the state"),
    ("WRIST_SINGULAR", 0x04, "|sin q5| below 1e-9: q6 from the seed"),
    ("NONFINITE_INPUT", 0x08, "NaN or inf in the input or state (f32, f64): safe command, state kept"),
    ("BAD_STATE", 0x10, "null pointer, branch sign not +-1, or gain not finite and positive: safe command, "
                        "state kept"),
    ("OUT_OF_DOMAIN", 0x20, "an input or state element outside the declared domain: safe command, state kept"),
    ("SATURATED", 0x40, "fx: some arithmetic saturated in this step (command as computed: treat as a fault)"),
    ("NONFINITE_RESULT", 0x80, "f32, f64: a result overflowed: safe command, state kept"),
    ("LIMITED", 0x100, "the command exceeded an actuator limit and was scaled down as a whole (direction kept)"),
)
STATUS = {name: bit for name, bit, _ in STATUS_BITS}
# a step returns the safe command when any of these is set
# the fixed-point variant's default error budget per output kind (codegen/budget.py): eta_d's base position (m),
# heading and joint targets (rad), and xi (m/s, rad/s)
ERROR_BUDGETS = {"base": 2e-5, "heading": 2e-5, "joint": 2e-5, "xi": 2e-4}

SAFE_BITS = (STATUS["UNREACHABLE"] | STATUS["NONFINITE_INPUT"] | STATUS["BAD_STATE"] | STATUS["OUT_OF_DOMAIN"]
             | STATUS["NONFINITE_RESULT"])
assert STATUS["UNREACHABLE"] == laws.FLAG_UNREACHABLE and STATUS["HEADING_HELD"] == laws.FLAG_HEADING_HELD
assert STATUS["WRIST_SINGULAR"] == laws.FLAG_WRIST_SINGULAR and STATUS["LIMITED"] == laws.FLAG_LIMITED
assert STATUS["NONFINITE_RESULT"] == laws.FLAG_NONFINITE_RESULT


def status_names(status):
    return [name for name, bit, _ in STATUS_BITS if status & bit]


# ---- declared domain: task constants -----------------------------------------------------------------------------
WORLD = 50.0               # m: |x|, |y| of the vehicle and of the target (a 100 m x 100 m hall)
ANGLE = 8 * math.pi        # rad: measured and desired angles, unwrapped (four turns either way)
ANG_SPEED = math.pi        # rad/s per orientation axis of the target
ACCEL = 10.0               # m/s^2 per axis of the target
ANG_ACCEL = 20.0           # rad/s^2 per orientation axis
STATE_ANGLE = 2 * math.pi  # rad: held heading and q6 seed (the step writes wrapped angles)
GAIN_RANGE = (0.1, 20.0)   # 1/s: k1, k2, k2_orient
DIFF_ANGLE = 3.15          # rad: a wrapped difference of eta_d (pi plus the fixed-point wrap's rounding)
HISTORY_ANGLE = 6.3        # rad: stored eta_d angles (within STATE_ANGLE, plus rounding)
HISTORY_ROUNDING = 0.25    # m: margin of the stored base position beyond WORLD + R_min


def _sym(x, n=1):
    return ((-x, x),) * n


def eta_domain(robot):
    return _sym(WORLD, 2) + _sym(ANGLE, 7)


def target_height(robot):
    """Heights the flange can reach: the shoulder height +- every link length (a sound superset)."""
    centre = robot.mount_z + robot.d[0]
    return (centre - robot.reach, centre + robot.reach)


def rho_domain(robot):
    return _sym(WORLD, 2) + (target_height(robot),) + _sym(ANGLE, 3)


def rho_dot_domain(robot):
    return _sym(robot.top_speed, 3) + _sym(ANG_SPEED, 3)


def rho_ddot_domain(robot):
    return _sym(ACCEL, 3) + _sym(ANG_ACCEL, 3)


def history_pos(robot):
    """m: the base target is within the world box plus R_min."""
    return WORLD + robot.r_min + HISTORY_ROUNDING


# ---- fields and laws ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Field:
    name: str
    size: int = 0              # 0: scalar
    kind: str = "real"         # real | sign (int8, each +1 or -1) | gain (finite and > 0) | count (small integer)
    units: tuple = ()          # per element (one entry for a scalar)
    comment: str = ""
    angles: tuple = ()         # element indices that are angles (compared on the circle)
    domain: object = None      # robot -> ((lo, hi) per element): the declared domain (inputs and state)

    @property
    def length(self):
        return self.size or 1

    def intervals(self, robot):
        iv = tuple(self.domain(robot))
        assert len(iv) == self.length, self.name
        assert all(lo <= hi for lo, hi in iv), f"{self.name}: an empty interval (the C clamps need lo <= hi)"
        return iv

    def unit_text(self):
        """'m x2, rad x7' style summary of the units ('' for dimensionless fields)."""
        if not any(self.units):
            return ""
        out, k = [], 0
        while k < len(self.units):
            j = k
            while j < len(self.units) and self.units[j] == self.units[k]:
                j += 1
            out.append(self.units[k] + (f" x{j - k}" if j - k > 1 else ""))
            k = j
        return ", ".join(out)


@dataclass(frozen=True)
class Law:
    name: str
    title: str
    function: object           # robot -> CasADi SX Function of one step
    reference: object          # (robot, **state) -> the Python reference controller (model/laws.py)
    inputs: tuple
    state: tuple
    outputs: tuple
    bind_in: dict              # Function input name -> field name (of inputs or state)
    bind_out: dict             # Function output name -> ("out", field) | ("status",) | ("next", state field)
    defaults: dict             # state field -> initial value (a tuple for an array)
    safe: dict                 # output field -> 0.0, or the name of the input field the safe command copies
    limited: tuple = ("kappa", "xi")  # the field checked against the actuator limits, then those scaled with it
    reset_on_safe: dict = field(default_factory=dict)  # state field -> value set on every safe command
    variants: tuple = ("f64", "f32")
    rate: float = None         # Hz: the control rate the step is generated for (None: any rate)

    def field(self, name):
        return next(f for f in self.inputs + self.state + self.outputs if f.name == name)

    def where(self, name):
        """'in', 'state' or 'out': the struct holding field `name`."""
        for kind, fields in (("in", self.inputs), ("state", self.state), ("out", self.outputs)):
            if any(f.name == name for f in fields):
                return kind
        raise KeyError(f"law {self.name} has no field {name!r}")

    def next_state(self):
        """State fields a successful step writes back, in state order."""
        written = {t[1] for t in self.bind_out.values() if t[0] == "next"}
        return tuple(f for f in self.state if f.name in written)

    def domain(self, robot):
        """field name -> intervals, for every input and state field."""
        return {f.name: f.intervals(robot) for f in self.inputs + self.state}

    def gains(self):
        return tuple(f for f in self.state if f.kind == "gain")


M2, RAD = ("m", "m"), ("rad",)
ETA = Field("eta", 9, units=M2 + RAD * 7, comment="measured configuration x, y, psi, q1..q6",
            angles=tuple(range(2, 9)), domain=eta_domain)
RHO_D = Field("rho_d", 6, units=M2 + ("m",) + RAD * 3, comment="desired pose x, y, z, alpha, beta, gamma",
              angles=(3, 4, 5), domain=rho_domain)
RHO_DOT_D = Field("rho_dot_d", 6, units=("m/s",) * 3 + ("rad/s",) * 3, comment="its first time derivative",
                  domain=rho_dot_domain)
RHO_DDOT_D = Field("rho_ddot_d", 6, units=("m/s^2",) * 3 + ("rad/s^2",) * 3,
                   comment="its second time derivative", domain=rho_ddot_domain)
XI = Field("xi", 9, units=("m/s", "m/s") + ("rad/s",) * 7, comment="body-frame command u, v, r, q1dot..q6dot")
KAPPA = Field("kappa", 10, units=("rad/s",) * 10, comment="wheel speeds FL, FR, RL, RR, then joint rates")
ETA_D = Field("eta_d", 9, units=ETA.units, comment="resolved desired configuration (telemetry, checks)",
              angles=tuple(range(2, 9)))


def _gain(name, symbol):
    return Field(name, kind="gain", units=("1/s",), comment=f"gain {symbol}", domain=lambda r: (GAIN_RANGE,))


RESOLVED_STATE = (
    Field("psi_hold", units=RAD, comment="heading held when the planar speed is near zero", angles=(0,),
          domain=lambda r: _sym(STATE_ANGLE)),
    Field("q6_seed", units=RAD, comment="q6 used at the wrist singularity", angles=(0,),
          domain=lambda r: _sym(STATE_ANGLE)),
    Field("branch", 3, kind="sign", units=("",) * 3, comment="IK branch signs: shoulder, wrist, elbow, each +1 or -1",
          domain=lambda r: _sym(1.0, 3)),
    _gain("k1", "Lambda = k1 I9"),
)
HISTORY_STATE = (
    Field("eta_d_prev", 9, units=ETA.units, comment="eta_d of the last step (difference feedforward)",
          angles=tuple(range(2, 9)), domain=lambda r: _sym(history_pos(r), 2) + _sym(HISTORY_ANGLE, 7)),
    Field("d_prev", 9, units=ETA.units, comment="the last step's wrapped difference of eta_d",
          angles=tuple(range(2, 9)),
          domain=lambda r: _sym(2 * history_pos(r), 2) + _sym(DIFF_ANGLE, 7)),
    Field("ff_count", kind="count", units=("",), comment="steps of history held: 0, 1 or 2 (0 after init or a "
          "safe command)", domain=lambda r: ((0.0, 2.0),)),
)
RESOLVED_BIND_IN = {"eta": "eta", "rho_d": "rho_d", "rho_dot_d": "rho_dot_d", "rho_ddot_d": "rho_ddot_d",
                    "psi_hold": "psi_hold", "q6_seed": "q6_seed", "branch": "branch", "k1": "k1"}
RESOLVED_BIND_OUT = {"xi": ("out", "xi"), "kappa": ("out", "kappa"), "eta_d": ("out", "eta_d"), "flags": ("status",),
                     "psi_next": ("next", "psi_hold"), "q6_next": ("next", "q6_seed")}
RESOLVED_DEFAULTS = {"psi_hold": 0.0, "q6_seed": 0.0, "branch": tuple(los.DEFAULT_BRANCH), "k1": laws.DEFAULT_K1}
RESOLVED_SAFE = {"xi": 0.0, "kappa": 0.0, "eta_d": "eta"}


def _resolved_reference(feedforward, rate):
    def make(robot, **state):
        return laws.ResolvedController(robot, feedforward=feedforward, rate=rate, **state)
    return make


RESOLVED = Law(
    name="resolved", title="resolved-motion step (eq. 6), feedforward by differentiation",
    function=lambda robot: laws.resolved_step_function(robot),
    reference=_resolved_reference("exact", laws.DEFAULT_RATE),
    inputs=(ETA, RHO_D, RHO_DOT_D, RHO_DDOT_D), state=RESOLVED_STATE, outputs=(XI, KAPPA, ETA_D),
    bind_in=RESOLVED_BIND_IN, bind_out=RESOLVED_BIND_OUT, defaults=RESOLVED_DEFAULTS, safe=RESOLVED_SAFE,
    variants=("f64", "f32", "fx"))

RESOLVED_FD = Law(
    name="resolved_fd",
    title=f"resolved-motion step (eq. 6), feedforward from the last two steps at {laws.DEFAULT_RATE:g} Hz",
    function=lambda robot: laws.resolved_step_function(robot, feedforward="difference", rate=laws.DEFAULT_RATE),
    reference=_resolved_reference("difference", laws.DEFAULT_RATE),
    inputs=RESOLVED.inputs, state=RESOLVED_STATE + HISTORY_STATE, outputs=RESOLVED.outputs,
    bind_in={**RESOLVED_BIND_IN, "eta_d_prev": "eta_d_prev", "d_prev": "d_prev", "ff_count": "ff_count"},
    bind_out={**RESOLVED_BIND_OUT, "eta_d_next": ("next", "eta_d_prev"), "d_next": ("next", "d_prev"),
              "ff_count_next": ("next", "ff_count")},
    defaults={**RESOLVED_DEFAULTS, "eta_d_prev": (0.0,) * 9, "d_prev": (0.0,) * 9, "ff_count": 0.0},
    safe=RESOLVED_SAFE, reset_on_safe={"ff_count": 0.0}, variants=("f64", "f32", "fx"), rate=laws.DEFAULT_RATE)


def _pinv_reference(damped):
    def make(robot, **state):
        return laws.PinvController(robot, damped=damped, **state)
    return make


def _pinv_law(name, title, damped, variants):
    return Law(
        name=name, title=title, function=lambda robot: laws.pinv_step_function(robot, damped=damped),
        reference=_pinv_reference(damped), inputs=(ETA, RHO_D, RHO_DOT_D),
        state=(_gain("k2", "K = diag(k2 I3, k2_orient I3): position"), _gain("k2_orient", "of the orientation")),
        outputs=(XI, KAPPA),
        bind_in={"eta": "eta", "rho_d": "rho_d", "rho_dot_d": "rho_dot_d", "k2": "k2", "k2_orient": "k2_orient"},
        bind_out={"xi": ("out", "xi"), "kappa": ("out", "kappa")},  # rho_err and w stay in the graph
        defaults={"k2": laws.DEFAULT_K2, "k2_orient": laws.DEFAULT_K2}, safe={"xi": 0.0, "kappa": 0.0},
        variants=variants)


PINV = _pinv_law("pinv", "conventional step (eq. 5), pseudo-inverse of J", False, ("f64", "f32"))
DLS = _pinv_law("dls", "conventional step (eq. 5), damped least squares", True, ())

LAWS = {law.name: law for law in (RESOLVED, RESOLVED_FD, PINV, DLS)}
C_LAWS = tuple(name for name, law in LAWS.items() if law.variants)


def law(name):
    try:
        return LAWS[name]
    except KeyError:
        raise ValueError(f"unknown law {name!r} (laws: {', '.join(LAWS)})") from None


def check(law, robot, values):
    """The status bits a step sets before it computes (what every variant checks): NONFINITE_INPUT for a non-finite
    element, BAD_STATE for a sign not +-1 or a gain not finite and positive, OUT_OF_DOMAIN for a finite element
    outside the declared domain. values: field name -> number or sequence, for every input and state field."""
    status = 0
    for fl in law.inputs + law.state:
        x = np.atleast_1d(np.asarray(values[fl.name], dtype=float))
        if fl.kind == "sign":
            status |= STATUS["BAD_STATE"] if not np.all(np.abs(x) == 1) else 0
            continue
        if not np.all(np.isfinite(x)):
            status |= STATUS["BAD_STATE"] if fl.kind == "gain" else STATUS["NONFINITE_INPUT"]
            continue
        if fl.kind == "gain" and not np.all(x > 0):
            status |= STATUS["BAD_STATE"]
        iv = np.array(fl.intervals(robot))
        if not np.all((x >= iv[:, 0]) & (x <= iv[:, 1])):
            status |= STATUS["OUT_OF_DOMAIN"]
    return status


def safe_command(law, values):
    """The safe command's outputs (None for an output the law does not have: pinv's eta_d)."""
    out = {}
    for fl in law.outputs:
        src = law.safe[fl.name]
        if isinstance(src, str):
            x = np.asarray(values[src], dtype=float)
            out[fl.name] = np.where(np.isfinite(x), x, 0.0)
        else:
            out[fl.name] = np.zeros(fl.length)
    return out


class Reference:
    """A law's Python reference controller inside the contract's checks: the oracle every generated variant is
    compared with. Inputs or state refused by `check` give the safe command and the status, reset the law's
    reset_on_safe fields and keep the rest; otherwise the model controller steps. Its state fields are readable and
    writable as attributes (psi_hold, k1, ...)."""

    def __init__(self, law, robot, inner):
        self.__dict__.update(law=law, robot=robot, inner=inner, rate=getattr(inner, "rate", None))

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def __setattr__(self, name, value):
        setattr(self.inner, name, value)

    def state(self):
        return {fl.name: getattr(self.inner, fl.name) for fl in self.law.state}

    def step(self, eta, rho_d, rho_dot_d, rho_ddot_d=None):
        given = dict(zip((f.name for f in self.law.inputs), (eta, rho_d, rho_dot_d, rho_ddot_d)))
        status = check(self.law, self.robot, {**given, **self.state()})
        if status:
            for name, value in self.law.reset_on_safe.items():
                setattr(self.inner, name, value)
            safe = safe_command(self.law, given)
            return safe["xi"], safe["kappa"], safe.get("eta_d"), status
        return self.inner.step(eta, rho_d, rho_dot_d, rho_ddot_d)


def reference(name, robot, gain=None, **state):
    """The Python reference controller of a law (contract-checked); `gain`, when given, sets every gain of the law
    (k1; or k2 and k2_orient), a gain given by name in `state` then its own."""
    spec = law(name)
    if gain is not None:
        state = {**{g.name: gain for g in spec.gains()}, **state}
    return Reference(spec, robot, spec.reference(robot, **state))
