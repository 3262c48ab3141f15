"""Plain-gcc builds of the fixed-point C for checks: strict compiles, sanitizer harnesses, Cortex-M0+ objects.

`python -m host.fx_ctools fuzz N [seed [law]]` runs the sanitizer fuzz (make fuzz); `... runtime N` the runtime
check.
"""
import json
import pathlib
import shutil
import subprocess
import sys

from codegen import fixed

from .fx import BUILD, ROOT, write_sources

RUNTIME = pathlib.Path(fixed.RUNTIME_DIR)
HARNESS = ROOT / "host" / "c"
MAIN_RUNTIME = ROOT / "tests" / "fixtures" / "fx_runtime_main"  # the runtime of main at 8d007a2, for old-vs-new
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror"]
SANITIZE = ["-O1", "-g", "-fsanitize=undefined,address", "-fno-sanitize-recover=all"]
M0PLUS = ["arm-none-eabi-gcc", "-mcpu=cortex-m0plus", "-mthumb", "-O2"]


def sources(law="resolved"):
    """(generated .c, generated dir) of law under build/."""
    src = BUILD / "src"
    write_sources(src, law)
    return src / f"{fixed.prefix(law)}.c", src


def _law_tag(law):
    return "" if law == "resolved" else "_" + law


def run(cmd, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)


def compile_object(c_file, out, flags, cc=("gcc",), law="resolved"):
    gen, src = sources(law)
    r = run(list(cc) + flags + [f"-I{src}", f"-I{RUNTIME}", "-c", c_file, "-o", out])
    if r.returncode:
        raise RuntimeError(f"compile of {c_file} failed:\n{r.stderr}")
    return out


def harness(name, with_step, flags=SANITIZE, tag="", runtime=RUNTIME, law="resolved"):
    """Build host/c/<name>.c (default: under the sanitizers; for resolved_fd with -DRMC_FUZZ_FD); returns the
    executable."""
    gen, src = sources(law)
    out = BUILD / (name + _law_tag(law) + tag)
    files = [HARNESS / f"{name}.c", runtime / "rmc_fx_runtime.c"] + ([gen] if with_step else [])
    defines = ["-DRMC_FUZZ_FD"] if fixed.history(law) else []
    r = run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror"] + list(flags) + defines + [f"-I{src}", f"-I{runtime}"]
            + files + ["-lm", "-o", out])
    if r.returncode:
        raise RuntimeError(f"build of {name} failed:\n{r.stderr}")
    return out


def runtime_check(n=200000):
    """Per-function accuracy records from host/c/fx_runtime_check.c; (records, exit status, stderr)."""
    r = run([harness("fx_runtime_check", False), n])
    return [json.loads(line) for line in r.stdout.splitlines() if line.strip()], r.returncode, r.stderr


def fuzz(n=20000, seed=1, flags=SANITIZE, tag="", runtime=RUNTIME, law="resolved"):
    """(summary dict or None, exit status, stderr) of the fuzz of law's step (default: under the sanitizers);
    runtime: the directory of the runtime sources to build the step with (MAIN_RUNTIME: main's, for old-vs-new
    digests)."""
    r = run([harness("fx_fuzz", True, flags, tag, runtime, law), n, seed])
    line = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""
    return (json.loads(line) if line.startswith("{") else None), r.returncode, r.stderr


def runtime_same(n=100000, flags=SANITIZE, tag=""):
    """(summary, exit status, stderr) of host/c/fx_runtime_same.c: the current runtime (built with flags) against
    main's (MAIN_RUNTIME, under the sanitizers), function by function."""
    renames = [f"-Drmc_fx_{f}=ref_{f}" for f in ("isqrt64", "sqrt", "sincos", "atan2", "acos", "asin")]
    base = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror"]
    objs = []
    for c_file in (HARNESS / "fx_runtime_ref.c", MAIN_RUNTIME / "rmc_fx_runtime.c"):
        out = BUILD / f"ref_{c_file.stem}{tag}.o"
        r = run(base + SANITIZE + renames + [f"-I{MAIN_RUNTIME}", f"-I{HARNESS}", "-c", c_file, "-o", out])
        if r.returncode:
            raise RuntimeError(f"compile of {c_file} failed:\n{r.stderr}")
        objs.append(out)
    exe = BUILD / f"fx_runtime_same{tag}"
    r = run(base + list(flags) + ["-fsanitize=undefined,address", "-fno-sanitize-recover=all", f"-I{RUNTIME}",
                                  f"-I{HARNESS}", HARNESS / "fx_runtime_same.c", RUNTIME / "rmc_fx_runtime.c"]
            + objs + ["-o", exe])
    if r.returncode:
        raise RuntimeError(f"build of fx_runtime_same failed:\n{r.stderr}")
    r = run([exe, n])
    line = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""
    return (json.loads(line) if line.startswith("{") else None), r.returncode, r.stderr


def have_arm():
    return shutil.which("arm-none-eabi-gcc") is not None


def m0plus_objects(opt="-O2", law="resolved"):
    """Cortex-M0+ objects of the step and the runtime; returns their paths."""
    gen, _ = sources(law)
    cc = M0PLUS[:-1] + [opt]
    return [compile_object(gen, BUILD / f"m0_step{_law_tag(law)}{opt}.o", STRICT, cc, law),
            compile_object(RUNTIME / "rmc_fx_runtime.c", BUILD / f"m0_runtime{opt}.o", STRICT, cc, law)]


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


def main(argv):
    what, n = argv[0], int(argv[1])
    if what == "fuzz":  # fuzz N [seed [law]]
        summary, rc, err = fuzz(n, int(argv[2]) if len(argv) > 2 else 1, law=argv[3] if len(argv) > 3 else "resolved")
    else:
        summary, rc, err = runtime_check(n)
    print(json.dumps(summary, indent=1))
    if err:
        print(err, file=sys.stderr)
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
