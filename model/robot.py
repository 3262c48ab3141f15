"""The robot: a UR-type arm (standard DH) on a four-mecanum-wheel base, as one value (SPEC "Robot description
files"). Every layer takes a Robot; none reads a robot constant of its own.

A robot is a TOML file (read with tomllib, or tomli on Python 3.10) or a preset of the package (model/robots/,
`rmc robots` lists them; `jr2`, the paper's robot, is the default). A file with an unknown or missing key, a value
of the wrong size or type, a non-finite value, or an arm the closed-form UR inverse kinematics cannot serve is
refused with RobotError naming the key.
"""
from dataclasses import dataclass, field
import hashlib
import math
import pathlib
import re
from functools import lru_cache

from rmc import files

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

# Standard DH, T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i). The twists of a UR-type arm are fixed; their cos/sin are
# stored exact (numpy.cos(pi/2) is 6e-17, which keeps dead products alive in the SX graph).
TWIST = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)  # for plain-numpy checks and documentation
TWIST_COS = (0.0, 1.0, 1.0, 0.0, 0.0, 1.0)
TWIST_SIN = (1.0, 0.0, 0.0, 1.0, -1.0, 0.0)

PRESET_DIR = pathlib.Path(__file__).resolve().parent / "robots"
DEFAULT_NAME = "jr2"
DEFAULT_JOINT_RATE_MAX = math.pi  # rad/s, when a file gives none: 180 deg/s, the UR arms' common rated speed
DEFAULT_TOP_SPEED = 3.0           # m/s at the wheel rim when a file gives no wheel_rate_max (the paper's base)


