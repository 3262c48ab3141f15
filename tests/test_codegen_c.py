"""Generated C: strict host builds, exported symbols, the Cortex-M4F float object, determinism, exact constants,
the contract's checks and reset rule in the source."""
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import JR2
from rmc.codegen import cgen, controller, fixed
from rmc.codegen.cheader import prefix
from rmc.codegen.variants import VARIANTS, variant
from rmc.host import ctools
from rmc.model import contract

ALL = [(law, v) for law in contract.C_LAWS for v in contract.law(law).variants]
FLOAT = [(law, v) for law, v in ALL if v != "fx"]
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-Wconversion"]
M4 = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-O2"]
DOUBLE_LIBM = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "hypot", "fabs", "ceil", "floor",
               "fmin", "fmax", "exp", "log", "pow", "fmod", "copysign", "sincos"}
F32_LIBM = {"sqrtf"}  # f32 calls the inline kernels of rmc_f32_math.h for the rest (tests/test_f32_math.py)
needs_arm = pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None,
                               reason="arm-none-eabi-gcc missing (make test installs it)")


def flags_of(v):
    return STRICT + list(VARIANTS[v].cflags)


def symbols(nm, obj, *opts):
    r = subprocess.run([nm, *opts, str(obj)], capture_output=True, text=True, check=True)
    return [line.split()[-1] for line in r.stdout.splitlines() if line.strip()]


@pytest.mark.parametrize("law,v,opt", [(law, v, "-O2") for law, v in ALL] + [(law, v, "-Os") for law, v in ALL if v == "fx"])
def test_strict_host_build_and_only_prefixed_exports(tmp_path, law, v, opt):
    """-Os: the fixed-point step runs from its table (RMC_FX_TABLE_STEP), under the same strict flags."""
    ctrl = controller.generate(law, v, JR2)
    objs = ctools.objects(ctrl, tmp_path, flags_of(v) + [opt], tag=opt)
    name = ctrl.prefix
    exported = sorted(s for o in objs for s in symbols("nm", o, "-g", "--defined-only"))
    own = [s for s in exported if s.startswith(name + "_")]
    assert own == sorted([f"{name}_init", f"{name}_step"])
    assert [s for s in exported if not s.startswith(f"{name}_") and not s.startswith("rmc_fx_")] == []
    undefined = {s for o in objs for s in symbols("nm", o, "-u")} - set(exported)
    allowed = set() if v == "fx" else DOUBLE_LIBM if v == "f64" else F32_LIBM
    assert undefined <= allowed, undefined - allowed
    source, header = ctrl.files[f"{name}.c"], ctrl.files[f"{name}.h"]
    assert re.findall(r"#include <([^>]+)>", source) == ([] if v == "fx" else ["math.h"])
    assert re.findall(r"#include <([^>]+)>", header) == ["stdint.h"]
    assert "malloc" not in source


def test_nm_check_rejects_a_stray_symbol(tmp_path):
    """The export check above can fail: a non-static helper shows up in nm -g."""
    (tmp_path / "bad.c").write_text("double helper(double x) { return x + 1.0; }\n")
    subprocess.run(["gcc", "-c", str(tmp_path / "bad.c"), "-o", str(tmp_path / "bad.o")], check=True)
    assert [s for s in symbols("nm", tmp_path / "bad.o", "-g", "--defined-only") if not s.startswith("rmc_")] == [
        "helper"]


