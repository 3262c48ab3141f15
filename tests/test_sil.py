"""Software in the loop: every C law x variant in the simulator's closed loop beside the Python reference."""
import json

import numpy as np
import pytest

from conftest import JR2, PRESETS
from rmc.cli import main
from rmc.codegen.tolerances import SIL_FX, SIL_MAX_ABS_DIFF_XI, SIL_POS_RMS_DIFF_MM
from rmc.host import sil
from rmc.model import contract
from rmc.model import robot as robots
from rmc.model import trajectories as T

FLOAT_LAWS = [name for name in contract.C_LAWS if "f64" in contract.law(name).variants]
FIXED_LAWS = [name for name in contract.C_LAWS if "fx" in contract.law(name).variants]


def check_float(r64, r32, steps):
    assert r64["steps"] == r32["steps"] == steps > 1000
    assert r64["max_abs_diff_xi"] <= SIL_MAX_ABS_DIFF_XI["f64"]
    assert r32["pos_rms_diff_mm"] <= SIL_POS_RMS_DIFF_MM["f32"]
    assert r32["max_abs_diff_xi"] > 0  # float really ran in float (a double build would give exactly 0)


def check_fixed(r):
    for key in ("pos_rms_diff_mm", "orient_rms_diff_rad", "max_joint_target_err_rad"):
        assert r[key] <= SIL_FX[key], (key, r)
    assert r["saturations"] == SIL_FX["saturations"], r


@pytest.mark.parametrize("law", FLOAT_LAWS)
@pytest.mark.parametrize("name", T.SHAPE_NAMES)
def test_sil_float_on_the_four_shapes(name, law):
    tr = T.SHAPES[name]
    ref = sil.reference_run(JR2, law, tr)
    r64 = sil.run(JR2, law, "f64", tr, ref=ref)
    r32 = sil.run(JR2, law, "f32", tr, ref=ref)
    check_float(r64, r32, len(ref.ctrl_t))
    assert r64["law"] == r32["law"] == law


def _matrix(robot, law, name, ideal=False):
    """SIL double, float and fixed of one law on one trajectory for one robot, against one reference run."""
    tr = T.SHAPES[name] if name in T.SHAPES else name
    ref = sil.reference_run(robot, law, tr, ideal=ideal)
    r64, r32 = sil.run(robot, law, "f64", tr, ideal=ideal, ref=ref), sil.run(robot, law, "f32", tr, ideal=ideal,
                                                                            ref=ref)
    check_float(r64, r32, len(ref.ctrl_t))
    if law in FIXED_LAWS:
        check_fixed(sil.run(robot, law, "fx", tr, ideal=ideal, ref=ref))


@pytest.mark.parametrize("robot", [p for p in PRESETS if p != "jr2"])
def test_sil_every_variant_on_every_preset_circle(robot):
    _matrix(robots.preset(robot), "resolved_fd", "circle")


@pytest.mark.parametrize("robot", [p for p in PRESETS if p != "jr2"])
def test_sil_fixed_exact_feedforward_on_every_preset_circle(robot):
    """The exact feedforward's derivative chains are the deepest graph: its fixed-point formats must hold on
    every preset (a noise estimate compounded over samples once gave ur3e's xi 4 fraction bits)."""
    check_fixed(sil.run(robots.preset(robot), "resolved", "fx", T.SHAPES["circle"]))


@pytest.mark.slow
@pytest.mark.parametrize("law", FLOAT_LAWS)
@pytest.mark.parametrize("name", list(T.SHAPE_NAMES) + ["csv"])
@pytest.mark.parametrize("robot", PRESETS)
def test_sil_every_variant_on_every_preset(robot, name, law, tmp_path):
    if name == "csv":
        name = tmp_path / "circle.csv"
        T.write_csv(name, T.SHAPES["circle"], n=60)
        name = T.load_csv(name)
    _matrix(robots.preset(robot), law, name)


def write_ellipse(path):
    t = np.linspace(0, 12, 40)
    w = 2 * np.pi / 12
    cols = np.column_stack([t, 1.1 * np.cos(w * t), 0.6 * np.sin(w * t), 0.5 + 0.005 * t,
                            np.pi - 0.05 * np.sin(w * t), 0.03 * np.cos(w * t), 0.05 * np.sin(2 * w * t)])
    path.write_text("t,x,y,z,alpha,beta,gamma\n" + "\n".join(",".join(f"{v:.17g}" for v in r) for r in cols) + "\n")


@pytest.mark.parametrize("law", FLOAT_LAWS)
@pytest.mark.parametrize("variant", ["double", "float"])
def test_sil_cli_on_a_csv_trajectory(tmp_path, capsys, variant, law):
    p = tmp_path / "ellipse.csv"
    write_ellipse(p)
    assert main(["sil", "--variant", variant, "--law", law, "--trajectory", str(p), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["steps"] == 12 * 200 and out["law"] == law
    if variant == "double":
        assert out["max_abs_diff_xi"] <= SIL_MAX_ABS_DIFF_XI["f64"]
    else:
        assert out["pos_rms_diff_mm"] <= SIL_POS_RMS_DIFF_MM["f32"]


def test_sil_cli_ideal_and_bad_input(tmp_path, capsys):
    p = tmp_path / "ellipse.csv"
    write_ellipse(p)
    assert main(["sil", "--variant", "f32", "--trajectory", str(p), "--ideal", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ideal"] is True and out["pos_rms_diff_mm"] <= SIL_POS_RMS_DIFF_MM["f32"]
    assert main(["sil", "--variant", "f16", "--trajectory", "circle"]) == 2
    assert main(["sil", "--variant", "fixed", "--law", "pinv", "--trajectory", "circle"]) == 2
    assert main(["sil", "--variant", "f64", "--law", "dls", "--trajectory", "circle"]) == 2
    assert main(["sil", "--variant", "f64", "--trajectory", str(tmp_path / "missing.csv")]) == 2
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y,z,alpha,beta\n0,0,0,0,0,0\n")
    assert main(["sil", "--variant", "f64", "--trajectory", str(bad)]) == 2
    far = tmp_path / "far.csv"  # z 2 m: the arm cannot reach it
    far.write_text("t,x,y,z,alpha,beta,gamma\n" + "\n".join(f"{t},{0.1 * t},0,2.0,3.14159,0,0" for t in range(6)) + "\n")
    assert main(["sil", "--variant", "f64", "--trajectory", str(far)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 6 and all(line.startswith("rmc: ") for line in err.splitlines())