class RobotError(ValueError):
    """A robot description that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Robot:
    """Every number of one vehicle-manipulator, SI units. Frozen and hashable: the model caches per robot."""
    name: str
    d: tuple                    # DH d_1..d_6 (m)
    a: tuple                    # DH a_1..a_6 (m)
    joint_rate_max: tuple       # |q_i dot| limits (rad/s), six
    tool_d: float               # tool offset along the flange z axis (m), added to d_6
    mount_x: float              # frame A in frame B: Trans(mount_x, 0, mount_z) (m)
    mount_z: float
    wheel_radius: float         # r_w (m)
    half_length: float          # l_x (m)
    half_width: float           # l_y (m)
    wheel_rate_max: float       # |w_i| limit (rad/s)
    weights: tuple              # wheel allocation weights in (0, 1], FL, FR, RL, RR
    r_min: float                # line-of-sight radius R_min of eq. 8 (m)
    text: str = field(default="", compare=False, repr=False)     # the TOML it was read from
    origin: str = field(default="", compare=False, repr=False)   # preset name or file path

    @property
    def l(self):
        """l = l_x + l_y of the SPEC's wheel model."""
        return self.half_length + self.half_width

    @property
    def d6(self):
        """The last DH offset with the tool: d_6 + tool_d."""
        return self.d[5] + self.tool_d

    @property
    def top_speed(self):
        """Base speed at the wheel-rate limit (m/s)."""
        return self.wheel_rate_max * self.wheel_radius

    @property
    def actuator_limits(self):
        """|kappa_i| limits: four wheel speeds, then six joint rates (rad/s)."""
        return (self.wheel_rate_max,) * 4 + tuple(self.joint_rate_max)

    @property
    def reach(self):
        """An upper bound of the flange's distance from the shoulder axis point (m): every link length summed."""
        return abs(self.a[1]) + abs(self.a[2]) + self.d[3] + abs(self.d[4]) + abs(self.d6)

    def parameters(self):
        """The numbers as a plain dict in TOML's layout (what `rmc robots --json` prints)."""
        return {"name": self.name,
                "arm": {"d": list(self.d), "a": list(self.a), "joint_rate_max": list(self.joint_rate_max),
                        "tool_d": self.tool_d},
                "mount": {"x": self.mount_x, "z": self.mount_z},
                "base": {"wheel_radius": self.wheel_radius, "half_length": self.half_length,
                         "half_width": self.half_width, "wheel_rate_max": self.wheel_rate_max,
                         "weights": list(self.weights)},
                "resolution": {"r_min": self.r_min}}

    def canonical_toml(self):
        """The parameters as TOML with every number exact (repr): what the digest is taken of."""
        p = self.parameters()
        lines = [f"name = {_toml_value(p['name'])}"]
        for section in ("arm", "mount", "base", "resolution"):
            lines.append(f"[{section}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in p[section].items()]
        return "\n".join(lines) + "\n"

    def digest(self):
        """A short digest of the parameters (the generated C headers carry it)."""
        return hashlib.sha256(self.canonical_toml().encode()).hexdigest()[:16]


def _toml_value(v):
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(float(v))


# ---- reading and checking ---------------------------------------------------------------------------------------

# section -> key -> (required, kind); kind: "name", "number", "six", "one_or_six", "four"
SCHEMA = {
    "": {"name": (True, "name")},
    "arm": {"d": (True, "six"), "a": (True, "six"), "joint_rate_max": (False, "one_or_six"),
            "tool_d": (False, "number")},
    "mount": {"x": (True, "number"), "z": (True, "number")},
    "base": {"wheel_radius": (True, "number"), "half_length": (True, "number"), "half_width": (True, "number"),
             "wheel_rate_max": (False, "number"), "weights": (False, "four")},
    "resolution": {"r_min": (True, "number")},
}
NAME_RE = re.compile(r"[a-z0-9_-]+")


def _key(section, key):
    return f"[{section}] {key}" if section else key


def _number(where, value, key):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotError(f"{where}: {key}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise RobotError(f"{where}: {key}: {value!r} is not a finite number")
    return float(value)


def _numbers(where, value, key, sizes):
    if not isinstance(value, list):
        value = [value] if 1 in sizes else value
    if not isinstance(value, list) or len(value) not in sizes:
        n = len(value) if isinstance(value, list) else "not a list"
        want = " or ".join(str(s) for s in sizes)
        raise RobotError(f"{where}: {key}: expected {want} numbers, got {n}")
    return tuple(_number(where, v, f"{key}[{i}]") for i, v in enumerate(value))


def _read_value(where, section, key, kind, value):
    name = _key(section, key)
    if kind == "name":
        if not isinstance(value, str) or not NAME_RE.fullmatch(value):
            raise RobotError(f"{where}: {name}: {value!r} is not a name of the form [a-z0-9_-]+")
        return value
    if kind == "number":
        return _number(where, value, name)
    sizes = {"six": (6,), "one_or_six": (1, 6), "four": (4,)}[kind]
    values = _numbers(where, value, name, sizes)
    return values * 6 if len(values) == 1 and kind == "one_or_six" else values


def _flatten(where, data):
    """{(section, key): value}, refusing unknown sections and keys and missing required ones."""
    out = {}
    for top, value in data.items():
        if top in SCHEMA and top:
            if not isinstance(value, dict):
                raise RobotError(f"{where}: [{top}] must be a table")
            for key, v in value.items():
                if key not in SCHEMA[top]:
                    raise RobotError(f"{where}: unknown key {_key(top, key)!r} (keys of [{top}]: "
                                     f"{', '.join(SCHEMA[top])})")
                out[(top, key)] = _read_value(where, top, key, SCHEMA[top][key][1], v)
        elif top in SCHEMA[""]:
            out[("", top)] = _read_value(where, "", top, SCHEMA[""][top][1], value)
        else:
            raise RobotError(f"{where}: unknown key {top!r} (expected name and the tables "
                             f"[{'], ['.join(s for s in SCHEMA if s)}])")
    for section, keys in SCHEMA.items():
        for key, (required, _) in keys.items():
            if required and (section, key) not in out:
                raise RobotError(f"{where}: missing key {_key(section, key)!r}")
    return out


def _check_arm(where, robot):
    """What the closed-form UR IK (model/ik.py) relies on: joints 2-4 parallel with no offset of their own, a planar
    2R of nonzero links, a shoulder offset d4 and a wrist-to-flange distance d6 + tool_d that are positive."""
    d, a = robot.d, robot.a
    for i in (0, 3, 4, 5):
        if a[i] != 0.0:
            raise RobotError(f"{where}: [arm] a[{i}] = {a[i]!r}: a UR-type arm has a_{i + 1} = 0")
    for i in (1, 2):
        if d[i] != 0.0:
            raise RobotError(f"{where}: [arm] d[{i}] = {d[i]!r}: a UR-type arm has d_{i + 1} = 0 (the offset of the "
                             "parallel joints 2-4 is d_4)")
    for i in (1, 2):
        if a[i] == 0.0:
            raise RobotError(f"{where}: [arm] a[{i}] = 0: the closed-form IK needs a nonzero upper arm and forearm "
                             "(a_2, a_3)")
    if not d[3] > 0:
        raise RobotError(f"{where}: [arm] d[3] = {d[3]!r}: the closed-form IK needs a positive shoulder offset d_4")
    if not robot.d6 > 0:
        raise RobotError(f"{where}: [arm] d[5] + tool_d = {robot.d6!r}: the closed-form IK needs a positive "
                         "wrist-to-flange distance d_6")


def _check_positive(where, robot):
    for key, value in (("[base] wheel_radius", robot.wheel_radius), ("[base] half_length", robot.half_length),
                       ("[base] half_width", robot.half_width), ("[base] wheel_rate_max", robot.wheel_rate_max),
                       ("[resolution] r_min", robot.r_min)):
        if not value > 0:
            raise RobotError(f"{where}: {key} = {value!r} must be positive")
    for i, v in enumerate(robot.joint_rate_max):
        if not v > 0:
            raise RobotError(f"{where}: [arm] joint_rate_max[{i}] = {v!r} must be positive")
    for i, w in enumerate(robot.weights):
        if not 0 < w <= 1:
            raise RobotError(f"{where}: [base] weights[{i}] = {w!r} must be in (0, 1]")


def parse(text, where="robot file", origin=""):
    """A Robot from TOML text; `where` names the source in messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise RobotError(f"{where}: not valid TOML ({e})") from None
    v = _flatten(where, data)
    wheel_radius = v[("base", "wheel_radius")]
    robot = Robot(
        name=v[("", "name")], d=v[("arm", "d")], a=v[("arm", "a")],
        joint_rate_max=v.get(("arm", "joint_rate_max"), (DEFAULT_JOINT_RATE_MAX,) * 6),
        tool_d=v.get(("arm", "tool_d"), 0.0), mount_x=v[("mount", "x")], mount_z=v[("mount", "z")],
        wheel_radius=wheel_radius, half_length=v[("base", "half_length")], half_width=v[("base", "half_width")],
        wheel_rate_max=v.get(("base", "wheel_rate_max"), DEFAULT_TOP_SPEED / wheel_radius if wheel_radius else 0.0),
        weights=v.get(("base", "weights"), (1.0, 1.0, 1.0, 1.0)), r_min=v[("resolution", "r_min")],
        text=text, origin=origin or where)
    _check_positive(where, robot)
    _check_arm(where, robot)
    return robot


def preset_names():
    return files.bundled_names(PRESET_DIR)


@lru_cache(maxsize=None)
def preset(name):
    return parse(files.bundled_text(PRESET_DIR, name, "robot preset", RobotError), where=f"preset {name}", origin=name)


def load(spec):
    """A preset by name or a robot file by path (SPEC: --robot NAME|FILE)."""
    if isinstance(spec, Robot):
        return spec
    spec = str(spec)
    text = files.text_unless_named(spec, preset_names(), "robot", "preset", RobotError)
    if text is None:
        return preset(spec)
    return parse(text, where=f"robot file {spec}", origin=str(pathlib.Path(spec)))


def default():
    """The paper's robot (SPEC: jr2)."""
    return preset(DEFAULT_NAME)
