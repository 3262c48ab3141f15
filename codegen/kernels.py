"""The fixed-point runtime's kernels (codegen/runtime/): one description that the generator, the tests, the firmware
measurements and the benchmark read.

A kernel is an out-of-line runtime function for one mathematical function (`family`) at one accuracy `tier`:
"exact" (64-bit intermediates), "hi", "mid" and "lo" (32-bit arithmetic only: one to three MULS per product on
ARMv6-M). For each: its C signature, the runtime file that defines it, its argument and result formats, its stated
error bound and its measured cost. The generator picks per node the cheapest kernel of a family whose bound fits the
node's budget (`choose`); tests/test_kernels.py holds every kernel to its bound against libm (host, under the
sanitizers, at least 10^6 inputs each) and to the same integers on the emulated Cortex-M0+ and M3 as on the host.

Error bounds: |kernel - exact| <= absolute + relative * |exact|, with `absolute` in `unit`:
  "rad"   an angle in radians (the result is Q29 radians: 1 LSB = 1.9e-9 rad; the bound includes the rounding);
  "value" a dimensionless result (sin, cos in Q30: 1 LSB = 9.3e-10);
  "lsb"   LSB of the result's own format.
`exact` is the mathematical function of the argument integers (computed in double or long double by the tests).

How a generated step calls them (x at f fraction bits, sat its saturation counter):
    uint64_t sc = rmc_fx_sincos_lo(rmc_fx_bam(x, f));    s = rmc_fx_sin_of(sc), c = rmc_fx_cos_of(sc): Q30
    t = rmc_fx_atan2_hi(y, x);                           y and x in one format (any); t in Q29 radians
    t = rmc_fx_acos_lo(rmc_fx_cvt(x, 30 - f, &sat), &sat);   the argument in Q30; t in Q29 radians
    r = rmc_fx_sqrt_hi(a, s, &sat);                      as rmc_fx_sqrt: r = round(sqrt(a 2^s))
    q = rmc_fx_div_lo(a, b, s, &sat);                    as rmc_fx_div, but rounded: q = a 2^s / b
The error of the arguments (their own rounding, rmc_fx_bam's conversion) comes on top of the kernel's bound.

Cycles: (min, max) estimated by firmware/timing.py over `sample_inputs(kernel, CYCLE_SAMPLES)` on the emulator,
-O2, from the kernel's first instruction to its return (the caller's BL, argument set-up and result use not
included; the packed sin/cos return saves the caller two loads and two address computations).
`python -m bench.kernels_bench` remeasures them and writes results/; tests/test_kernels.py checks them.
"""
from dataclasses import dataclass, field
import zlib

import numpy as np

CYCLE_SAMPLES = 400
CPUS = ("cortex-m0plus", "cortex-m3")
TIERS = ("lo", "mid", "hi", "exact")


@dataclass(frozen=True)
class Bound:
    absolute: float
    unit: str             # "rad", "value" or "lsb"
    relative: float = 0.0

    def __str__(self):
        text = f"{self.absolute:g} {self.unit}"
        return text + (f" + {self.relative:g} |exact|" if self.relative else "")


@dataclass(frozen=True)
class Kernel:
    name: str
    family: str           # sincos, atan2, acos, asin, sqrt, div; helpers: recip, sqrt_unit
    tier: str             # lo, hi, exact
    returns: str          # C return type
    params: tuple         # ((C type, name), ...)
    source: str           # the runtime file defining it (codegen/runtime.py SOURCES)
    formats: str          # arguments -> result, in words
    bound: Bound
    method: str
    cycles: dict = field(default_factory=dict)  # cpu -> (min, max)
    domain: dict = field(default_factory=dict)  # argument name -> (lo, hi) where the bound holds (default: any int32)
    helper: bool = False  # a building block of other kernels, not called by generated steps

    @property
    def inline(self):
        """Defined in the runtime header (no symbol of its own: measured through a wrapper)."""
        return self.source.endswith(".h")

    @property
    def signature(self):
        args = ", ".join(f"{t}{n}" if t.endswith("*") else f"{t} {n}" for t, n in self.params)
        return f"{self.returns} {self.name}({args})"

    @property
    def short(self):
        """The name without its rmc_fx_ prefix (the test shims are rmc_kt_<short>)."""
        return self.name[len("rmc_fx_"):]

    def cost(self, cpu="cortex-m0plus"):
        """Worst-case cycles on cpu (None: not measured)."""
        c = self.cycles.get(cpu)
        return c[1] if c else None


