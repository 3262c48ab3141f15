"""The runtime (codegen/runtime/): which of its files a generated step needs, and its version.

Fixed point: one feature per source file; a step gets the header, rmc_fx_core.c and the files of the functions it
calls (and what those call). Float (f32): the header-only kernels of rmc_f32_math.h, all static inline; the
kernels a step can call are the header's rmc_f32_<name> functions. The version is a digest of every runtime file
with the version lines as shipped; rmc codegen stamps it into the copied headers and the generated step compiles
only against a runtime header of the same version.
"""
from functools import lru_cache
import hashlib
import pathlib
import re

DIR = pathlib.Path(__file__).resolve().parent / "runtime"
HEADER = "rmc_fx_runtime.h"
CORE = "rmc_fx_core.c"
# source file -> (functions it defines, files it needs)
SOURCES = {
    CORE: (("saturate", "udiv_q31"), ()),
    "rmc_fx_sqrt.c": (("isqrt64", "sqrt"), ()),
    "rmc_fx_sincos.c": (("sincos",), ()),
    "rmc_fx_atan2.c": (("atan2", "acos", "asin"), ("rmc_fx_sqrt.c",)),
    "rmc_fx_limit.c": (("limit",), ()),
    # the 32-bit kernels (codegen/kernels.py)
    "rmc_fx_recip.c": (("recip",), ()),
    "rmc_fx_sincos32.c": (("sincos_lo", "sincos_mid", "sincos_hi"), ()),
    "rmc_fx_atan2_32.c": (("atan2_lo", "atan2_hi"), ("rmc_fx_recip.c",)),
    "rmc_fx_sqrt32.c": (("sqrt_unit_lo", "sqrt_unit_hi", "sqrt_lo", "sqrt_hi"), ()),
    "rmc_fx_acos32.c": (("acos_lo", "acos_hi", "asin_lo", "asin_hi"), ("rmc_fx_sqrt32.c",)),
    "rmc_fx_div32.c": (("div_lo",), ("rmc_fx_recip.c",)),
}
UNSTAMPED = "#define RMC_FX_RUNTIME_VERSION 0x00000000u /* stamped by rmc codegen */"
F32_HEADER = "rmc_f32_math.h"
F32_UNSTAMPED = "#define RMC_F32_MATH_VERSION 0x00000000u /* stamped by rmc codegen */"
F32_VERSION_MACRO = "RMC_F32_MATH_VERSION"


@lru_cache(maxsize=None)
def _texts():
    texts = {name: (DIR / name).read_text() for name in (HEADER, F32_HEADER) + tuple(SOURCES)}
    assert UNSTAMPED in texts[HEADER], "the runtime header's version line is stamped by rmc codegen only"
    assert F32_UNSTAMPED in texts[F32_HEADER], "the float kernels' version line is stamped by rmc codegen only"
    return texts


@lru_cache(maxsize=None)
def version():
    h = hashlib.sha256()
    for name, text in sorted(_texts().items()):
        h.update(name.encode() + b"\0" + text.encode() + b"\0")
    return int(h.hexdigest()[:8], 16)


@lru_cache(maxsize=None)
def int32_functions():
    """Names of the runtime functions that return int32_t (as rmc_fx_runtime.h defines or declares them)."""
    return frozenset(re.findall(r"^(?:RMC_FX_\w+ )?int32_t\s+(rmc_fx_\w+)\(", _texts()[HEADER], re.M))


def version_literal():
    return f"0x{version():08x}u"


def needed(source_text):
    """Runtime sources a generated step's C calls into, with what they need, in a stable order."""
    called = set(re.findall(r"\brmc_fx_(\w+)\s*\(", source_text))
    want = {CORE}
    for name, (functions, _) in SOURCES.items():
        if called & set(functions):
            want.add(name)
    for name in sorted(want):
        want |= set(SOURCES[name][1])
    return [name for name in SOURCES if name in want]


def files_for(source_text):
    """{name: text} of the stamped header and the sources a step needs."""
    texts = _texts()
    out = {HEADER: texts[HEADER].replace(UNSTAMPED, f"#define RMC_FX_RUNTIME_VERSION {version_literal()}")}
    out.update({name: texts[name] for name in needed(source_text)})
    return out


@lru_cache(maxsize=None)
def f32_kernels():
    """Names of the float kernels (rmc_f32_<name> in rmc_f32_math.h): what a float step may call instead of libm."""
    return frozenset(re.findall(r"^static inline \w+ rmc_f32_(\w+)\(", _texts()[F32_HEADER], re.M))


def f32_files():
    """{name: text} of the stamped float kernel header."""
    return {F32_HEADER: _texts()[F32_HEADER].replace(F32_UNSTAMPED,
                                                      f"#define {F32_VERSION_MACRO} {version_literal()}")}


def all_files():
    """Every runtime file, stamped (for runtime tests and harnesses)."""
    return files_for(" ".join(f"rmc_fx_{fn}(" for functions, _ in SOURCES.values() for fn in functions))
