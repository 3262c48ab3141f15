"""The command line's contract on what used to go wrong: bad output paths and arguments refused before any work
(exit 2, one line, nothing written), impossible computations exit 1, every variant name accepted where a variant
is asked for, --version, progress on stderr."""
import json
import subprocess
import sys
import time

import pytest

from conftest import ROOT

UNWRITABLE = "/proc/rmc-cannot-write-here"  # /proc refuses new files, also to root


def rmc(*args, cwd=ROOT, timeout=600):
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "rmc", *args], capture_output=True, text=True, cwd=cwd, timeout=timeout)
    p.seconds = time.perf_counter() - t0
    return p


def refused(p, word, exit_code=2):
    assert p.returncode == exit_code, p.stderr
    assert p.stdout == "" and len(p.stderr.strip().splitlines()) == 1 and word in p.stderr, p.stderr
    assert "Traceback" not in p.stderr


def write_csv(path, x0=0.0, z=0.55, n=20, seconds=10.0):
    rows = ["t,x,y,z,alpha,beta,gamma"] + [f"{seconds * k / (n - 1):.6g},{x0 + 0.1 * k:.6g},0,{z},3.1,0,0"
                                           for k in range(n)]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("args, word", [
    (["simulate", "--law", "resolved", "--trajectory", "circle", "--plot", UNWRITABLE + "/a.png"], "--plot"),
    (["simulate", "--law", "resolved", "--trajectory", "circle", "--plot", "/proc/a.png"], "--plot"),
    (["sweep", "--gains", "2,4", "--out", "/proc/rmc-sweep"], "--out"),
    (["sweep", "--gains", "2,4", "--plot", "/proc/sweep.png"], "--plot"),
    (["table2", "--out", "/proc/rmc-table2"], "--out"),
    (["report", "--out", "/proc/report.md"], "--out"),
    (["report", "--before", "/nonexistent/results.json"], "--before"),
    (["codegen", "--variant", "f32", "--out", "/proc/rmc-gen"], "--out"),
])
def test_unwritable_outputs_are_refused_before_any_work(args, word):
    p = rmc(*args)
    refused(p, word)
    assert p.seconds < 20  # refused up front, not after the runs


def test_pil_duration_beyond_the_trajectory_is_refused():
    refused(rmc("pil", "--cpu", "cortex-m0plus", "--trajectory", "circle", "--duration", "1e9"), "--duration")


def test_cycles_on_a_trajectory_out_of_the_workspace_exits_1(tmp_path):
    p = rmc("cycles", "--cpu", "cortex-m3", "--variant", "fixed", "--trajectory", str(write_csv(tmp_path / "up.csv",
                                                                                                   z=1.6)))
    refused(p, "workspace", exit_code=1)


def test_a_trajectory_outside_the_declared_domain_exits_1_naming_it(tmp_path):
    far = write_csv(tmp_path / "far.csv", x0=55.0)
    for args in (["sil", "--variant", "fixed"], ["sil", "--variant", "double"], ["simulate", "--law", "resolved"],
                 ["cycles", "--cpu", "cortex-m0plus", "--variant", "fixed"]):
        p = rmc(*args, "--trajectory", str(far))
        refused(p, "declared domain", exit_code=1)
        assert "rho_d[0]" in p.stderr


def test_report_refuses_a_garbage_trajectory_before_any_work_and_writes_nothing(tmp_path):
    garbage = tmp_path / "garbage.csv"
    garbage.write_text("this is not a trajectory\n")
    out = tmp_path / "report.md"
    p = rmc("report", "--trajectory", str(garbage), "--out", str(out))
    refused(p, "garbage.csv")
    assert p.seconds < 20 and not out.exists()
    assert sorted(f.name for f in tmp_path.iterdir()) == ["garbage.csv"]


@pytest.mark.parametrize("variant", ["fx", "fixed", "f32", "float", "f64", "double"])
def test_every_variant_name_is_accepted_by_the_firmware_commands(variant):
    p = rmc("cycles", "--cpu", "cortex-m3", "--variant", variant, "--samples", "1", "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["variant"] in ("fixed", "float", "double")


def test_sil_offers_the_laws_it_runs():
    p = rmc("sil", "--help")
    assert p.returncode == 0
    help_text = " ".join(p.stdout.split())
    assert "{resolved,resolved_fd,pinv}" in help_text and "dls" not in help_text
    assert "the actuator limits stay" in help_text


def test_ik_far_out_of_reach_exits_1_without_warnings():
    p = rmc("ik", "--pose=1e300,1e300,1e300,0,0,0", "--json")
    refused(p, "workspace", exit_code=1)
    assert "Warning" not in p.stderr


def test_version():
    p = rmc("--version")
    assert p.returncode == 0 and p.stdout.strip().startswith("rmc 0.")


def test_sweep_progress_and_simulate_progress_go_to_stderr():
    p = rmc("simulate", "--law", "resolved", "--trajectory", "circle", "--duration", "1", "--json")
    assert p.returncode == 0 and "simulate resolved circle: 100%" in p.stderr
    json.loads(p.stdout)  # stdout stays one JSON object


@pytest.mark.slow
def test_report_writes_where_it_is_told_and_nothing_else(tmp_path):
    out = tmp_path / "firmware.md"
    p = rmc("report", "--samples", "2", "--out", str(out), "--json", cwd=tmp_path, timeout=3600)
    assert p.returncode == 0, p.stderr
    data = json.loads(p.stdout)
    assert out.read_text().startswith("## Firmware") and len(data["rows"]) > 20
    assert "report: 1/" in p.stderr
    assert sorted(f.name for f in tmp_path.iterdir()) == ["firmware.md"]
    assert not [r for r in data["rows"] if "unavailable" in r]
