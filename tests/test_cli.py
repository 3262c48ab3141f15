"""The command line against the SPEC's output contract."""
import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, plain_world_fk

RMC = [sys.executable, "-m", "rmc"]


def run(*args):
    return subprocess.run([*RMC, *args], capture_output=True, text=True, timeout=120, cwd=ROOT)


def run_json(*args):
    p = run(*args, "--json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_fk_json_and_negative_first_element():
    eta = [-1.5, 0.2, 0.3, 0.1, -1.0, 1.2, -0.5, 0.7, 0.2]
    out = run_json("fk", "--eta=" + ",".join(map(repr, eta)))
    assert np.allclose(out["T"], plain_world_fk(np.array(eta)), atol=1e-12)
    assert len(out["rho"]) == 6


def test_jacobian_shapes():
    out = run_json("jacobian", "--eta=0,0,0.3,0.1,-1,1.2,-0.5,0.7,0.2")
    assert np.asarray(out["J1"]).shape == (9, 9)
    assert np.asarray(out["J2"]).shape == (6, 9)
    assert np.asarray(out["J"]).shape == (6, 9)


def test_ik_lists_branches_with_residuals():
    out = run_json("ik", "--pose=0.45,0,0.13,3.14159,0.05,0.1")
    assert len(out["solutions"]) == 8
    for s in out["solutions"]:
        assert len(s["q"]) == 6 and len(s["branch"]) == 3 and s["residual"] < 1e-9


def test_resolve_json():
    out = run_json("resolve", "--rho=1,0.5,0.55,3,0.05,0.4", "--rho-dot=0.2,0.1,0,0,0,0")
    assert len(out["eta_d"]) == 9 and len(out["eta_dot_d"]) == 9


@pytest.mark.parametrize("args, word", [
    (["fk", "--eta=1,2,3"], "--eta"),
    (["fk", "--eta=nan,0,0,0,0,0,0,0,0"], "--eta"),
    (["fk", "--eta=inf,0,0,0,0,0,0,0,0"], "--eta"),
    (["fk", "--eta=1,2,x,0,0,0,0,0,0"], "--eta"),
    (["fk"], "--eta"),
    (["ik", "--pose=1,2"], "--pose"),
    (["resolve", "--rho=1,0,0.5,0,0,0", "--rho-dot=1,0,0,0,0,0", "--branch=1,2,1"], "--branch"),
    (["resolve", "--rho=1,0,0.5,0,0,0", "--rho-dot=1,0,0,0,nan,0"], "--rho-dot"),
])
def test_bad_input_exits_2_with_one_line(args, word):
    p = run(*args, "--json")
    assert p.returncode == 2
    assert p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], p.stderr


def test_unreachable_exits_1():
    p = run("ik", "--pose=9,0,0,0,0,0", "--json")
    assert p.returncode == 1 and p.stdout == "" and "workspace" in p.stderr
    p = run("resolve", "--rho=1,0,5,0,0,0", "--rho-dot=1,0,0,0,0,0", "--json")
    assert p.returncode == 1 and p.stdout == ""


def test_demo_runs():
    p = run("demo")
    assert p.returncode == 0 and "IK branches" in p.stdout


SPEC_CHECK = ROOT.parent / "shared" / "conformance" / "spec_check.py"


@pytest.mark.skipif(not SPEC_CHECK.exists(), reason="shared/ conformance check not beside the project")
def test_spec_conformance(tmp_path):
    wrapper = tmp_path / "rmc"
    wrapper.write_text(f"#!/bin/sh\nexec {sys.executable} -m rmc \"$@\"\n")
    wrapper.chmod(0o755)
    p = subprocess.run([sys.executable, str(SPEC_CHECK), "--rmc", str(wrapper)], capture_output=True, text=True,
                       cwd=ROOT, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr


def test_every_help_text_renders():
    """rmc --help and each subcommand's --help format (a bare % in a help string breaks argparse)."""
    import argparse
    from rmc import cli
    parser = cli.build_parser()
    assert "codegen" in parser.format_help()
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    names = [name for s in subs for name in s.choices]
    assert "montecarlo" in names and "table2" in names
    for s in subs:
        for name, sub in s.choices.items():
            assert sub.format_help().startswith("usage:"), name
