"""The closed loop in C against the Python loop (the oracle), Monte-Carlo reproducibility (in process, threads,
Dask), the statistics, instability as a result, the conventional law's two gains and the CLI's output contract."""
import json
import math

import numpy as np
import pytest

from conftest import JR2
from rmc.cli import main
from rmc.model import contract
from rmc.model import trajectories as T
from rmc.sim import loop, metrics, plantspec, stats
from rmc.sim.plantspec import PlantSpec
from rmc.host import closedloop, montecarlo as mc

REALISTIC = plantspec.profile("realistic")
ODOMETRY = PlantSpec(name="odometry", odometry=True, velocity_limit="clip", actuation_latency=0.003,
                     wheel_accel=2.0, joint_accel=(3.0,) * 6)


def close(a, b, rel=1e-9, abs_=1e-12):
    """Summaries equal to rounding: every figure within rel (or abs_), every count and flag equal."""
    for k, v in a.items():
        if isinstance(v, dict):
            close(v, b[k], rel, abs_)
        elif isinstance(v, float):
            assert v == pytest.approx(b[k], rel=rel, abs=abs_), k
        else:
            assert v == b[k], k


@pytest.mark.parametrize("law,shape,spec", [("resolved", "eight", REALISTIC), ("pinv", "circle", REALISTIC),
                                            ("resolved", "square", ODOMETRY)])
def test_c_loop_is_the_python_loop(law, shape, spec):
    """Same seed, same plant: the C loop's states and figures equal the Python loop's to rounding."""
    tr = T.SHAPES[shape]
    ref = loop.simulate(JR2, loop.make_controller(JR2, law, None, tr), tr, duration=4.0, seed=7, plant=spec)
    (summary,), logs = closedloop.Engine(JR2, law, tr, spec, duration=4.0).run([7], eta_log=True)
    step = ref.info["n_sub"]
    assert np.max(np.abs(logs[0] - ref.eta[::step])) < 1e-9
    close(summary, metrics.summary(ref))


def test_kinematic_c_loop_is_the_python_loop():
    tr = T.SHAPES["infinity"]
    ref = loop.simulate(JR2, loop.make_controller(JR2, "pinv", 3.0, tr), tr, duration=3.0, seed=2)
    (summary,) = closedloop.Engine(JR2, "pinv", tr, gains={"k2": 3.0, "k2_orient": 3.0}, duration=3.0).run([2])
    close(summary, metrics.summary(ref))


def test_run_seeds_are_stable_prefixes():
    assert mc.run_seeds(5, 3) == mc.run_seeds(5, 10)[:3] and mc.run_seeds(5, 3) != mc.run_seeds(6, 3)


def job(**kw):
    return mc.Job(JR2, "resolved", T.SHAPES["circle"], REALISTIC, duration=3.0, **kw)


def test_a_seeded_batch_is_reproducible_bit_for_bit_locally_and_through_dask():
    from dask.distributed import Client, LocalCluster
    seeds = mc.run_seeds(11, 6)
    serial = mc.run(job(), seeds, workers=1)
    assert mc.run(job(), seeds, workers=1) == serial
    assert mc.run(job(), seeds, workers=2) == serial  # chunks on threads
    assert mc.run(job(), seeds[3:], workers=1) == serial[3:]  # a run depends on its seed only
    with Client(LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None)) as c:
        assert mc.run(job(), seeds, client=c) == serial
    assert len({s["rms_pos_norm_mm"] for s in serial}) == 6  # each seed its own draws


def test_t_quantiles_and_intervals():
    for df, t in ((1, 12.7062047), (4, 2.77644511), (19, 2.09302405), (120, 1.97993041)):
        assert stats.t_quantile(0.975, df) == pytest.approx(t, abs=1e-7)
    d = stats.describe([1.0, 2.0, 3.0, 4.0])
    half = stats.t_quantile(0.975, 3) * np.std([1, 2, 3, 4], ddof=1) / 2
    assert d["mean"] == 2.5 and d["ci95"] == pytest.approx([2.5 - half, 2.5 + half])
    p = stats.paired([1.0, 2.0, 3.0, None], [0.5, 1.4, 2.6, 9.0])
    assert p["n"] == 3 and p["mean"] == pytest.approx(0.5) and p["significant"]
    assert stats.describe([None, 2.0])["ci95"] is None


def test_divergence_is_reported_as_a_result():
    """Long latency and a high gain ring up: the run is marked unstable, and statistics leave it out."""
    slow = PlantSpec(name="slow", measurement_latency=0.15, actuation_latency=0.05)
    tr = T.SHAPES["eight"]
    (bad,) = closedloop.Engine(JR2, "resolved", tr, slow, gains={"k1": 15.0}, duration=10.0).run([0])
    assert bad["unstable"] and bad["unstable_reason"] in ("diverged", "saturated")
    (good,) = closedloop.Engine(JR2, "resolved", tr, slow, gains={"k1": 2.0}, duration=10.0).run([0])
    assert not good["unstable"]
    d = mc.describe([bad, good])
    assert d["unstable_runs"] == 1 and d["metrics"]["pos_rms_mm"]["mean"] == good["rms_pos_norm_mm"]


def test_conventional_law_has_a_position_and_an_orientation_gain():
    """With --ideal the position error decays at k2 and the orientation error at k2_orient."""
    tr = T.SHAPES["circle"]
    c = loop.make_controller(JR2, "pinv", None, tr, {"k2": 2.0, "k2_orient": 6.0})
    r = loop.simulate(JR2, c, tr, duration=1.5, ideal=True)
    p, o = metrics.norms(metrics.pose_error(r.rho_d, r.rho))
    assert metrics.decay_rate(r.t, p, 1.0)[0] == pytest.approx(2.0, rel=0.05)
    assert metrics.decay_rate(r.t, o, 2.0)[0] == pytest.approx(6.0, rel=0.05)


