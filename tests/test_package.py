"""The installed package is the product: a wheel built from the checkout, installed into a fresh venv and run from
a directory outside the checkout, does what the checkout does; it writes nothing under site-packages, and rmc's
subpackages do not appear as top-level modules."""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import venv

import pytest

from conftest import ROOT

TOP_LEVEL = ("model", "codegen", "host", "firmware", "bench", "sim")


def files_under(root):
    return {p for p in pathlib.Path(root).rglob("*") if p.is_file() and "__pycache__" not in p.parts}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"  # a copy: the build writes build/ and *.egg-info beside the sources, not into the checkout
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".venv", ".git", "build", "*.egg-info", "__pycache__",
                                                              ".pytest_cache", "results"))
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(src), "-w", str(base / "dist")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    (wheel,) = (base / "dist").glob("rmc-*.whl")
    env_dir = base / "venv"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", str(wheel)], capture_output=True, text=True,
                       timeout=1200)
    assert r.returncode == 0, r.stderr
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    work = base / "user"  # a user's directory, holding a model.py of their own
    work.mkdir()
    (work / "model.py").write_text("raise ImportError('the user model.py must not be imported by rmc')\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["RMC_CACHE_DIR"] = str(base / "cache")
    return {"py": py, "rmc": env_dir / "bin" / "rmc", "site": pathlib.Path(site), "work": work, "env": env,
            "wheel": wheel}


def run(installed, *args, timeout=600):
    return subprocess.run([str(installed["rmc"]), *args], capture_output=True, text=True, cwd=installed["work"],
                          env=installed["env"], timeout=timeout)


def test_wheel_holds_every_file_the_package_reads(installed):
    import zipfile
    names = set(zipfile.ZipFile(installed["wheel"]).namelist())
    for want in ("rmc/codegen/runtime/rmc_fx_runtime.h", "rmc/codegen/runtime/rmc_fx_core.c",
                 "rmc/firmware/ld/cortex-m0plus.ld", "rmc/firmware/ld/sections.ld", "rmc/firmware/startup.c",
                 "rmc/host/c/fx_runtime_check.c", "rmc/model/robots/jr2.toml", "rmc/model/robots/ur5e.toml",
                 "rmc/codegen/runtime/rmc_f32_math.h", "rmc/host/c/f32_math_check.c"):
        assert want in names, want
    assert not [n for n in names if n.split("/")[0] in TOP_LEVEL + ("tests",)]


def test_installed_rmc_runs_outside_the_checkout_and_writes_nothing_under_site_packages(installed, tmp_path):
    before = files_under(installed["site"])
    r = run(installed, "--version")
    assert r.returncode == 0 and r.stdout.startswith("rmc ")
    r = run(installed, "fk", "--eta=0,0,0,0,-1,1,0,0,0", "--json")  # beside the user's model.py
    assert r.returncode == 0, r.stderr
    out = tmp_path / "gen"
    r = run(installed, "codegen", "--variant", "fixed", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    assert {"rmc_fx_runtime.h", "rmc_resolved_fx.c", "CMakeLists.txt"} <= {p.name for p in out.iterdir()}
    csv = installed["work"] / "short.csv"
    csv.write_text("t,x,y,z,alpha,beta,gamma\n" + "\n".join(
        f"{t / 10:.3f},{0.1 * t / 10:.4f},{0.05 * t / 10:.4f},0.55,3.1,0.02,0.1" for t in range(11)) + "\n")
    r = run(installed, "sil", "--variant", "fixed", "--trajectory", str(csv), "--json")
    assert r.returncode == 0, r.stderr
    sil = json.loads(r.stdout)
    assert sil["steps"] == 200 and sil["saturations"] == 0
    r = run(installed, "footprint", "--cpu", "cortex-m0plus", "--variant", "fixed", "--samples", "2", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["flash_bytes"] > 1000
    assert files_under(installed["site"]) == before  # build products went to the cache directory
    assert (pathlib.Path(installed["env"]["RMC_CACHE_DIR"]) / "cffi").is_dir()
    assert sorted(p.name for p in installed["work"].iterdir()) == ["model.py", "short.csv"]


@pytest.mark.parametrize("name", TOP_LEVEL)
def test_subpackages_are_not_top_level_modules(installed, name):
    r = subprocess.run([str(installed["py"]), "-c", f"import {name}"], capture_output=True, text=True,
                       cwd=installed["work"].parent, env=installed["env"])
    assert r.returncode != 0 and "ModuleNotFoundError" in r.stderr, (name, r.stderr)
