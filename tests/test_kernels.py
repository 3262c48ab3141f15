"""The runtime kernels (codegen/kernels.py): each within its stated bound against libm on the host under ASan and
UBSan (10^6 inputs each here; make bench sweeps the one-argument ones exhaustively), the same integers on the
emulated Cortex-M0+ and M3 as on the host, the recorded cycles, and the description consistent with the C."""
import math
import re
import shutil

import numpy as np
import pytest

from rmc.codegen import kernels, runtime
from rmc.host import ctools

KERNELS = [k.name for k in kernels.KERNELS]
CHECK_INPUTS = 1_000_000
HEADER = (runtime.DIR / runtime.HEADER).read_text()
needs_arm = pytest.mark.skipif(not ctools.have_arm(), reason="arm-none-eabi-gcc not installed")


def source(name):
    return (runtime.DIR / name).read_text()


def code_only(text):
    return re.sub(r"/\*.*?\*/", "", text, flags=re.S)


# ---------------------------------------------------------------- the description and the C agree
@pytest.mark.parametrize("name", KERNELS)
def test_description_matches_the_c(name):
    k = kernels.kernel(name)
    decl = re.search(rf"\b{re.escape(k.returns)}\s+{name}\(([^)]*)\)", code_only(HEADER))
    assert decl, f"{k.signature} not declared in {runtime.HEADER}"
    assert " ".join(decl.group(0).split()).replace("* ", "*") == " ".join(k.signature.split()).replace("* ", "*")
    if k.inline:
        assert k.source == runtime.HEADER and re.search(rf"RMC_FX_INLINE\s+{re.escape(k.returns)}\s+{name}\(", HEADER)
    else:
        assert re.search(rf"^{re.escape(k.returns)}\s+{name}\(", code_only(source(k.source)), re.M), k.source
        assert k.short in runtime.SOURCES[k.source][0]
        assert k.source in runtime.needed(f"x = {name}(a);")
    assert k.tier in kernels.TIERS and k.bound.unit in ("rad", "value", "lsb") and k.bound.absolute >= 0


def test_every_32_bit_runtime_function_is_described():
    for name, (functions, _) in runtime.SOURCES.items():
        if name.endswith("32.c") or name.endswith("_32.c") or name == "rmc_fx_recip.c":
            for fn in functions:
                assert f"rmc_fx_{fn}" in kernels.BY_NAME, (name, fn)


def test_choose_picks_the_cheapest_kernel_within_the_budget():
    assert kernels.choose("atan2", 3e-7, "rad").name == "rmc_fx_atan2_lo"
    assert kernels.choose("atan2", 1e-8, "rad").name == "rmc_fx_atan2_hi"
    assert kernels.choose("sincos", 1e-6, "value").name == "rmc_fx_sincos_lo"
    assert kernels.choose("sincos", 1e-12, "value") is None
    assert all(k.tier != "exact" for k in kernels.family("acos")[:2])  # the 32-bit ones are cheaper


def _table(text, name):
    m = re.search(rf"static const uint(?:16|32)_t {name}\[(\d+)\] = \{{(.*?)\}};", text, re.S)
    values = [int(v.strip().rstrip("u")) for v in m.group(2).split(",")]
    assert len(values) == int(m.group(1))
    return values


def _rounded(x):
    assert abs(x - math.floor(x) - 0.5) > 1e-6  # not a near tie: double rounds it as exact arithmetic would
    return round(x)


