"""The float kernels (codegen/runtime/rmc_f32_math.h): each within its stated bound against double libm on the host,
the same bits on the emulated Cortex-M CPUs as on the host, and called by the generated f32 steps only inside
their ranges."""
import ctypes
import dataclasses
import re
import subprocess

import numpy as np
import pytest

from conftest import PRESETS
from rmc.codegen import cgen, domain, graph, ranges, runtime
from rmc.codegen.variants import VARIANTS
from rmc.firmware import emulator, toolchain as tc
from rmc.host import ctools
from rmc.model import contract, robot as robots

HEADER = runtime.f32_files()[runtime.F32_HEADER]
CHECK = (ctools.HARNESS / "f32_math_check.c").read_text()
BATCH = [name.lower() for name in re.search(r"enum \{ (K_\w+(?:, K_\w+)*) \};", CHECK).group(1)
         .replace("K_", "").split(", ")]  # rmc_f32_batch's kernel numbers
BOUNDED = sorted(m.lower() for m in re.findall(r"#define RMC_F32_(\w+)_MAX_ERR ", HEADER))
TWO_ARGS = {"atan2", "fmin", "fmax"}
F32_LAWS = [law for law in contract.C_LAWS if "f32" in contract.law(law).variants]
needs_arm = pytest.mark.skipif(not ctools.have_arm(), reason="arm-none-eabi-gcc missing (make test installs it)")


def macro(name):
    return float(re.search(rf"#define RMC_F32_{name} ([-0-9.e]+)f?\s", HEADER).group(1))


def test_every_kernel_a_step_can_call_is_checked():
    """What cgen may call (a kernel named like a graph op, sincos, isfinite) is in the check and the batch."""
    callable_ = {k for k in runtime.f32_kernels() if k in graph.SCALAR_OPS or k in ("sincos", "isfinite")}
    assert callable_ == set(BATCH) and set(BOUNDED) <= callable_, (callable_, BATCH, BOUNDED)


def check_records(n):
    records, rc, err = ctools.f32_math_check(n)
    by = {r["name"]: r for r in records}
    assert rc == 0 and "convention" not in by, (records, err)
    for name in BOUNDED:
        assert by[name]["max_err"] <= by[name]["bound"] == macro(f"{name.upper()}_MAX_ERR"), by[name]
    assert by["isfinite_fmin_fmax"]["max_err"] == 0
    return by


def test_kernels_within_their_stated_bounds_on_a_million_inputs_each():
    by = check_records(1000000)
    assert all(r["n"] >= 1000000 for r in by.values()), by


@pytest.mark.slow
def test_kernels_within_their_stated_bounds_on_every_float_of_their_ranges():
    by = check_records("all")
    assert all(by[k]["n"] > 2 * 10 ** 9 for k in ("sincos", "wrap", "acos", "asin")), by


def batch_inputs(kernel, n=384, seed=5):
    """In-range samples and the edges: zeros, +-pi/4 multiples and their neighbours, +-1, +-0.5, NaN, inf."""
    rng = np.random.default_rng(seed)
    span = {"sincos": 40.0, "wrap": 40.0, "acos": 1.0, "asin": 1.0}.get(kernel, 3.0)
    x = rng.uniform(-span, span, n).astype(np.float32)
    edges = np.float32(np.arange(-12, 13) * np.pi / 4)
    edges = np.concatenate([edges, np.nextafter(edges, np.float32(np.inf)), np.nextafter(edges, np.float32(-np.inf))])
    special = np.float32([0.0, -0.0, 1.0, -1.0, 0.5, -0.5, np.nan, np.inf, -np.inf])
    x = np.concatenate([special, edges if span > 1 else np.nextafter(special[2:6], np.float32(0)), x])
    if kernel in TWO_ARGS:
        y = np.concatenate([special[::-1], rng.permutation(x[len(special):])])
        x = np.stack([x, y[:len(x)]], axis=1).ravel()
    return x.astype(np.float32)


def outputs_per_input(kernel):
    return 2 if kernel == "sincos" else 1


@pytest.fixture(scope="module")
def host_batch(tmp_path_factory):
    """rmc_f32_batch built for the host as a shared library (strict C99, no contraction)."""
    src = ctools.folder({**runtime.f32_files(), "f32_math_check.c": CHECK}, "f32_batch")
    lib = tmp_path_factory.mktemp("f32") / "batch.so"
    subprocess.run(["gcc", *ctools.STRICT, "-O2", "-ffp-contract=off", "-fPIC", "-shared", "-DRMC_F32_BATCH_ONLY",
                    f"-I{src}", str(src / "f32_math_check.c"), "-o", str(lib), "-lm"], check=True)
    dll = ctypes.CDLL(str(lib))

    def run(kernel, x):
        n = len(x) // (2 if kernel in TWO_ARGS else 1)
        out = np.zeros(n * outputs_per_input(kernel), dtype=np.float32)
        dll.rmc_f32_batch(ctypes.c_uint32(BATCH.index(kernel)), x.ctypes.data_as(ctypes.c_void_p),
                          out.ctypes.data_as(ctypes.c_void_p), ctypes.c_uint32(n))
        return out
    return run


