"""Generated folders build by themselves: `rmc codegen --out DIR` for every law x variant, copied alone into an
empty directory, built with cmake (gcc -std=c99 -Wall -Wextra -Wpedantic -Wconversion -Werror, and
arm-none-eabi-gcc for the Cortex-M0+), and the example runs and passes its golden vectors. The folder never
overwrites a file rmc did not write."""
import json
import os
import shutil
import stat
import subprocess
import sys

import pytest

from conftest import ROOT
from rmc.model import contract

ALL = [(law, v) for law in contract.C_LAWS for v in contract.law(law).variants]
STRICT = "-std=c99 -Wall -Wextra -Wpedantic -Wconversion -Werror"
needs_cmake = pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake missing (make test installs it)")
needs_arm = pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None, reason="arm-none-eabi-gcc missing")
# resolved_fd f32 misses the f32 golden tolerance on xi and kappa, below the float floor for kappa
# (tests/test_ccontroller.py, FD_F32_RATES): its example reports FAIL, and that is what it must do
EXAMPLES = [pytest.param(law, v, marks=pytest.mark.xfail(strict=True, reason="resolved_fd f32: xi/kappa outside "
                                                          "the f32 golden tolerance"))
            if (law, v) == ("resolved_fd", "f32") else (law, v) for law, v in ALL]


def codegen(*args):
    return subprocess.run([sys.executable, "-m", "rmc", "codegen", *args], capture_output=True, text=True, cwd=ROOT)