_SINCOS = (("uint32_t", "bam"),)
_ATAN2 = (("int32_t", "y"), ("int32_t", "x"))
_UNIT = (("int32_t", "x"), ("uint32_t *", "sat"))
_SQRT = (("int32_t", "a"), ("int", "s"), ("uint32_t *", "sat"))
_DIV = (("int32_t", "a"), ("int32_t", "b"), ("int", "s"), ("uint32_t *", "sat"))
_PACKED = ("bam: binary angle, 2^32 per turn (rmc_fx_bam) -> sin in the low word, cos in the high word, Q30 each "
           "(rmc_fx_sin_of, rmc_fx_cos_of)")
_ANGLE = "y, x: int32 at the same scale (any), atan2(0, 0) = 0 -> Q29 radians in [-pi, pi]"
_ACOS = "x: Q30 (|x| > 1 clamped to 1, counted in *sat) -> Q29 radians in [0, pi]"
_ASIN = "x: Q30 (|x| > 1 clamped to 1, counted in *sat) -> Q29 radians in [-pi/2, pi/2]"
_ROOT = ("a: int32, s: any int -> round(sqrt(a 2^s)) as int32 (the result's format has (f_a + s)/2 fraction bits); "
         "a < 0 gives 0 and a result beyond INT32_MAX gives INT32_MAX, both counted in *sat")
_QUOT = ("a, b: int32, s: any int -> a 2^s / b rounded to nearest (the result has f_a + s - f_b fraction bits); "
         "b == 0 gives 0 (a == 0) or +-INT32_MAX, a quotient beyond INT32_MAX gives +-INT32_MAX, both counted in *sat")

