"""The number types a law is generated in: the one table of variant names, their aliases and C types."""
from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class Variant:
    name: str            # f64 | f32 | fx: the suffix of the generated names (rmc_<law>_<name>)
    alias: str           # double | float | fixed: the same variant by its other name
    ctype: str           # the C type of every real field
    digits: int = 0      # significant digits that round-trip a constant (floating point)
    suffix: str = ""     # literal suffix
    fn: str = ""         # libm suffix: "" for double, "f" for float
    cflags: tuple = ()   # extra warnings the strict host build must pass with
    kernels: bool = False  # calls the inline kernels of codegen/runtime/rmc_<name>_math.h instead of libm
    reciprocals: bool = False  # x / c as x * (1 / c); a denominator of several divisions inverted once

    @property
    def fixed(self):
        return self.name == "fx"

    def literal(self, value):
        """An exact C literal of value in this floating-point type."""
        v = float(value)
        if self.ctype == "float" and np.isfinite(v):
            v = float(np.float32(v)) if abs(v) <= float(np.finfo(np.float32).max) else math.inf
        if not np.isfinite(v):
            raise ValueError(f"constant {value!r} is not finite in {self.ctype}")
        text = f"{v:.{self.digits}g}"
        if not any(ch in text for ch in ".en"):
            text += ".0"
        text += self.suffix
        return f"({text})" if text.startswith("-") else text

    def inward(self, lo, hi):
        """The interval [lo, hi] with its ends rounded inward to this type (floating point)."""
        if self.ctype != "float":
            return lo, hi
        a, b = np.float32(lo), np.float32(hi)
        if float(a) < lo:
            a = np.nextafter(a, np.float32(np.inf))
        if float(b) > hi:
            b = np.nextafter(b, np.float32(-np.inf))
        return float(a), float(b)


VARIANTS = {
    "f64": Variant("f64", "double", "double", 17, "", ""),
    "f32": Variant("f32", "float", "float", 9, "f", "f", ("-Wdouble-promotion",), kernels=True,
                   reciprocals=True),
    "fx": Variant("fx", "fixed", "int32_t"),
}
NAMES = tuple(VARIANTS) + tuple(v.alias for v in VARIANTS.values())


def variant(name):
    """The Variant of a name or alias (f64/double, f32/float, fx/fixed)."""
    if isinstance(name, Variant):
        return name
    for v in VARIANTS.values():
        if name in (v.name, v.alias):
            return v
    raise ValueError(f"unknown variant {name!r} (variants: {', '.join(NAMES)})")