def generated(tmp_path, law, v, name="gen"):
    out = tmp_path / name
    r = codegen("--variant", v, "--law", law, "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    return out, json.loads(r.stdout)


def cmake_build(src, build, *defs):
    r = subprocess.run(["cmake", "-S", str(src), "-B", str(build), *defs], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    r = subprocess.run(["cmake", "--build", str(build)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return r


@needs_cmake
@pytest.mark.parametrize("law,v", EXAMPLES)
def test_folder_builds_alone_with_cmake_and_the_example_passes(tmp_path, law, v):
    out, info = generated(tmp_path, law, v)
    alone = tmp_path / "elsewhere" / "controller"
    shutil.copytree(out, alone)  # nothing else of rmc beside it
    shutil.rmtree(out)
    cmake_build(alone, tmp_path / "build", f"-DCMAKE_C_COMPILER=gcc", f"-DCMAKE_C_FLAGS={STRICT}")
    exe = tmp_path / "build" / f"rmc_example_{law}_{v}"
    r = subprocess.run([str(exe)], capture_output=True, text=True, cwd=tmp_path)  # golden path built in
    assert r.returncode == 0 and "PASS" in r.stdout, r.stdout + r.stderr
    assert (tmp_path / "build" / f"lib{info['prefix']}.a").exists()


@needs_cmake
@needs_arm
@pytest.mark.parametrize("law,v", [(law, v) for law, v in ALL if v in ("fx", "f32")])
def test_folder_cross_builds_for_the_m0plus(tmp_path, law, v):
    out, info = generated(tmp_path, law, v)
    r = cmake_build(out, tmp_path / "build", "-DCMAKE_SYSTEM_NAME=Generic", "-DCMAKE_C_COMPILER=arm-none-eabi-gcc",
                    "-DCMAKE_TRY_COMPILE_TARGET_TYPE=STATIC_LIBRARY",
                    f"-DCMAKE_C_FLAGS={STRICT} -mcpu=cortex-m0plus -mthumb -O2")
    lib = tmp_path / "build" / f"lib{info['prefix']}.a"
    assert lib.exists()
    objdump = subprocess.run(["arm-none-eabi-objdump", "-f", str(lib)], capture_output=True, text=True).stdout
    assert "elf32-littlearm" in objdump
    assert not (tmp_path / "build" / f"rmc_example_{law}_{v}").exists()  # examples are host programs


@needs_cmake
def test_folder_builds_with_plain_make_commands_from_its_readme(tmp_path):
    """The README's hand-build line works as written (no CMake)."""
    out, info = generated(tmp_path, "resolved", "fx")
    readme = (out / "rmc_resolved_fx_README.md").read_text()
    line = next(ln for ln in readme.splitlines() if ln.startswith("#            cc "))[len("#            "):]
    r = subprocess.run(line, shell=True, cwd=out, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    r = subprocess.run(["./rmc_example_resolved_fx"], cwd=out, capture_output=True, text=True)
    assert r.returncode == 0 and "PASS" in r.stdout


def test_folder_contents_and_modes(tmp_path):
    out, info = generated(tmp_path, "resolved_fd", "fx")
    names = sorted(p.name for p in out.iterdir())
    assert {"rmc_resolved_fd_fx.c", "rmc_resolved_fd_fx.h", "rmc_fx_runtime.h", "rmc_fx_core.c", "CMakeLists.txt",
            "rmc_resolved_fd_fx.cmake", "rmc_example_resolved_fd_fx.c", "rmc_golden_resolved_fd.txt",
            "rmc_resolved_fd_fx_README.md", "rmc_robot_jr2.toml", "rmc_manifest.json"} <= set(names)
    assert sorted(info["files"]) == sorted(str(out / n) for n in names)
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~umask  # not the 0700 of a temporary directory
    for p in out.iterdir():
        assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask, p.name
    readme = (out / "rmc_resolved_fd_fx_README.md").read_text()
    for word in ("FRAC_BITS", "RMC_STATUS_OUT_OF_DOMAIN", "RMC_STATUS_LIMITED", "200 Hz", "-Wconversion"):
        assert word in readme
    assert (out / "rmc_robot_jr2.toml").read_text() == (ROOT / "model" / "robots" / "jr2.toml").read_text()


def test_a_users_file_is_never_overwritten(tmp_path):
    out = tmp_path / "fw"
    out.mkdir()
    (out / "main.c").write_text("int main(void) { return 0; }\n")  # the user's own, untouched
    (out / "CMakeLists.txt").write_text("# the user's build\n")  # would clash: refused
    r = codegen("--variant", "f32", "--out", str(out))
    assert r.returncode == 2 and "CMakeLists.txt" in r.stderr and "--force" in r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["CMakeLists.txt", "main.c"]  # nothing written
    assert (out / "CMakeLists.txt").read_text() == "# the user's build\n"
    r = codegen("--variant", "f32", "--out", str(out), "--force")
    assert r.returncode == 0, r.stderr
    assert (out / "main.c").read_text() == "int main(void) { return 0; }\n"
    # regenerating over what rmc wrote needs no --force; a file changed since does
    assert codegen("--variant", "f32", "--out", str(out)).returncode == 0
    (out / "rmc_resolved_f32.c").write_text("/* edited */\n")
    r = codegen("--variant", "f32", "--out", str(out))
    assert r.returncode == 2 and "rmc_resolved_f32.c" in r.stderr
    assert (out / "rmc_resolved_f32.c").read_text() == "/* edited */\n"


@needs_cmake
def test_two_controllers_share_a_folder(tmp_path):
    out = tmp_path / "both"
    for law in ("resolved", "resolved_fd"):
        assert codegen("--variant", "fx", "--law", law, "--out", str(out)).returncode == 0
    manifest = json.loads((out / "rmc_manifest.json").read_text())["files"]
    assert "rmc_resolved_fx.c" in manifest and "rmc_resolved_fd_fx.c" in manifest
    cmake_build(out, tmp_path / "build", f"-DCMAKE_C_FLAGS={STRICT}")
    for law in ("resolved", "resolved_fd"):
        r = subprocess.run([str(tmp_path / "build" / f"rmc_example_{law}_fx")], capture_output=True, text=True)
        assert r.returncode == 0 and "PASS" in r.stdout


@pytest.mark.parametrize("v,header,macro", [("fx", "rmc_fx_runtime.h", "RMC_FX_RUNTIME_VERSION"),
                                             ("f32", "rmc_f32_math.h", "RMC_F32_MATH_VERSION")])
def test_a_mismatched_runtime_stops_the_build(tmp_path, v, header, macro):
    import re
    out, _ = generated(tmp_path, "resolved", v)
    path = out / header
    text = path.read_text()
    assert re.search(rf"#define {macro} 0x[0-9a-f]{{8}}u", text)
    path.write_text(re.sub(rf"#define {macro} 0x[0-9a-f]{{8}}u", f"#define {macro} 0x1u", text))
    r = subprocess.run(["gcc", "-std=c99", "-c", str(out / f"rmc_resolved_{v}.c"), "-o", str(tmp_path / "x.o")],
                       capture_output=True, text=True)
    assert r.returncode != 0 and f"{header} is not the" in r.stderr


@needs_cmake
def test_the_example_fails_on_a_wrong_vector(tmp_path):
    """The example really compares: one perturbed expected value makes it fail."""
    out, _ = generated(tmp_path, "resolved", "f64")
    golden = out / "rmc_golden_resolved.txt"
    lines = golden.read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if not ln.startswith("#"))
    cells = lines[k].split()
    cells[-10] = repr(float(cells[-10]) + 1e-6)  # an eta_d element
    lines[k] = " ".join(cells)
    bad = tmp_path / "golden_bad.txt"
    bad.write_text("\n".join(lines) + "\n")
    cmake_build(out, tmp_path / "build")
    r = subprocess.run([str(tmp_path / "build" / "rmc_example_resolved_f64"), str(bad)], capture_output=True,
                       text=True)
    assert r.returncode == 1 and "FAIL" in r.stdout and "vector 1:" in r.stdout