KERNELS = (
    Kernel("rmc_fx_sincos_lo", "sincos", "lo", "uint64_t", _SINCOS, "rmc_fx_sincos32.c", _PACKED,
           Bound(1e-6, "value"),
           "nearest of 65 table steps of pi/128 in the quadrant, angle addition with sin d = d, 1 - cos d = d^2/2 "
           "(16x16 products)",
           cycles={"cortex-m0plus": (92, 96), "cortex-m3": (63, 64)}),
    Kernel("rmc_fx_sincos_mid", "sincos", "mid", "uint64_t", _SINCOS, "rmc_fx_sincos32.c", _PACKED,
           Bound(1.2e-8, "value"),
           "the same table, sin d = d - d^3/6 as in hi, 1 - cos d = d^2/2 and its products with sin a, cos a in "
           "16x16 products (hi's 2e-9, 6.7e-9 for the truncated d^2/2, 1.1e-9 for the 16-bit sin a, cos a, 9.6e-10 "
           "for d^4/24)",
           cycles={"cortex-m0plus": (163, 166), "cortex-m3": (109, 110)}),
    Kernel("rmc_fx_sincos_hi", "sincos", "hi", "uint64_t", _SINCOS, "rmc_fx_sincos32.c", _PACKED,
           Bound(2e-9, "value"),
           "the same table, sin d = d - d^3/6, 1 - cos d = d^2/2 - d^4/24 (three-MULS 32x32 top words)",
           cycles={"cortex-m0plus": (209, 214), "cortex-m3": (137, 138)}),
    Kernel("rmc_fx_sincos", "sincos", "exact", "void", _SINCOS + (("int32_t *", "s"), ("int32_t *", "c")),
           "rmc_fx_sincos.c", "bam: binary angle, 2^32 per turn (rmc_fx_bam) -> *s, *c in Q30",
           Bound(4e-9, "value"),
           "octant, 33-entry Q31 table, angle addition with 64-bit products",
           cycles={"cortex-m0plus": (306, 308), "cortex-m3": (138, 142)}),
    Kernel("rmc_fx_atan2_lo", "atan2", "lo", "int32_t", _ATAN2, "rmc_fx_atan2_32.c", _ANGLE,
           Bound(2.5e-7, "rad"),
           "octant, split at pi/8, q by the reciprocal, atan q = q - q^3 R(q^2) with R of degree 2",
           cycles={"cortex-m0plus": (40, 263), "cortex-m3": (27, 179)}),
    Kernel("rmc_fx_atan2_hi", "atan2", "hi", "int32_t", _ATAN2, "rmc_fx_atan2_32.c", _ANGLE,
           Bound(6e-9, "rad"),
           "the same with R of degree 4",
           cycles={"cortex-m0plus": (40, 299), "cortex-m3": (31, 206)}),
    Kernel("rmc_fx_atan2", "atan2", "exact", "int32_t", _ATAN2, "rmc_fx_atan2.c", _ANGLE,
           Bound(1e-7, "rad"),
           "8 CORDIC steps, then q - q^3/3 of the residual by a 24-bit division",
           cycles={"cortex-m0plus": (43, 629), "cortex-m3": (31, 500)}),
    Kernel("rmc_fx_acos_lo", "acos", "lo", "int32_t", _UNIT, "rmc_fx_acos32.c", _ACOS,
           Bound(1.5e-7, "rad"),
           "asin |x| for |x| <= 1/2, else 2 asin sqrt((1 - |x|)/2); asin t = t + t^3 R(t^2), R of degree 3",
           cycles={"cortex-m0plus": (45, 245), "cortex-m3": (29, 162)}),
    Kernel("rmc_fx_acos_hi", "acos", "hi", "int32_t", _UNIT, "rmc_fx_acos32.c", _ACOS,
           Bound(6e-9, "rad"),
           "the same with R of degree 5 and the two-Heron square root",
           cycles={"cortex-m0plus": (45, 315), "cortex-m3": (33, 209)}),
    Kernel("rmc_fx_acos", "acos", "exact", "int32_t", _UNIT, "rmc_fx_atan2.c", _ACOS,
           Bound(1e-7, "rad"),
           "rmc_fx_atan2(sqrt(1 - x^2), x), 1 - x^2 exact in 64 bits",
           cycles={"cortex-m0plus": (579, 1071), "cortex-m3": (462, 811)}),
    Kernel("rmc_fx_asin_lo", "asin", "lo", "int32_t", _UNIT, "rmc_fx_acos32.c", _ASIN,
           Bound(1.5e-7, "rad"), "as rmc_fx_acos_lo",
           cycles={"cortex-m0plus": (46, 249), "cortex-m3": (33, 168)}),
    Kernel("rmc_fx_asin_hi", "asin", "hi", "int32_t", _UNIT, "rmc_fx_acos32.c", _ASIN,
           Bound(6e-9, "rad"), "as rmc_fx_acos_hi",
           cycles={"cortex-m0plus": (46, 316), "cortex-m3": (37, 215)}),
    Kernel("rmc_fx_asin", "asin", "exact", "int32_t", _UNIT, "rmc_fx_atan2.c", _ASIN,
           Bound(1e-7, "rad"), "rmc_fx_atan2(x, sqrt(1 - x^2))",
           cycles={"cortex-m0plus": (581, 1070), "cortex-m3": (465, 811)}),
    Kernel("rmc_fx_sqrt_lo", "sqrt", "lo", "int32_t", _SQRT, "rmc_fx_sqrt32.c", _ROOT,
           Bound(0.5, "lsb", 2e-8),
           "the unit root (one Heron step) of a moved into [2^30, 2^32) by shifts, then shifted back",
           cycles={"cortex-m0plus": (38, 160), "cortex-m3": (11, 106)}),
    Kernel("rmc_fx_sqrt_hi", "sqrt", "hi", "int32_t", _SQRT, "rmc_fx_sqrt32.c", _ROOT,
           Bound(0.5, "lsb", 3e-9),
           "the same with two Heron steps",
           cycles={"cortex-m0plus": (38, 185), "cortex-m3": (11, 125)}),
    Kernel("rmc_fx_sqrt", "sqrt", "exact", "int32_t", _SQRT, "rmc_fx_sqrt.c", _ROOT,
           Bound(0.5, "lsb"), "digit by digit on a 64-bit radicand, rounded (for s < 0 the radicand a 2^s is "
           "floored first)", domain={"s": (0, 32)},
           cycles={"cortex-m0plus": (36, 554), "cortex-m3": (23, 476)}),
    Kernel("rmc_fx_div_lo", "div", "lo", "int32_t", _DIV, "rmc_fx_div32.c", _QUOT,
           Bound(0.5, "lsb", 1e-8),
           "|a|, |b| moved into [2^31, 2^32), |a| times the reciprocal of |b|, shifted back",
           cycles={"cortex-m0plus": (41, 190), "cortex-m3": (32, 121)}),
    Kernel("rmc_fx_div", "div", "exact", "int32_t", _DIV, "rmc_fx_runtime.h",
           _QUOT.replace("rounded to nearest", "truncated toward zero"),
           Bound(1.0, "lsb"), "64-bit dividend; on ARMv6-M a 31-step shift-subtract division (inline: its cycles "
                              "here are through a call with a variable shift)",
           domain={"s": (-31, 62)},
           cycles={"cortex-m0plus": (35, 651), "cortex-m3": (17, 190)}),
    Kernel("rmc_fx_recip", "recip", "hi", "uint32_t", (("uint32_t", "d"),), "rmc_fx_recip.c",
           "d in [2^31, 2^32) -> 2^62 / d (1/x in Q30 for x = d / 2^32), never above it",
           Bound(0.0, "lsb", 3.5e-9),
           "128-entry seed, two Newton steps with 16x32 products", domain={"d": (2 ** 31, 2 ** 32 - 1)}, helper=True,
           cycles={"cortex-m0plus": (49, 49), "cortex-m3": (33, 33)}),
    Kernel("rmc_fx_sqrt_unit_lo", "sqrt_unit", "lo", "uint32_t", (("uint32_t", "n"),), "rmc_fx_sqrt32.c",
           "n in [2^30, 2^32) -> sqrt(n / 2^32) in Q31, never above it",
           Bound(1.0, "lsb", 2e-8),
           "96-entry 1/sqrt seed, one Newton step, s = x y, one Heron step", domain={"n": (2 ** 30, 2 ** 32 - 1)},
           helper=True,
           cycles={"cortex-m0plus": (87, 87), "cortex-m3": (64, 64)}),
    Kernel("rmc_fx_sqrt_unit_hi", "sqrt_unit", "hi", "uint32_t", (("uint32_t", "n"),), "rmc_fx_sqrt32.c",
           "n in [2^30, 2^32) -> sqrt(n / 2^32) in Q31, never above it",
           Bound(3.0, "lsb"), "the same with two Heron steps", domain={"n": (2 ** 30, 2 ** 32 - 1)}, helper=True,
           cycles={"cortex-m0plus": (101, 112), "cortex-m3": (76, 83)}),
)
BY_NAME = {k.name: k for k in KERNELS}
# the shifts s a kernel is tested at unless its domain says otherwise
SHIFTS = {"sqrt": (-64, 64), "div": (-40, 70)}


