"""The compiled controller on the emulated CPU, as a controller object: step(eta, rho_d, rho_dot_d, rho_ddot_d)
returns (xi, kappa, eta_d, status) like the Python reference, so the simulator can run it (processor in the loop).

Generic over the C API (docs/c-api.md): struct sizes and field offsets are read from the image's rmc_fw_layout
table (firmware/layout.c, compiled by the target compiler), the number type from its size and kind. Fixed-point
images need a codec (real <-> int32 per field) from the host fixed-point build, so both sides scale alike;
`step_raw` takes and returns the target's own numbers, which is what bit-exactness compares.
"""
from dataclasses import dataclass
import struct

import numpy as np

from . import build as fwbuild
from .emulator import Emulator, SCRATCH, EmulationError

LAYOUT_FORMAT = "<HBBHHH" + "H" * 4 + "H" * 4 + "H" * 3 + "H" * 3
LAYOUT_FIELDS = ("version", "real_size", "real_is_integer", "input_size", "state_size", "output_size",
                 "in_eta", "in_rho_d", "in_rho_dot_d", "in_rho_ddot_d",
                 "st_psi_hold", "st_q6_seed", "st_branch", "st_gain", "out_xi", "out_kappa", "out_eta_d",
                 "st_eta_d_prev", "st_d_prev", "st_ff_count")
LAYOUT_VERSION = 2
NONE = 0xFFFF
INPUT_AT, STATE_AT, OUTPUT_AT = SCRATCH, SCRATCH + 0x400, SCRATCH + 0x800
SIZES = {"eta": 9, "rho_d": 6, "rho_dot_d": 6, "rho_ddot_d": 6, "xi": 9, "kappa": 10, "eta_d": 9}


@dataclass(frozen=True)
class Layout:
    version: int
    real_size: int
    real_is_integer: int
    input_size: int
    state_size: int
    output_size: int
    in_eta: int
    in_rho_d: int
    in_rho_dot_d: int
    in_rho_ddot_d: int
    st_psi_hold: int
    st_q6_seed: int
    st_branch: int
    st_gain: int
    out_xi: int
    out_kappa: int
    out_eta_d: int
    st_eta_d_prev: int
    st_d_prev: int
    st_ff_count: int

    @property
    def code(self):
        """struct format character of the target's number type."""
        if self.real_is_integer:
            return {4: "i", 2: "h"}[self.real_size]
        return {4: "f", 8: "d"}[self.real_size]


def read_layout(em):
    raw = em.read(em.address("rmc_fw_layout"), struct.calcsize(LAYOUT_FORMAT))
    layout = Layout(*struct.unpack(LAYOUT_FORMAT, raw))
    if layout.version != LAYOUT_VERSION:
        raise EmulationError(f"image layout table version {layout.version}, expected {LAYOUT_VERSION}")
    return layout


class IdentityCodec:
    """Floating-point targets: the numbers are the reals (rounded to the target's precision)."""

    def encode(self, name, values):
        return np.asarray(values, dtype=float)

    def decode(self, name, values):
        return np.asarray(values, dtype=float)