def test_float_build_catches_double_promotion(tmp_path):
    """-Wdouble-promotion -Werror really rejects a double constant in float code (the f32 guard can fail)."""
    (tmp_path / "promo.c").write_text("float half(float x) { return x * 0.5; }\n")
    r = subprocess.run(["gcc", *flags_of("f32"), "-c", str(tmp_path / "promo.c"), "-o", str(tmp_path / "p.o")],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "double-promotion" in r.stderr


@needs_arm
@pytest.mark.parametrize("law", [law for law, v in FLOAT if v == "f32"])
def test_cortex_m4f_float_object_has_no_double_arithmetic_and_no_libm_but_sqrtf(tmp_path, law):
    ctrl = controller.generate(law, "f32", JR2)
    (obj,) = ctools.objects(ctrl, tmp_path, flags_of("f32") + M4, cc=("arm-none-eabi-gcc",))
    undefined = set(symbols("arm-none-eabi-nm", obj, "-u"))
    assert not [s for s in undefined if s.startswith("__aeabi_d")]
    assert undefined <= F32_LIBM, undefined  # no sinf, ceilf, fminf, __fpclassifyf, ...
    size = ctools.sizes([obj])[obj.name]
    assert size["text"] > 0 and size["data"] == 0 and size["bss"] == 0  # no static data: re-entrant


@needs_arm
def test_cortex_m4f_double_object_does_need_double_helpers(tmp_path):
    """Counter-check: the same test on the f64 variant finds the double helpers, so it can fail."""
    (obj,) = ctools.objects(controller.generate("resolved", "f64", JR2), tmp_path, flags_of("f64") + M4,
                            cc=("arm-none-eabi-gcc",))
    undefined = set(symbols("arm-none-eabi-nm", obj, "-u"))
    assert [s for s in undefined if s.startswith("__aeabi_d")] and undefined & DOUBLE_LIBM


def test_generation_is_deterministic_across_processes(tmp_path):
    """Two separate `rmc codegen` runs write byte-identical folders (every file, the manifest too)."""
    for k in (1, 2):
        r = subprocess.run([sys.executable, "-m", "rmc", "codegen", "--variant", "fixed", "--law", "resolved_fd",
                            "--out", str(tmp_path / f"g{k}")], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in (tmp_path / "g1").iterdir())
    assert "rmc_resolved_fd_fx.c" in names and "rmc_fx_runtime.h" in names and "CMakeLists.txt" in names
    for n in names:
        assert (tmp_path / "g1" / n).read_bytes() == (tmp_path / "g2" / n).read_bytes(), n
    for law, v in FLOAT:  # and in-process, for every floating-point controller
        spec, var = contract.law(law), variant(v)
        assert cgen.generate(spec, var, JR2) == cgen.generate(spec, var, JR2)


def test_float_source_has_only_float_constants_and_functions():
    src = controller.generate("resolved", "f32", JR2).files["rmc_resolved_f32.c"]
    body = src.split("static void compute", 1)[1]
    consts = re.findall(r"(?<![\w.])(\d+\.\d*(?:e[-+]?\d+)?f?)", body)
    assert consts and all(c.endswith("f") for c in consts), [c for c in consts if not c.endswith("f")][:5]
    calls = set(re.findall(r"\b([a-z0-9_]+)\(", body))
    assert calls and not calls & DOUBLE_LIBM
    src64 = controller.generate("resolved", "f64", JR2).files["rmc_resolved_f64.c"]
    assert "sinf(" not in src64 and "sin(" in src64


def test_constants_are_exact():
    import math
    v64, v32 = VARIANTS["f64"], VARIANTS["f32"]
    for x in (math.pi, -2 * math.pi, 0.1, 1.0, 1e-12, -0.408, 0.0825):
        assert float(v64.literal(x).strip("()")) == x
        assert np.float32(v32.literal(x).strip("()").rstrip("f")) == np.float32(x)
    assert v64.literal(2.0) == "2.0" and v32.literal(-0.5) == "(-0.5f)"
    with pytest.raises(ValueError):
        v32.literal(1e300)


def test_float_domain_bounds_are_rounded_inward():
    """f32's domain literals are floats inside the exact interval (8 pi has no float)."""
    lo, hi = VARIANTS["f32"].inward(-8 * np.pi, 8 * np.pi)
    assert -8 * np.pi <= lo and hi <= 8 * np.pi
    assert np.float32(lo) == lo and np.float32(hi) == hi
    assert float(np.nextafter(np.float32(hi), np.float32(np.inf))) > 8 * np.pi  # and the largest such


def test_headers_state_the_robot_the_domain_and_the_limits():
    for law, v in ALL:
        ctrl = controller.generate(law, v, JR2)
        P = ctrl.prefix.upper()
        h = ctrl.files[ctrl.header]
        assert f'#define {P}_ROBOT "jr2"' in h and f'#define {P}_ROBOT_DIGEST "{JR2.digest()}"' in h
        assert f"#define {P}_KAPPA_LIMIT" in h
        for fl in ctrl.law.inputs + ctrl.law.state:
            if fl.kind != "sign":
                assert f"#define {P}_{fl.name.upper()}_MIN" in h and f"#define {P}_{fl.name.upper()}_MAX" in h
        assert (f"#define {P}_RATE_HZ 200" in h) == (ctrl.law.rate is not None)
        for fl in ctrl.law.inputs + ctrl.law.state + ctrl.law.outputs:  # every field has its comment
            assert re.search(rf"\b{fl.name}(\[\d+\])?;\s+/\* \S", h), (ctrl.prefix, fl.name)


@pytest.mark.parametrize("v", ["f64", "f32", "fx"])
def test_resolved_fd_state_and_reset_rule_in_the_source(v):
    """The difference law's array state is initialised and written back element by element, and each safe-command
    path resets ff_count (the header says so in the state struct's comment)."""
    ctrl = controller.generate("resolved_fd", v, JR2)
    src, hdr = ctrl.files[f"{ctrl.prefix}.c"], ctrl.files[ctrl.header]
    init = src.split(f"_init({ctrl.prefix}_state *s)", 1)[1].split("\n}\n", 1)[0]
    for name in ("eta_d_prev", "d_prev"):  # element by element (an initialiser of zeros would call memset)
        assert all(re.search(rf"s->{name}\[{k}\] = ", init) for k in range(9))
    assert "s->ff_count = " in init and "s->k1 = " in init and "s->branch[2] = 1;" in init
    assert re.search(r"typedef struct \{  /\* persistent state.*a safe command sets ff_count = 0 \*/", hdr)
    for law in ("resolved", "pinv"):  # no reset in the laws without one
        if v in contract.law(law).variants:
            assert "ff_count" not in controller.generate(law, v, JR2).files[f"rmc_{law}_{v}.c"]


def test_fixed_point_source_checks_its_runtime_version():
    ctrl = controller.generate("resolved", "fx", JR2)
    src, hdr, rt = ctrl.files["rmc_resolved_fx.c"], ctrl.files["rmc_resolved_fx.h"], ctrl.files["rmc_fx_runtime.h"]
    version = re.search(r"#define RMC_RESOLVED_FX_RUNTIME_VERSION (0x[0-9a-f]{8}u)", hdr).group(1)
    assert f"#define RMC_FX_RUNTIME_VERSION {version}" in rt and version != "0x00000000u"
    assert "#if RMC_FX_RUNTIME_VERSION != RMC_RESOLVED_FX_RUNTIME_VERSION" in src and "#error" in src


def test_codegen_cli_refuses_bad_input_and_writes_nothing(tmp_path, capsys):
    from rmc.cli import main
    target = tmp_path / "out"
    for args in (["--variant", "quad"], ["--variant", "f32", "--law", "dls"], ["--variant", "fixed", "--law", "pinv"],
                 ["--variant", "f32", "--robot", "nosuchrobot"]):
        assert main(["codegen", *args, "--out", str(target)]) == 2
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["codegen", "--variant", "f32", "--out", str(blocker)]) == 2
    assert main(["codegen", "--variant", "f32", "--out", ""]) == 2
    assert not target.exists() and blocker.read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]  # no temporary left behind
    err = capsys.readouterr().err
    assert err.count("\n") == 6 and "pinv" in err and "nosuchrobot" in err and "empty path" in err