def kernel(name):
    return BY_NAME[name]


def shifts(k):
    """(lo, hi) of the shift argument s the bound of k holds for (0, 0: no shift argument)."""
    return k.domain.get("s", SHIFTS.get(k.family, (0, 0)))


def family(name, helpers=False):
    """The kernels of a family, cheapest on the M0+ first."""
    ks = [k for k in KERNELS if k.family == name and (helpers or not k.helper)]
    return sorted(ks, key=lambda k: (k.cost() is None, k.cost() or 0, TIERS.index(k.tier)))


def choose(name, budget, unit, cpu="cortex-m0plus"):
    """The cheapest kernel of family `name` (on cpu) whose absolute bound, in `unit`, is within budget; None if none
    is. For relative bounds (sqrt, div) compare yourself: bound.absolute + bound.relative * max |result|."""
    fits = [k for k in KERNELS if k.family == name and not k.helper and k.bound.unit == unit
            and k.bound.absolute <= budget and not k.bound.relative]
    fits.sort(key=lambda k: (k.cost(cpu) is None, k.cost(cpu) or 0))
    return fits[0] if fits else None


# ------------------------------------------------------------------ test shims (host harness and target image)
IN_WORDS = OUT_WORDS = 3  # per call: up to three argument words in; result word(s) and the *sat count out