def rmc(capsys, *args):
    rc = main(list(args))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_montecarlo_json_contract(capsys):
    rc, out, err = rmc(capsys, "montecarlo", "--law", "resolved", "--trajectory", "circle", "--runs", "4",
                       "--plant", "realistic", "--duration", "3", "--seed", "3", "--compare", "pinv", "--json")
    assert rc == 0, err
    data = json.loads(out)
    assert data["runs"] == 4 and data["law"] == "resolved" and data["plant"] == "realistic"
    assert data["unstable_runs"] == 0 and "100%" in err
    names = [f"{a}_rms_{u}" for a, u in zip(metrics.AXES, metrics.RMS_UNITS)] + ["pos_rms_mm", "orient_rms_rad"]
    names += [f"{a}_itae_{u}" for a, u in zip(metrics.AXES, metrics.ITAE_UNITS)]
    for name in names:
        d = data["metrics"][name]
        assert d["ci95"][0] <= d["mean"] <= d["ci95"][1] and d["std"] >= 0
    p = data["compare"]["paired_difference"]["pos_rms_mm"]
    assert p["mean"] == pytest.approx(data["metrics"]["pos_rms_mm"]["mean"]
                                      - data["compare"]["metrics"]["pos_rms_mm"]["mean"])
    rc, again, _ = rmc(capsys, "montecarlo", "--law", "resolved", "--trajectory", "circle", "--runs", "4",
                       "--plant", "realistic", "--duration", "3", "--seed", "3", "--compare", "pinv", "--json",
                       "--workers", "1")
    assert json.loads(again) == data  # --seed fixes the whole batch


def test_sweep_with_runs_json_contract(tmp_path, capsys):
    rc, out, err = rmc(capsys, "sweep", "--gains", "2,8", "--trajectory", "circle", "--duration", "4", "--runs", "3",
                       "--plant", "realistic", "--out", str(tmp_path), "--json")
    assert rc == 0, err
    data = json.loads(out)
    assert [r["gain"] for r in data["rows"]] == [2.0, 8.0] and data["best_gain_pos"] in (2.0, 8.0)
    for r in data["rows"]:
        assert set(r["pos_rms_mm"]) == {"mean", "std", "ci95"} and r["unstable_runs"] == 0
    assert (tmp_path / "fig8_sweep.png").read_bytes()[:4] == b"\x89PNG" and (tmp_path / "sweep.json").exists()


def test_table2_with_runs_fills_every_cell(capsys):
    rc, out, err = rmc(capsys, "table2", "--runs", "2", "--plant", "realistic", "--json")
    assert rc == 0, err
    data = json.loads(out)
    assert len(data["rows"]) == 12 and data["runs"] == 2
    for row in data["rows"]:
        for law in ("pinv", "resolved"):
            assert all(d["mean"] > 0 and d["ci95"] is not None for d in row["ours"][law])
    assert set(data["paired_resolved_minus_pinv"]) == {"eight", "infinity", "circle", "square"}


@pytest.mark.parametrize("args,word", [
    (["montecarlo", "--law", "resolved", "--trajectory", "eight"], "--runs"),
    (["montecarlo", "--law", "resolved", "--trajectory", "eight", "--runs", "0"], "--runs"),
    (["montecarlo", "--law", "resolved", "--trajectory", "eight", "--runs", "2", "--plant", "nowhere"], "--plant"),
    (["montecarlo", "--law", "resolved_fd", "--trajectory", "eight", "--runs", "2", "--rate", "100"], "--rate"),
    (["montecarlo", "--law", "resolved", "--trajectory", "eight", "--runs", "2", "--rate", "300"], "--rate"),
    (["montecarlo", "--law", "resolved", "--trajectory", "eight", "--runs", "2", "--k-pos", "4"], "--k-pos"),
    (["montecarlo", "--law", "resolved", "--trajectory", "eight", "--runs", "2", "--scheduler", "x"],
     "--scheduler"),
    (["montecarlo", "--law", "dls", "--trajectory", "eight", "--runs", "2", "--engine", "c"], "--engine"),
    (["simulate", "--law", "resolved_fd", "--trajectory", "eight", "--rate", "100"], "--rate"),
    (["sweep", "--runs", "2", "--plant", "realistic", "--rate", "7"], "--rate"),
])
def test_bad_arguments_exit_2_with_one_line(capsys, args, word):
    rc, out, err = rmc(capsys, *args)
    assert rc == 2 and out == "" and err.count("\n") == 1 and word in err, err


@pytest.mark.slow
def test_python_engine_batch_is_the_c_engine_batch():
    seeds = mc.run_seeds(1, 3)
    for s_c, s_py in zip(mc.run(job(), seeds, workers=1), mc.run(job(engine="python"), seeds, workers=2)):
        close(s_c, s_py)
        assert math.isfinite(s_c["rms_pos_norm_mm"])


@pytest.mark.slow
@pytest.mark.parametrize("law,v", [(law, v) for law in contract.C_LAWS for v in contract.law(law).variants])
def test_every_variant_closes_the_c_loop_like_the_reference(law, v):
    """Each generated variant in the C loop tracks as the Python reference does (its rounding aside)."""
    tr = T.SHAPES["circle"]
    ref = metrics.summary(loop.simulate(JR2, loop.make_controller(JR2, law, None, tr), tr, duration=3.0, seed=1,
                                        plant=REALISTIC))
    (s,) = closedloop.Engine(JR2, law, tr, REALISTIC, variant=v, duration=3.0).run([1])
    assert s["rms_pos_norm_mm"] == pytest.approx(ref["rms_pos_norm_mm"], rel=1e-2)
    assert not s["unstable"]
