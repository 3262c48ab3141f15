"""Plain-compiler builds of generated controllers for checks: their files in a cache folder, strict compiles,
sanitizer harnesses (host/fuzz.py, host/c/fx_runtime_check.c, host/c/fx_kernel_check.c for the kernels of
codegen/kernels.py), Cortex-M objects, symbol tables and sizes.

`python -m rmc.host.ctools fuzz N SEED [ROBOT]` runs the sanitizer fuzz of every law x variant of the registry
(make fuzz); `python -m rmc.host.ctools runtime N` the fixed-point runtime's accuracy check; `python -m
rmc.host.ctools f32 N|all` the float kernels' (every float of each range with all).
"""
import hashlib
import json
import os
import pathlib
import shutil
import subprocess
import sys

from rmc.codegen import controller as codegen, kernels, runtime
from rmc.files import cache_dir, write_atomic

from . import fuzz as fuzz_harness

HARNESS = pathlib.Path(__file__).resolve().parent / "c"
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror"]
SANITIZE = ["-O1", "-g", "-fsanitize=undefined,address", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"]
M0PLUS = ["arm-none-eabi-gcc", "-mcpu=cortex-m0plus", "-mthumb"]


def folder(files, name):
    """A cache folder holding files ({name: text}), named by name and a digest of the contents."""
    h = hashlib.sha256()
    for n in sorted(files):
        h.update(n.encode() + b"\0" + files[n].encode() + b"\0")
    out = cache_dir("ctools", f"{name}-{h.hexdigest()[:12]}")
    for n, text in files.items():
        path = out / n
        if not path.exists() or path.read_text() != text:
            write_atomic(path, text)
    return out


def sources(ctrl):
    """The cache folder of a controller's files."""
    return folder(ctrl.files, ctrl.prefix)


def run(cmd, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)


def build_executable(cmd, exe):
    """Run a compiler command whose output is exe (`-o exe` appended) through a temporary name, so concurrent
    builds of the same harness never run half a file; returns the completed process."""
    exe = pathlib.Path(exe)
    tmp = exe.with_name(f".{exe.name}.{os.getpid()}.tmp")
    r = run(list(cmd) + ["-o", tmp])
    if r.returncode == 0:
        os.replace(tmp, exe)
    return r


def compile_object(ctrl, source, out, flags, cc=("gcc",)):
    """One of the controller's .c files (by name) to an object, with the controller's folder on the include path."""
    src = sources(ctrl)
    r = run(list(cc) + list(flags) + [f"-I{src}", "-c", src / source, "-o", out])
    if r.returncode:
        raise RuntimeError(f"compile of {source} failed:\n{r.stderr}")
    return pathlib.Path(out)


def objects(ctrl, out_dir, flags, cc=("gcc",), tag=""):
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return [compile_object(ctrl, s, out_dir / f"{pathlib.Path(s).stem}{tag}.o", flags, cc) for s in ctrl.sources]


def have_arm():
    return shutil.which("arm-none-eabi-gcc") is not None


def undefined_symbols(obj, nm="arm-none-eabi-nm"):
    r = run([nm, "-u", obj])
    return sorted({line.split()[-1] for line in r.stdout.splitlines() if line.strip()})


def defined_globals(obj, nm="nm"):
    r = run([nm, "-g", "--defined-only", obj])
    return sorted({line.split()[-1] for line in r.stdout.splitlines() if line.strip()})


def sizes(objs):
    """text+data+bss per object (arm-none-eabi-size)."""
    out = {}
    for o in objs:
        r = run(["arm-none-eabi-size", o])
        text, data, bss = (int(x) for x in r.stdout.splitlines()[1].split()[:3])
        out[pathlib.Path(o).name] = {"text": text, "data": data, "bss": bss}
    return out


def fuzz_executable(ctrl, flags=SANITIZE, tag=""):
    """Build the generated fuzz harness of a controller with its sources; returns the executable."""
    src = folder({**ctrl.files, "rmc_fuzz.c": fuzz_harness.harness(ctrl)}, ctrl.prefix + "-fuzz")
    exe = src / f"fuzz{tag}"
    cfiles = [src / "rmc_fuzz.c"] + [src / s for s in ctrl.sources]
    r = build_executable(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror"] + list(flags) + [f"-I{src}"] + cfiles
                         + ["-lm"], exe)
    if r.returncode:
        raise RuntimeError(f"build of the fuzz harness of {ctrl.prefix} failed:\n{r.stderr}")
    return exe


def fuzz(ctrl, n=20000, seed=1, flags=SANITIZE, tag=""):
    """(summary dict or None, exit status, stderr) of the fuzz of a controller (default: under the sanitizers)."""
    r = run([fuzz_executable(ctrl, flags, tag), n, seed])
    line = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""
    return (json.loads(line) if line.startswith("{") else None), r.returncode, r.stderr


def runtime_check(n=200000):
    """Per-function accuracy records of the fixed-point runtime against libm (host/c/fx_runtime_check.c, under
    the sanitizers); (records, exit status, stderr)."""
    files = runtime.all_files()
    files["fx_runtime_check.c"] = (HARNESS / "fx_runtime_check.c").read_text()
    src = folder(files, "fx_runtime_check")
    exe = src / "check"
    cfiles = [src / n for n in sorted(files) if n.endswith(".c")]
    r = build_executable(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror"] + SANITIZE + [f"-I{src}"] + cfiles
                         + ["-lm"], exe)
    if r.returncode:
        raise RuntimeError(f"build of the runtime check failed:\n{r.stderr}")
    r = run([exe, n])
    return [json.loads(line) for line in r.stdout.splitlines() if line.strip()], r.returncode, r.stderr


def kernel_harness(flags=SANITIZE, tag="san"):
    """A build (default: under the sanitizers) of host/c/fx_kernel_check.c with every runtime file and the kernels'
    test shims."""
    files = runtime.all_files()
    files["fx_kernel_check.c"] = (HARNESS / "fx_kernel_check.c").read_text()
    files["rmc_kt_shims.c"] = kernels.shims_source()
    src = folder(files, "fx_kernel_check")
    exe = src / f"check-{tag}"
    if not exe.exists():
        cfiles = [src / n for n in sorted(files) if n.endswith(".c")]
        r = build_executable(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-DRMC_KT_TABLE"] + list(flags)
                             + [f"-I{src}"] + cfiles + ["-lm"], exe)
        if r.returncode:
            raise RuntimeError(f"build of the kernel check failed:\n{r.stderr}")
    return exe


def kernel_check(n, names=None, flags=SANITIZE, tag="san"):
    """Accuracy records of kernels (default: all of codegen/kernels.py) against libm, n inputs each, under the
    sanitizers; (records, exit status, stderr)."""
    args = []
    for k in kernels.KERNELS if names is None else [kernels.kernel(x) for x in names]:
        lo, hi = kernels.shifts(k)
        args += [k.name, repr(k.bound.absolute), repr(k.bound.relative), lo, hi]
    r = run([kernel_harness(flags, tag), "check", n] + args)
    return [json.loads(line) for line in r.stdout.splitlines() if line.strip()], r.returncode, r.stderr


def kernel_sweep(stride, names, flags=("-O2",), tag="O2"):
    """Records of one-argument kernels on every stride-th argument of their domain (stride 1: all of it); by
    default an optimised build without the sanitizers (the full sweeps are long)."""
    args = []
    for k in (kernels.kernel(x) for x in names):
        args += [k.name, repr(k.bound.absolute), repr(k.bound.relative)]
    r = run([kernel_harness(flags, tag), "sweep", stride] + args)
    return [json.loads(line) for line in r.stdout.splitlines() if line.strip()], r.returncode, r.stderr


def kernel_run(name, words):
    """The host build's output words of kernel `name` on input words (an (m, 3) uint32 array): (m, 3) uint32."""
    import numpy as np
    data = np.ascontiguousarray(words, dtype="<u4").tobytes()
    p = subprocess.run([str(kernel_harness()), "run", name], input=data, capture_output=True)
    if p.returncode:
        raise RuntimeError(f"kernel run of {name} failed:\n{p.stderr.decode()}")
    return np.frombuffer(p.stdout, dtype="<u4").reshape(-1, kernels.OUT_WORDS)


def f32_math_check(n=1000000):
    """Per-kernel accuracy records of the float kernels against double libm (host/c/f32_math_check.c, strict
    build); n inputs per kernel, or "all": every float of each range. (records, exit status, stderr)."""
    files = {**runtime.f32_files(), "f32_math_check.c": (HARNESS / "f32_math_check.c").read_text()}
    src = folder(files, "f32_math_check")
    exe = src / "check"
    r = build_executable(["gcc"] + STRICT + ["-Wconversion", "-Wdouble-promotion", "-O2", "-ffp-contract=off",
                                            f"-I{src}", src / "f32_math_check.c", "-lm"], exe)
    if r.returncode:
        raise RuntimeError(f"build of the float kernel check failed:\n{r.stderr}")
    r = run([exe, n])
    return [json.loads(line) for line in r.stdout.splitlines() if line.strip()], r.returncode, r.stderr


def fuzz_all(n, seed, robot):
    """The fuzz of every law x variant of the registry; (law, variant, summary, exit status, stderr) each."""
    from rmc.model import contract
    for law in contract.C_LAWS:
        for v in contract.law(law).variants:
            yield (law, v) + fuzz(codegen.generate(law, v, robot), n, seed)


USAGE = "usage: python -m rmc.host.ctools fuzz N SEED [ROBOT] | runtime N | f32 N|all"


def main(argv):
    from rmc.model import robot as robots
    if argv[:1] == ["f32"] and len(argv) == 2 and (argv[1].isdigit() or argv[1] == "all"):
        records, rc, err = f32_math_check(argv[1])
        print(json.dumps(records, indent=1))
        return rc
    if len(argv) < 2 or argv[0] not in ("fuzz", "runtime") or not argv[1].isdigit():
        print(USAGE, file=sys.stderr)
        return 2
    n = int(argv[1])
    if argv[0] == "runtime":
        records, rc, err = runtime_check(n)
        print(json.dumps(records, indent=1))
        return rc
    seed = int(argv[2]) if len(argv) > 2 else 1
    robot = robots.load(argv[3]) if len(argv) > 3 else robots.default()
    failed = 0
    for law, v, summary, rc, err in fuzz_all(n, seed, robot):
        print(json.dumps({"law": law, "variant": v, **(summary or {}), "exit": rc}), flush=True)
        if rc:
            print(err, file=sys.stderr)
        failed += rc != 0
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