class EmulatedController:
    def __init__(self, cpu, variant, law="resolved", codec=None, image=None, k1=None, psi_hold=None, branch=None):
        self.image = image or fwbuild.build(cpu, variant, law)
        self.em = Emulator(self.image.elf, self.image.cpu.name)
        self.layout = read_layout(self.em)
        if self.layout.real_is_integer and codec is None:
            raise ValueError("a fixed-point image needs the host build's codec to scale reals")
        self.codec = codec or IdentityCodec()
        self.api = f"rmc_{self.image.ctrl}"
        self.em.write(STATE_AT, bytes(self.layout.state_size))
        self.em.call(f"{self.api}_init", STATE_AT, price=False)
        L = self.layout
        if k1 is not None:
            self._put(STATE_AT + L.st_gain, [self.codec.encode("gain", [k1])[0]])
        if psi_hold is not None and L.st_psi_hold != NONE:
            self._put(STATE_AT + L.st_psi_hold, [self.codec.encode("psi_hold", [psi_hold])[0]])
        if branch is not None and L.st_branch != NONE:
            self.em.write(STATE_AT + L.st_branch, struct.pack("<3b", *branch))
        self.last_run = None

    STATE_OFFSETS = {"psi_hold": "st_psi_hold", "q6_seed": "st_q6_seed", "k1": "st_gain", "k2": "st_gain",
                     "eta_d_prev": "st_eta_d_prev", "d_prev": "st_d_prev", "ff_count": "st_ff_count"}
    STATE_SIZES = {"eta_d_prev": 9, "d_prev": 9}  # the others are scalars

    def _state_at(self, name):
        off = getattr(self.layout, self.STATE_OFFSETS[name])
        if off == NONE:
            raise ValueError(f"the {self.image.ctrl} controller has no state field {name!r}")
        return STATE_AT + off

    def set_state(self, name, value):
        """Write one state field (SI value(s); branch as three signs) into the emulated state struct."""
        if name == "branch":
            self.em.write(STATE_AT + self.layout.st_branch, struct.pack("<3b", *[int(b) for b in value]))
            return
        values = np.atleast_1d(np.asarray(value, dtype=float))
        self._put(self._state_at(name), list(self.codec.encode(name, values)))

    def get_state(self, name):
        if name == "branch":
            return list(struct.unpack("<3b", self.em.read(STATE_AT + self.layout.st_branch, 3)))
        n = self.STATE_SIZES.get(name, 1)
        got = self.codec.decode(name, self._get(self._state_at(name), n))
        return float(got[0]) if n == 1 else np.asarray(got, dtype=float)

    def _put(self, addr, values):
        code = self.layout.code
        if self.layout.real_is_integer:
            values = [int(v) for v in values]
        self.em.write(addr, struct.pack(f"<{len(values)}{code}", *values))

    def _get(self, addr, n):
        return list(struct.unpack(f"<{n}{self.layout.code}", self.em.read(addr, n * self.layout.real_size)))

    def step_raw(self, eta, rho_d, rho_dot_d, rho_ddot_d=None, price=True):
        """One step in the target's own numbers: (xi, kappa, eta_d or None, status) as lists."""
        L = self.layout
        self._put(INPUT_AT + L.in_eta, eta)
        self._put(INPUT_AT + L.in_rho_d, rho_d)
        self._put(INPUT_AT + L.in_rho_dot_d, rho_dot_d)
        if L.in_rho_ddot_d != NONE:
            self._put(INPUT_AT + L.in_rho_ddot_d, rho_ddot_d if rho_ddot_d is not None else [0] * 6)
        run = self.em.call(f"{self.api}_step", INPUT_AT, STATE_AT, OUTPUT_AT, price=price)
        self.last_run = run
        xi = self._get(OUTPUT_AT + L.out_xi, 9)
        kappa = self._get(OUTPUT_AT + L.out_kappa, 10)
        eta_d = self._get(OUTPUT_AT + L.out_eta_d, 9) if L.out_eta_d != NONE else None
        return xi, kappa, eta_d, run.r0

    def step(self, eta, rho_d, rho_dot_d, rho_ddot_d=None):
        c = self.codec
        xi, kappa, eta_d, status = self.step_raw(c.encode("eta", eta), c.encode("rho_d", rho_d),
                                                 c.encode("rho_dot_d", rho_dot_d),
                                                 None if rho_ddot_d is None else c.encode("rho_ddot_d", rho_ddot_d),
                                                 price=False)
        eta_d = np.full(9, np.nan) if eta_d is None else c.decode("eta_d", eta_d)
        return c.decode("xi", xi), c.decode("kappa", kappa), eta_d, int(status)