def _argument(ctype, i):
    return {"uint32_t": f"in[{i}]", "int32_t": f"rmc_fx_i32(in[{i}])", "int": f"(int)rmc_fx_i32(in[{i}])"}[ctype]


def shim(k):
    """C of rmc_kt_<short>(const uint32_t *in, uint32_t *out, uint32_t n): k on n calls' words, IN_WORDS in and
    OUT_WORDS out each (result or its low word, the high word or the second output, the *sat count)."""
    args, word, outs = [], 0, []
    for ctype, name in k.params:
        if ctype == "uint32_t *":
            args.append("&sat")
        elif ctype == "int32_t *":
            args.append(f"&o{len(outs)}")
            outs.append(name)
        else:
            args.append(_argument(ctype, word))
            word += 1
    call = f"{k.name}({', '.join(args)})"
    body = {"uint64_t": [f"uint64_t r = {call};", "out[0] = (uint32_t)r;", "out[1] = (uint32_t)(r >> 32);"],
            "void": [f"{call};", "out[0] = (uint32_t)o0;", "out[1] = (uint32_t)o1;"]}.get(
        k.returns, [f"out[0] = (uint32_t){call};", "out[1] = 0u;"])
    lines = [f"void rmc_kt_{k.short}(const uint32_t *in, uint32_t *out, uint32_t n)", "{", "    uint32_t i;",
             f"    for (i = 0u; i < n; ++i, in += {IN_WORDS}, out += {OUT_WORDS}) {{", "        uint32_t sat = 0u;"]
    if outs:
        lines.append("        int32_t o0 = 0, o1 = 0;")
    lines += [f"        {line}" for line in body] + ["        out[2] = sat;", "    }", "}", ""]
    return "\n".join(lines)


def wrapper(k):
    """An out-of-line rmc_kt_call_<short> for an inline kernel (cycles through a call)."""
    args = ", ".join(f"{t}{n}" if t.endswith("*") else f"{t} {n}" for t, n in k.params)
    return (f"{k.returns} rmc_kt_call_{k.short}({args})\n{{\n    return {k.name}({', '.join(n for _, n in k.params)});"
            "\n}\n")