def test_tables_hold_what_their_comments_say():
    assert _table(source("rmc_fx_sincos32.c"), "QUADRANT_SIN") == [
        _rounded(math.sin(i * math.pi / 128) * 2 ** 31) if 0 < i < 64 else (0, 2 ** 31)[i // 64] for i in range(65)]
    assert _table(source("rmc_fx_recip.c"), "RECIP_SEED") == [
        _rounded(2 / (1 + (2 * j + 1) / 256) * 2 ** 15) for j in range(128)]
    assert _table(source("rmc_fx_sqrt32.c"), "RSQRT_SEED") == [
        _rounded(math.sqrt(2 / ((2 * i + 1) / 128)) * 2 ** 15) for i in range(32, 128)]
    assert _table(source("rmc_fx_atan2_32.c"), "QUARTER_PI_Q30") == [
        _rounded(k * math.pi / 4 * 2 ** 30) if k else 0 for k in range(5)]


# ---------------------------------------------------------------- accuracy on the host, under the sanitizers
@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize("name", KERNELS)
def test_kernel_is_within_its_bound_against_libm(name):
    (rec,), rc, err = ctools.kernel_check(CHECK_INPUTS, [name])
    assert rc == 0 and "runtime error" not in err and "AddressSanitizer" not in err, err
    assert rec["n"] == CHECK_INPUTS and rec["violations"] == 0, rec
    k = kernels.kernel(name)
    if not k.bound.relative:
        assert rec["max_err"] <= k.bound.absolute, rec


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_32_bit_sqrt_and_division_take_any_shift():
    """s far outside the useful range (INT_MIN, INT_MAX included) saturates or gives 0, with no sanitizer report."""
    big, small = [2 ** 31 - 1, 1000, 95, 65], [-2 ** 31, -1000, -95, -65]
    for name in ("rmc_fx_sqrt_lo", "rmc_fx_sqrt_hi"):
        rows = np.array([[a, s & 0xFFFFFFFF, 0] for a in (1, 12345, 2 ** 31 - 1) for s in big + small], dtype=np.uint32)
        out = ctools.kernel_run(name, rows)
        for (a, s, _), (r, _, sat) in zip(rows, out):
            assert (r, sat) == ((2 ** 31 - 1, 1) if s < 2 ** 31 else (0, 0)), (name, a, s)
    rows = np.array([[a & 0xFFFFFFFF, b & 0xFFFFFFFF, s & 0xFFFFFFFF] for a in (1, -7, 2 ** 31 - 1) for b in (3, -2 ** 31)
                     for s in big + small], dtype=np.uint32)
    out = ctools.kernel_run("rmc_fx_div_lo", rows)
    for (a, b, s), (q, _, sat) in zip(rows, out):
        negative = (a >> 31) != (b >> 31)
        want = ((2 ** 32 - (2 ** 31 - 1)) if negative else 2 ** 31 - 1, 1) if s < 2 ** 31 else (0, 0)
        assert (q, sat) == want, (a, b, s, q, sat)


def test_the_check_fails_a_kernel_held_to_a_tighter_bound():
    """The harness really compares: sincos_lo against a bound below its error, atan2_hi against lo's error."""
    (rec,), rc, _ = ctools.kernel_check(20000, ["rmc_fx_sincos_lo"])
    assert rc == 0 and rec["max_err"] > 1e-7
    r = ctools.run([ctools.kernel_harness(), "check", 20000, "rmc_fx_sincos_lo", "1e-7", "0", 0, 0,
                    "rmc_fx_atan2_hi", "1e-9", "0", 0, 0])
    assert r.returncode == 1 and r.stdout.count('"violations": 0') == 0


# ---------------------------------------------------------------- the same integers on the Cortex-M0+ and M3
def _bit_exact(cpu, name, n):
    from rmc.firmware import kernels as target
    k = kernels.kernel(name)
    rows = kernels.sample_inputs(k, n)
    host, emulated = ctools.kernel_run(name, rows), target.run(cpu, k, rows)
    differ = np.nonzero(np.any(host != emulated, axis=1))[0]
    assert len(host) == len(rows) and not len(differ), (rows[differ[:5]], host[differ[:5]], emulated[differ[:5]])


@needs_arm
@pytest.mark.parametrize("cpu", kernels.CPUS)
@pytest.mark.parametrize("name", KERNELS)
def test_kernel_gives_the_host_integers_on_the_emulated_target(cpu, name):
    _bit_exact(cpu, name, 3000)


@pytest.mark.slow
@needs_arm
@pytest.mark.parametrize("cpu", kernels.CPUS)
@pytest.mark.parametrize("name", KERNELS)
def test_kernel_gives_the_host_integers_on_the_emulated_target_long(cpu, name):
    _bit_exact(cpu, name, 200_000)


# ---------------------------------------------------------------- recorded cycles
CYCLE_TOLERANCE = 0.1  # another GCC release may schedule a little differently


def _within(measured, recorded):
    lo, hi = recorded
    return measured["min"] >= (1 - CYCLE_TOLERANCE) * lo and measured["max"] <= (1 + CYCLE_TOLERANCE) * hi


@needs_arm
@pytest.mark.parametrize("name", KERNELS)
def test_recorded_cycles_hold_on_a_subset_of_their_sample(name):
    from rmc.firmware import kernels as target
    k = kernels.kernel(name)
    assert set(k.cycles) == set(kernels.CPUS), "cycles not recorded"
    for cpu, m in target.measure(k, 30).items():
        assert _within(m, k.cycles[cpu]), (cpu, m, k.cycles[cpu])


@pytest.mark.slow
@needs_arm
@pytest.mark.parametrize("name", KERNELS)
def test_recorded_cycles_are_the_measured_ones(name):
    from rmc.firmware import kernels as target
    k = kernels.kernel(name)
    for cpu, m in target.measure(k).items():
        lo, hi = k.cycles[cpu]
        assert _within(m, (lo, hi)) and m["max"] >= (1 - CYCLE_TOLERANCE) * hi, (cpu, m, k.cycles[cpu])


# ---------------------------------------------------------------- integer-only C99, own symbols only
@pytest.mark.parametrize("name", sorted(set(runtime.SOURCES) | {runtime.HEADER}))
def test_runtime_file_is_integer_only(name):
    text = source(name)
    code = code_only(text)
    assert not re.search(r"\b(float|double)\b", code), name
    assert set(re.findall(r"#include\s*(\S+)", text)) <= {"<stdint.h>", '"rmc_fx_runtime.h"'}, name


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_kernel_objects_define_only_rmc_fx_symbols(tmp_path):
    files = runtime.all_files()
    src = ctools.folder(files, "runtime-strict")
    for name in files:
        if name.endswith(".c"):
            obj = tmp_path / (name + ".o")
            r = ctools.run(["gcc"] + ctools.STRICT + ["-O2", f"-I{src}", "-c", src / name, "-o", obj])
            assert r.returncode == 0, r.stderr
            assert all(s.startswith("rmc_fx_") for s in ctools.defined_globals(obj)), name


@needs_arm
def test_kernel_objects_on_the_m0plus_call_no_float_or_libm_code(tmp_path):
    files = runtime.all_files()
    src = ctools.folder(files, "runtime-m0plus")
    for name in files:
        if name.endswith(".c"):
            obj = tmp_path / (name + ".o")
            r = ctools.run(ctools.M0PLUS + ctools.STRICT + ["-O2", f"-I{src}", "-c", src / name, "-o", obj])
            assert r.returncode == 0, r.stderr
            assert all(s.startswith(("rmc_fx_", "__aeabi_l", "__aeabi_ul", "mem")) for s in ctools.undefined_symbols(obj)), name


def test_wrap_pi_from_32_bit_words_rounds_as_from_q61(tmp_path):
    """rmc_fx_pi(f) and rmc_fx_two_pi(f), computed from 32-bit words (the table step passes f at run time), equal the
    rounding of pi in Q61 for every f rmc_fx_wrap takes and below (0..28)."""
    import subprocess
    pi61 = 7244019458077122842
    files = dict(runtime.all_files())
    files["pi_check.c"] = "\n".join([
        "#include <stdio.h>", '#include "rmc_fx_runtime.h"', "int main(void)", "{", "    int f;",
        '    for (f = 0; f <= 28; ++f) printf("%ld %ld\\n", (long)rmc_fx_pi(f), (long)rmc_fx_two_pi(f));',
        "    return 0;", "}", ""])
    src = ctools.folder(files, "pi_check")
    exe = tmp_path / "pi"
    r = ctools.build_executable(["gcc", *ctools.STRICT, *ctools.SANITIZE, f"-I{src}", str(src / "pi_check.c")], exe)
    assert r.returncode == 0, r.stderr
    got = [tuple(map(int, line.split())) for line in ctools.run([exe]).stdout.split("\n") if line]
    want = [((pi61 + (1 << (60 - f))) >> (61 - f), (pi61 + (1 << (59 - f))) >> (60 - f)) for f in range(29)]
    assert got == want
