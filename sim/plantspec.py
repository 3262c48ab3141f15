"""The plant description: every parameter of the simulated robot's actuators, sensing and randomness, as one value.

A plant is a TOML file (sim/plants/ holds the named profiles; `--plant NAME|FILE`). Every key is optional and
defaults to the kinematic profile's value (the kinematic plant: velocities follow the command at once, no latency, exact
sensing). A file with an unknown key, a value of the wrong type or size, a non-finite or negative value, or a
latency that is not a whole number of plant steps is refused with PlantError naming the key.

Units are SI. Latencies may be given in seconds (`measurement = 0.02`) or in control periods
(`measurement_periods = 4`, converted with the file's control rate). The wheels' acceleration limit is given at
the rim (m/s^2) and becomes rad/s^2 through the robot's wheel radius, so one file serves every robot.
"""
from dataclasses import dataclass, fields, replace
import math
import pathlib

from rmc import files

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

PROFILE_DIR = pathlib.Path(__file__).resolve().parent / "plants"
DEFAULT_PROFILE = "kinematic"
PLANT_RATE = 1000.0  # Hz: the plant's integration rate; latencies are whole numbers of its steps
VELOCITY_LIMITS = ("scale", "clip")
INF = math.inf


class PlantError(ValueError):
    """A plant description that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class PlantSpec:
    """Every parameter of the plant (sim/plant.py). Frozen and hashable; the defaults are the kinematic plant."""
    name: str = DEFAULT_PROFILE
    control_rate: float = 200.0                   # Hz
    velocity_limit: str = "scale"                 # "scale": all ten by one factor; "clip": each on its own
    wheel_accel: float = INF                      # m/s^2 at the wheel rim
    joint_accel: tuple = (INF,) * 6               # rad/s^2
    wheel_lag: float = 0.0                        # s: first-order velocity-loop time constant of the wheels
    joint_lag: float = 0.0                        # s: of the joints
    joint_min: tuple = (-INF,) * 6                # rad: joint position limits
    joint_max: tuple = (INF,) * 6
    measurement_latency: float = 0.0              # s: the controller sees the pose of this long ago
    actuation_latency: float = 0.0                # s: a command reaches the actuators this much later
    position_noise: float = 0.0                   # m: std of the base x, y the controller sees
    heading_noise: float = 0.0                    # rad: std of the heading
    joint_noise: float = 0.0                      # rad: std of each joint angle
    odometry: bool = False                        # base pose from the wheel speeds (nominal radius) instead
    wheel_radius_error: float = 0.02              # relative, uniform +-
    roller_slip: float = 0.03                     # relative, uniform 0..
    joint_gain_error: float = 0.01                # relative, uniform +-
    disturbance_bound: tuple = (0.02, 0.02, 0.02) + (0.01,) * 6  # m/s, m/s, rad/s, rad/s x 6
    disturbance_freq: tuple = (0.02, 0.1)         # Hz

    @property
    def dynamic(self):
        """Do the actuators have a state of their own (lag or acceleration limit)? Then they start at rest."""
        return (self.wheel_lag > 0 or self.joint_lag > 0 or math.isfinite(self.wheel_accel)
                or any(math.isfinite(a) for a in self.joint_accel))

    @property
    def kinematic(self):
        """The kinematic plant: no actuator state, no latency, exact sensing, common scaling, no joint limits."""
        return (not self.dynamic and self.velocity_limit == "scale" and self.measurement_latency == 0
                and self.actuation_latency == 0 and not self.noisy and not self.odometry and not self.joint_limited)

    @property
    def noisy(self):
        return self.position_noise > 0 or self.heading_noise > 0 or self.joint_noise > 0

    @property
    def joint_limited(self):
        return any(math.isfinite(v) for v in self.joint_min + self.joint_max)

    def noise_sigma(self):
        """Standard deviations of the nine measured components."""
        return (self.position_noise,) * 2 + (self.heading_noise,) + (self.joint_noise,) * 6

    def accel_limits(self, robot):
        """|d kappa / dt| limits (rad/s^2): four wheels, six joints."""
        return (self.wheel_accel / robot.wheel_radius,) * 4 + tuple(self.joint_accel)

    def lags(self):
        return (self.wheel_lag,) * 4 + (self.joint_lag,) * 6

    def latency_steps(self, plant_rate=PLANT_RATE):
        """(measurement, actuation) latency in plant steps."""
        return tuple(_steps(v, plant_rate, key) for v, key in ((self.measurement_latency, "measurement"),
                                                                (self.actuation_latency, "actuation")))

    def with_rate(self, control_rate):
        return replace(self, control_rate=float(control_rate))

    def parameters(self):
        """The numbers as a plain dict for JSON output: no limit (an infinite one) is None."""
        def plain(v):
            if isinstance(v, tuple):
                return [plain(x) for x in v]
            return None if isinstance(v, float) and math.isinf(v) else v
        return {f.name: plain(getattr(self, f.name)) for f in fields(self)}


def _steps(seconds, plant_rate, key):
    n = seconds * plant_rate
    if abs(n - round(n)) > 1e-6:
        raise PlantError(f"[latency] {key} = {seconds!r} s is not a whole number of {1e3 / plant_rate:g} ms plant "
                         "steps")
    return int(round(n))


# ---- reading and checking ---------------------------------------------------------------------------------------
# (section, key) -> (field, kind); kind: number, rate, six, one_or_six, nine, pair, bool, limit_mode
SCHEMA = {
    ("", "name"): ("name", "name"),
    ("", "control_rate"): ("control_rate", "rate"),
    ("actuators", "velocity_limit"): ("velocity_limit", "limit_mode"),
    ("actuators", "wheel_accel"): ("wheel_accel", "positive"),
    ("actuators", "joint_accel"): ("joint_accel", "positive_one_or_six"),
    ("actuators", "wheel_lag"): ("wheel_lag", "number"),
    ("actuators", "joint_lag"): ("joint_lag", "number"),
    ("actuators", "joint_min"): ("joint_min", "signed_one_or_six"),
    ("actuators", "joint_max"): ("joint_max", "signed_one_or_six"),
    ("latency", "measurement"): ("measurement_latency", "number"),
    ("latency", "actuation"): ("actuation_latency", "number"),
    ("latency", "measurement_periods"): ("measurement_latency", "periods"),
    ("latency", "actuation_periods"): ("actuation_latency", "periods"),
    ("sensing", "position_noise"): ("position_noise", "number"),
    ("sensing", "heading_noise"): ("heading_noise", "number"),
    ("sensing", "joint_noise"): ("joint_noise", "number"),
    ("sensing", "odometry"): ("odometry", "bool"),
    ("uncertainty", "wheel_radius"): ("wheel_radius_error", "fraction"),
    ("uncertainty", "roller_slip"): ("roller_slip", "fraction"),
    ("uncertainty", "joint_gain"): ("joint_gain_error", "fraction"),
    ("disturbance", "bound"): ("disturbance_bound", "nine"),
    ("disturbance", "frequency"): ("disturbance_freq", "pair"),
}
SECTIONS = sorted({s for s, _ in SCHEMA if s})


def _name(section, key):
    return f"[{section}] {key}" if section else key


def _number(where, key, v, signed=False, allow_inf=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise PlantError(f"{where}: {key}: expected a number, got {v!r}")
    v = float(v)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise PlantError(f"{where}: {key}: {v!r} is not a finite number")
    if not signed and v < 0:
        raise PlantError(f"{where}: {key}: {v!r} must not be negative")
    return v


def _numbers(where, key, v, sizes, **kw):
    v = v if isinstance(v, list) else [v]
    if len(v) not in sizes:
        raise PlantError(f"{where}: {key}: expected {' or '.join(map(str, sizes))} numbers, got {len(v)}")
    out = tuple(_number(where, f"{key}[{i}]", x, **kw) for i, x in enumerate(v))
    return out * 6 if len(out) == 1 and 6 in sizes else out


def _value(where, key, kind, v, rate):
    if kind == "name":
        if not isinstance(v, str) or not v.strip():
            raise PlantError(f"{where}: {key}: expected a name, got {v!r}")
        return v
    if kind == "bool":
        if not isinstance(v, bool):
            raise PlantError(f"{where}: {key}: expected true or false, got {v!r}")
        return v
    if kind == "limit_mode":
        if v not in VELOCITY_LIMITS:
            raise PlantError(f"{where}: {key}: {v!r} is not one of {', '.join(VELOCITY_LIMITS)}")
        return v
    if kind in ("rate", "positive"):
        x = _number(where, key, v, allow_inf=kind == "positive")
        if not x > 0:
            raise PlantError(f"{where}: {key}: {x!r} must be positive")
        return x
    if kind == "periods":
        return _number(where, key, v) / rate
    if kind == "fraction":
        x = _number(where, key, v)
        if not x < 1:
            raise PlantError(f"{where}: {key}: {x!r} must be below 1")
        return x
    if kind == "positive_one_or_six":
        out = _numbers(where, key, v, (1, 6), allow_inf=True)
        if not all(x > 0 for x in out):
            raise PlantError(f"{where}: {key}: every value must be positive")
        return out
    if kind == "signed_one_or_six":
        return _numbers(where, key, v, (1, 6), signed=True, allow_inf=True)
    if kind == "nine":
        return _numbers(where, key, v, (9,))
    if kind == "pair":
        out = _numbers(where, key, v, (2,))
        if not 0 < out[0] <= out[1]:
            raise PlantError(f"{where}: {key}: expected 0 < low <= high, got {list(out)}")
        return out
    return _number(where, key, v)


def _flatten(where, data):
    out = {}
    for top, value in data.items():
        if top in SECTIONS:
            if not isinstance(value, dict):
                raise PlantError(f"{where}: [{top}] must be a table")
            items = [((top, k), v) for k, v in value.items()]
        else:
            items = [(("", top), value)]
        for (section, key), v in items:
            if (section, key) not in SCHEMA:
                keys = ", ".join(k for s, k in SCHEMA if s == section)
                raise PlantError(f"{where}: unknown key {_name(section, key)!r} "
                                 + (f"(keys of [{section}]: {keys})" if section else
                                    f"(expected name, control_rate and the tables [{'], ['.join(SECTIONS)}])"))
            out[(section, key)] = v
    return out


def parse(text, where="plant file", default_name="custom"):
    """A PlantSpec from TOML text; `where` names the source in messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise PlantError(f"{where}: not valid TOML ({e})") from None
    raw = _flatten(where, data)
    rate = _value(where, "control_rate", "rate", raw[("", "control_rate")], 0) if ("", "control_rate") in raw \
        else PlantSpec.control_rate
    values = {"name": default_name}
    for (section, key), v in raw.items():
        field_name, kind = SCHEMA[(section, key)]
        if field_name in values and field_name.endswith("_latency"):
            raise PlantError(f"{where}: {_name(section, key)}: the latency is given twice (seconds and periods)")
        values[field_name] = _value(where, _name(section, key), kind, v, rate)
    spec = PlantSpec(**values)
    if any(lo >= hi for lo, hi in zip(spec.joint_min, spec.joint_max)):
        raise PlantError(f"{where}: [actuators] joint_min must be below joint_max for every joint")
    spec.latency_steps()  # whole plant steps, or PlantError naming the key
    return spec


def profile_names():
    return files.bundled_names(PROFILE_DIR)


def profile(name):
    return parse(files.bundled_text(PROFILE_DIR, name, "plant profile", PlantError), where=f"plant profile {name}",
                 default_name=name)


def load(spec):
    """A profile by name, a plant file by path, or a PlantSpec as it is (SPEC-style --plant NAME|FILE)."""
    if isinstance(spec, PlantSpec):
        return spec
    spec = str(spec)
    text = files.text_unless_named(spec, profile_names(), "plant", "profile", PlantError)
    if text is None:
        return profile(spec)
    return parse(text, where=f"plant file {spec}", default_name=pathlib.Path(spec).stem)


KINEMATIC = PlantSpec()