def shims_source(kernels=KERNELS):
    """The shims of kernels (and call wrappers of the inline ones), and (host builds, -DRMC_KT_TABLE) a table of
    the shims by name and family."""
    out = ["/* Generated by rmc (codegen/kernels.py): test shims of the runtime kernels. */", "#include <stdint.h>",
           '#include "rmc_fx_runtime.h"', ""]
    out += [shim(k) for k in kernels] + [wrapper(k) for k in kernels if k.inline]
    out += ["#ifdef RMC_KT_TABLE", "typedef void (*rmc_kt_fn)(const uint32_t *in, uint32_t *out, uint32_t n);",
            "typedef struct { const char *name, *family; rmc_kt_fn fn; } rmc_kt_entry;",
            "const rmc_kt_entry rmc_kt_table[] = {"]
    out += [f'    {{"{k.name}", "{k.family}", rmc_kt_{k.short}}},' for k in kernels]
    out += ["};", f"const unsigned rmc_kt_count = {len(kernels)}u;", "#endif", ""]
    return "\n".join(out)


# ------------------------------------------------------------------ inputs for bit-exactness and cycles
def _words(*columns):
    n = max(len(c) for c in columns)
    out = np.zeros((n, IN_WORDS), dtype=np.uint32)
    for i, c in enumerate(columns):
        out[:, i] = np.asarray(c, dtype=np.int64) & 0xFFFFFFFF
    return out


_EDGES = np.array([-2 ** 31, -2 ** 31 + 1, -2 ** 30, -1, 0, 1, 2, 2 ** 29, 2 ** 30, 2 ** 30 + 1, 2 ** 31 - 1],
                  dtype=np.int64)


def sample_inputs(k, n, seed=13):
    """n input rows (IN_WORDS uint32 each) for kernel k: its family's edge cases first, then inputs of the kind a
    generated step passes (random, at varied scales); the same rows for the same (k.family, n, seed)."""
    rng = np.random.default_rng([seed, zlib.crc32(k.family.encode())])
    i32 = lambda m: rng.integers(-2 ** 31, 2 ** 31, m)
    scaled = lambda m: rng.integers(-2 ** 31, 2 ** 31, m) >> rng.integers(0, 31, m)
    f = k.family
    if f == "sincos":
        edges = np.concatenate([np.arange(8) * 2 ** 29 + d for d in (-1, 0, 1)] + [np.arange(64) * 2 ** 24 + 2 ** 23])
        rows = _words(np.concatenate([edges, rng.integers(0, 2 ** 32, n)]))
    elif f == "atan2":
        ey, ex = np.meshgrid(_EDGES, _EDGES)
        m = n
        y = np.concatenate([ey.ravel(), i32(m // 2), scaled(m - m // 2)])
        x = np.concatenate([ex.ravel(), i32(m // 2), scaled(m - m // 2)])
        rows = _words(y, x)
    elif f in ("acos", "asin"):
        edges = np.concatenate([_EDGES, [-2 ** 30 - 1, -2 ** 29, 2 ** 29 + 1, 2 ** 30 - 1]])
        rows = _words(np.concatenate([edges, rng.integers(-2 ** 30, 2 ** 30 + 1, n)]))
    elif f == "sqrt":
        lo, hi = shifts(k)
        a = np.concatenate([_EDGES, rng.integers(0, 2 ** 31, n // 2), np.abs(scaled(n - n // 2))])
        s = np.concatenate([np.clip(np.arange(len(_EDGES)) * 4 - 8, lo, hi), rng.integers(max(lo, 0), min(hi, 30) + 1, n)])
        rows = _words(a, s)
    elif f == "div":
        lo, hi = shifts(k)
        ea, eb = np.meshgrid(_EDGES, _EDGES)
        a = np.concatenate([ea.ravel(), i32(n // 2), scaled(n - n // 2)])
        b = np.concatenate([eb.ravel(), i32(n // 2), scaled(n - n // 2)])
        s = np.concatenate([np.full(ea.size, 16), rng.integers(max(lo, 0), min(hi, 40) + 1, n)])
        rows = _words(a, b, np.clip(s, lo, hi))
    else:  # helpers: the argument's whole domain
        lo, hi = k.domain[k.params[0][1]]
        rows = _words(np.concatenate([[lo, lo + 1, hi - 1, hi], rng.integers(lo, hi + 1, n)]))
    return rows[:n] if len(rows) >= n else rows