def target_batch(cpu, extra=()):
    """rmc_f32_batch compiled for cpu with the firmware's flags (-std=c99 -O2) and run in the emulator."""
    src = ctools.folder({**runtime.f32_files(), "f32_math_check.c": CHECK}, "f32_batch")
    target, tag = tc.cpu(cpu), "-".join(x.strip("-") for x in extra) or "plain"
    out_dir = tc.build_dir("f32_batch", f"{cpu}-{tag}")
    obj = tc.compile_c(target, src / "f32_math_check.c", out_dir / "batch.o", defines=("RMC_F32_BATCH_ONLY",),
                       includes=[src], extra=extra)
    em = emulator.Emulator(tc.link(target, [obj], out_dir / "batch.elf", entry="rmc_f32_batch"), cpu)

    def run(kernel, x):
        n = len(x) // (2 if kernel in TWO_ARGS else 1)
        out_at = emulator.SCRATCH + emulator.SCRATCH_BYTES // 2
        em.write(emulator.SCRATCH, x.tobytes())
        em.call("rmc_f32_batch", BATCH.index(kernel), emulator.SCRATCH, out_at, n, price=False)
        return np.frombuffer(em.read(out_at, 4 * n * outputs_per_input(kernel)), dtype=np.float32)
    return run


@needs_arm
@pytest.mark.parametrize("cpu", list(tc.CPUS))
def test_kernels_give_the_host_bits_on_the_emulated_cpu(cpu, host_batch):
    """Soft float (M0+, M3) and the M4F's FPU give the host's bits: IEEE single precision, no contraction."""
    run = target_batch(cpu)
    for kernel in BATCH:
        x = batch_inputs(kernel)
        assert same_bits(run(kernel, x), host_batch(kernel, x)), kernel


def same_bits(a, b):
    """Bit for bit, but any NaN equals any NaN (x86 and ARM make default NaNs of opposite signs)."""
    nan = np.isnan(a)
    return np.array_equal(nan, np.isnan(b)) and a[~nan].tobytes() == b[~nan].tobytes()


@needs_arm
def test_contracted_multiply_adds_change_the_bits(host_batch):
    """Counter-check: with -ffp-contract=fast (GCC's GNU-mode default) the M4F fuses products into VFMA and the
    bits differ; the kernels rely on ISO C's no contraction (-std=c99), which the builds use."""
    run = target_batch("cortex-m4f", extra=("-std=gnu99", "-ffp-contract=fast"))
    x = batch_inputs("sincos")
    assert not same_bits(run("sincos", x), host_batch("sincos", x))


@pytest.mark.parametrize("law", F32_LAWS)
@pytest.mark.parametrize("robot", PRESETS)
def test_f32_steps_call_the_kernels_inside_their_ranges(law, robot):
    """Interval arithmetic over the declared domain (codegen/ranges.py): every sin, cos and wrap argument of the
    f32 graph within RMC_F32_TRIG_RANGE, every acos and asin argument within [-1, 1]. The graph is taken without
    the reciprocal rewrite, which the intervals do not model; it changes no argument but by its rounding."""
    rob = robots.preset(robot)
    spec, v = contract.law(law), dataclasses.replace(VARIANTS["f32"], reciprocals=False)
    f = spec.function(rob)
    ns = cgen.variant_nodes(f, v)
    names = [f.name_out(i) for i in range(f.n_out())]
    live = cgen.live_nodes(ns, lambda i: names[i] in spec.bind_out)
    iv = ranges.intervals(ns, domain.of(law, rob))
    limit = {"sin": macro("TRIG_RANGE"), "cos": macro("TRIG_RANGE"), "wrap": macro("TRIG_RANGE"), "acos": 1.0,
             "asin": 1.0}
    seen = set()
    for k, n in enumerate(ns):
        if live[k] and n.op in limit:
            lo, hi = iv[n.args[0]]
            assert -limit[n.op] <= lo <= hi <= limit[n.op], (law, robot, k, n.op, lo, hi)
            seen.add(n.op)
    assert {"sin", "cos", "wrap"} <= seen
