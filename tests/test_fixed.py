"""Fixed-point variant: runtime accuracy, integer-only C, range analysis, status bits, accuracy in the loop, for
every law with a fixed-point variant. The long fuzz is `make fuzz`; the accuracy report is `make bench`."""
import json
import math
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from conftest import JR2, ROOT
from rmc.codegen import controller, domain, fixed, graph, ranges
from rmc.codegen.tolerances import SIL_FX
from rmc.host import ccontroller, ctools, sil
from rmc.model import contract, laws, resolve as los
from rmc.model import trajectories as T
from rmc.model.contract import STATUS
from rmc.model.ops import CasadiOps

FX_LAWS = list(fixed.fixed_laws())
FD = "resolved_fd"
SAT = STATUS["SATURATED"]


def fx(law="resolved", instrument=False, **state):
    return ccontroller.controller(law, "fx", JR2, instrument, **state)


def plan(law):
    return fixed.plan(law, JR2)


def dom(law):
    return domain.of(law, JR2)


def load_sample(c, d, inputs, i):
    """Set c's state from sample i of a range-analysis batch (one array per Function input, state fields among
    them in the law's input order)."""
    for name, x in zip(d.names, inputs):
        if c.law.where(name) == "state":
            c.set_state(name, x[i] if c.law.field(name).size else x[i][0])


def step_sample(c, d, inputs, i):
    load_sample(c, d, inputs, i)
    given = {name: x[i] for name, x in zip(d.names, inputs)}
    return c.step(*[given[f.name] for f in c.law.inputs])


def history(c):
    return c.get_state("eta_d_prev"), c.get_state("d_prev")


# ---------------------------------------------------------------- runtime
def test_runtime_functions_meet_their_stated_accuracy_under_sanitizers():
    records, rc, err = ctools.runtime_check(200000)
    names = {r["name"] for r in records}
    assert {"rmc_fx_mul", "rmc_fx_div", "rmc_fx_sqrt", "rmc_fx_sincos", "rmc_fx_atan2", "rmc_fx_acos/asin",
            "rmc_fx_bam", "rmc_fx_add/sub", "rmc_fx_cvt", "rmc_fx_add32/sub32", "rmc_fx_shl", "rmc_fx_mul3", "rmc_fx_mul_fit"} <= names
    assert next(r for r in records if r["name"] == "rmc_fx_mul_fit")["n"] >= 50000  # most of the products fit
    for r in records:
        assert r["max_err"] <= r["bound"], r
    assert rc == 0 and "runtime error" not in err, err


def test_command_limit_kernel_keeps_every_element_within_its_limit(rng):
    """rmc_fx_limit through a controller: random over-limit commands land within the limits, direction kept."""
    c = fx()
    limits = np.array(JR2.actuator_limits)
    eta, rho, rd, rdd = _circle_step()
    for _ in range(20):
        e = eta + rng.uniform(-1.0, 1.0, 9)
        c.set_state("k1", 20.0)
        xi, kappa, _, status = c.step(e, rho, rd, rdd)
        ref = contract.reference("resolved", JR2, k1=20.0, psi_hold=c.get_state("psi_hold")).step(e, rho, rd, rdd)
        assert np.all(np.abs(kappa) <= limits)
        if status & STATUS["LIMITED"]:
            assert np.max(np.abs(kappa) / limits) > 0.999
            assert np.allclose(kappa, ref[1], atol=c.ctrl.tolerance()["kappa"].atol, rtol=1e-4)


# ---------------------------------------------------------------- integer-only C
@pytest.mark.parametrize("law", FX_LAWS)
def test_no_float_or_double_in_generated_sources_or_runtime(law):
    ctrl = controller.generate(law, "fx", JR2)
    for name, text in ctrl.files.items():
        code = "\n".join(line.split("/*")[0] for line in text.splitlines())  # comments may say "float"
        assert not any(w in code.split() for w in ("float", "double")), name
        assert "#include <math.h>" not in text and "stdlib" not in text and "string.h" not in text, name


@pytest.mark.skipif(not ctools.have_arm(), reason="arm-none-eabi-gcc not installed")
@pytest.mark.parametrize("law", FX_LAWS)
def test_cortex_m0plus_object_has_no_float_or_libm_calls(law, tmp_path):
    libm = {"sin", "cos", "tan", "atan2", "atan", "asin", "acos", "sqrt", "ceil", "floor", "fabs", "pow", "exp",
            "log", "fmin", "fmax", "sinf", "cosf", "sqrtf", "atan2f", "acosf", "ceilf"}
    ctrl = controller.generate(law, "fx", JR2)
    for obj in ctools.objects(ctrl, tmp_path, ctools.STRICT + ["-O2"], cc=ctools.M0PLUS):
        und = ctools.undefined_symbols(obj)
        assert not [s for s in und if s.startswith(("__aeabi_f", "__aeabi_d")) or s in libm], und
        assert all(s.startswith(("rmc_fx_", "__aeabi_l", "__aeabi_ul", "mem")) for s in und), und


@pytest.mark.parametrize("law", FX_LAWS)
def test_cli_writes_the_formats(tmp_path, law):
    r = subprocess.run([sys.executable, "-m", "rmc", "codegen", "--variant", "fixed", "--law", law, "--out",
                        str(tmp_path), "--json"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["variant"] == "fx" and info["law"] == law and info["frac_bits"] == plan(law).formats()
    header = (tmp_path / f"rmc_{law}_fx.h").read_text()
    for name, frac in info["frac_bits"].items():
        assert f"#define RMC_{law.upper()}_FX_{name.upper()}_FRAC_BITS {frac}\n" in header
    assert "RMC_STATUS_OUT_OF_DOMAIN    0x020u" in header and "RMC_STATUS_SATURATED        0x040u" in header


# ---------------------------------------------------------------- graph rewrite and range analysis
def test_interface_formats_follow_the_rule():
    """The most fraction bits with one guard bit for every element's bound (codegen/domain.py)."""
    for law in FX_LAWS:
        d = dom(law)
        for name, iv, frac in zip(d.names, d.intervals, d.fracs):
            if contract.law(law).field(name).kind in ("sign", "count"):
                assert frac == 0
                continue
            bound = max(max(abs(lo), abs(hi)) for lo, hi in iv)
            assert bound * 2.0 ** (frac + 1) <= 2 ** 31 - 1 < bound * 2.0 ** (frac + 2), name


@pytest.mark.parametrize("law", FX_LAWS)
def test_rewritten_graph_keeps_the_reference_values(law):
    f = contract.law(law).function(JR2)
    src, ns = graph.nodes(f), ranges.fixed_nodes(f, dom(law))
    assert graph.op_histogram(ns)["div"] < graph.op_histogram(src)["div"]
    # every angle wrap of the model (a - 2 pi ceil((a - pi) / 2 pi)) became one node
    assert "ceil" not in graph.op_histogram(ns) and graph.op_histogram(ns)["wrap"] == graph.op_histogram(src)["ceil"]
    rng = np.random.default_rng(3)
    inputs = ranges.consistent_history(ns, ranges.sample_inputs(3000, rng, dom(law)), rng, dom(law))
    a, b = ranges.evaluate_np(src, inputs), ranges.evaluate_np(ns, inputs)
    oa = [a[k] for k, n in enumerate(src) if n.op == "output"]
    ob = [b[k] for k, n in enumerate(ns) if n.op == "output"]
    mask = ranges.task_mask(ns, b, inputs, dom(law))
    assert mask.sum() > 700
    for x, y in zip(oa, ob):
        assert np.max(np.abs(x[mask] - y[mask]) / (1 + np.abs(x[mask]))) < 1e-9


def test_heading_guard_keeps_the_resolution_equivalent(monkeypatch):
    """model.resolve.heading feeds atan2 (1, 0) when held: values and eta_dot_d equal the unguarded formula."""
    def unguarded(ops, rho_dot, psi_hold):
        speed2 = rho_dot[0] * rho_dot[0] + rho_dot[1] * rho_dot[1]
        held = speed2 < los.HEADING_SPEED_EPS ** 2
        return ops.if_else(held, psi_hold, ops.atan2(rho_dot[1], rho_dot[0])), held

    def build():
        rho, rd, rdd = ca.SX.sym("r", 6), ca.SX.sym("rd", 6), ca.SX.sym("rdd", 6)
        psi, seed, br = ca.SX.sym("p"), ca.SX.sym("s"), ca.SX.sym("b", 3)
        eta_d = ca.vertcat(*los.resolution(CasadiOps, rho, rd, psi, br, seed, JR2)[0])
        dot = ca.jtimes(eta_d, ca.vertcat(rho, rd), ca.vertcat(rd, rdd))
        return ca.Function("f", [rho, rd, rdd, psi, seed, br], [eta_d, dot])

    guarded = build()
    monkeypatch.setattr(los, "heading", unguarded)
    plain = build()
    rng = np.random.default_rng(4)
    for k in range(300):
        rho = np.r_[rng.uniform(-2, 2, 2), rng.uniform(0.4, 0.7), np.pi + rng.uniform(-0.3, 0.3, 3)]
        rd = rng.uniform(-1, 1, 6) * (1e-4 if k % 3 == 0 else 1.0)
        rdd = rng.uniform(-1, 1, 6)
        args = (rho, rd, rdd, 0.3, 0.1, [1, 1, 1])
        for x, y in zip(guarded(*args), plain(*args)):
            assert np.allclose(np.asarray(x), np.asarray(y), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("law", FX_LAWS)
def test_interval_arithmetic_is_sound_on_samples(law):
    ns = ranges.fixed_nodes(contract.law(law).function(JR2), dom(law))
    iv = ranges.intervals(ns, dom(law))
    rng = np.random.default_rng(8)
    inputs = ranges.consistent_history(ns, ranges.sample_inputs(4000, rng, dom(law)), rng, dom(law))
    val = ranges.evaluate_np(ns, inputs)
    for k, (lo, hi) in enumerate(iv):
        v = val[k][np.isfinite(val[k])]
        assert np.all(v >= lo - 1e-9 * (1 + abs(lo))) and np.all(v <= hi + 1e-9 * (1 + abs(hi))), (k, ns[k].op)


@pytest.mark.parametrize("law, least_proven", [("resolved", 0.80), (FD, 1.0)])
def test_formats_fit_their_bounds_and_many_are_proven(law, least_proven):
    """least_proven: the share of arithmetic nodes with interval-proven bounds."""
    p = plan(law)
    assert p.kept > 10000
    arith = [r for r, n in zip(p.ranges, p.nodes) if n.op not in ("const", "input", "output")]
    assert sum(r.proven for r in arith) >= least_proven * len(arith)
    for r, n in zip(p.ranges, p.nodes):
        if n.op not in ranges.BOOL_OPS and n.op != "output":
            assert r.bound * 2.0 ** r.frac < 2 ** 31, n


@pytest.mark.parametrize("law, least_kept", [("resolved", 3000), (FD, 1800)])
def test_no_saturation_on_fresh_task_samples_and_peaks_within_formats(law, least_kept):
    """The instrumented build, on in-domain inputs inside the task margins that range analysis never saw (for
    resolved_fd also consistent histories the analysis never saw)."""
    p, d = plan(law), dom(law)
    c = fx(law, instrument=True)
    c.instrument_reset()
    saturated = kept = 0
    for seed in (12345, 777, 4242):
        rng = np.random.default_rng(seed)
        inputs = ranges.consistent_history(p.nodes, ranges.sample_inputs(2500, rng, d), rng, d)
        mask = ranges.task_mask(p.nodes, ranges.evaluate_np(p.nodes, inputs), inputs, d)
        kept += int(mask.sum())
        for i in np.nonzero(mask)[0]:
            saturated += bool(step_sample(c, d, inputs, i)[3] & SAT)
    assert kept > least_kept
    counts = [c.node_saturations(k) for k in range(len(p.nodes))]
    assert saturated == 0 and sum(counts) == 0, [(k, p.nodes[k].op) for k, v in enumerate(counts) if v][:10]
    for k, r in enumerate(p.ranges):
        peak = c.node_peak(k)
        assert peak < 2 ** 31 - 1
        if r.proven and p.nodes[k].op not in ranges.BOOL_OPS:
            assert peak / 2.0 ** r.frac <= r.bound * 1.01 + 2.0 ** -r.frac * 64, (k, p.nodes[k].op)


def test_every_resolved_fd_node_is_proven_and_nothing_saturates_in_the_domain():
    """The difference feedforward has no unbounded terms: every node's bound comes from interval arithmetic over
    the declared domain, so no in-domain input saturates (here 1500 outside the task margins)."""
    p, d = plan(FD), dom(FD)
    assert all(r.proven for r in p.ranges)
    c = fx(FD)
    inputs = ranges.sample_inputs(1500, np.random.default_rng(99), d)
    assert not any(step_sample(c, d, inputs, i)[3] & SAT for i in range(1500))


def test_proven_bounds_hold_where_the_feedforward_saturates():
    """The intervals after a sampled node start from its saturation range: on in-domain samples outside the task
    margins (the exact feedforward saturates) every proven node still stays in its bound."""
    law = "resolved"
    p, d = plan(law), dom(law)
    c = fx(law, instrument=True)
    c.instrument_reset()
    inputs = ranges.sample_inputs(1500, np.random.default_rng(99), d)
    saturated = sum(bool(step_sample(c, d, inputs, i)[3] & SAT) for i in range(1500))
    assert saturated > 10  # the case this is about
    for k, r in enumerate(p.ranges):
        if r.proven and p.nodes[k].op not in ranges.BOOL_OPS:
            assert c.node_peak(k) / 2.0 ** r.frac <= r.bound * 1.01 + 2.0 ** -r.frac * 64, (k, p.nodes[k].op)


@pytest.mark.parametrize("law", FX_LAWS)
def test_results_read_only_by_coarser_sums_are_rounded_once(law):
    """A proven product or kernel result that only sums at coarser formats read is rounded straight to the finest of
    them (no second rounding, no conversion in the C); a sampled one keeps its format (the intervals after it start
    from its saturation range there)."""
    p = plan(law)
    src = controller.generate(law, "fx", JR2).files[f"rmc_{law}_fx.c"]
    moved = 0
    for k, (n, rs) in enumerate(zip(p.nodes, graph.readers(p.nodes))):
        if n.op not in ranges.ROUNDED_OPS or not rs or not all(p.nodes[c].op in ("add", "sub") for c in rs):
            continue
        finest = max(p.ranges[c].frac for c in rs)
        if p.ranges[k].proven:
            assert p.ranges[k].frac <= finest, k
            if p.ranges[k].frac == finest:
                moved += 1
                assert len(rs) > 1 or f"rmc_fx_cvt(v{k}," not in src, k  # read at its own format
    assert moved >= 50  # about 10 of resolved_fd's are there without the move


def test_a_sampled_result_keeps_its_format():
    ns = [graph.Node("input", input=(0, 0)), graph.Node("input", input=(0, 1)), graph.Node("mul", args=(0, 1)),
          graph.Node("add", args=(2, 0))]
    rs = [ranges.NodeRange(-1, 1, 1, 1, True, 30), ranges.NodeRange(-1, 1, 1, 1, True, 30),
          ranges.NodeRange(-1, 1, 1, 1, False, 29), ranges.NodeRange(-2, 2, 2, 2, True, 28)]
    assert [r.frac for r in ranges.at_consumers(ns, rs)] == [30, 30, 29, 28]
    rs[2] = ranges.NodeRange(-1, 1, 1, 1, True, 29)
    assert [r.frac for r in ranges.at_consumers(ns, rs)] == [30, 30, 28, 28]


def test_saturation_is_reported_and_counted_per_node():
    """In the domain but outside the task margins: heading rate 1e4 rad/s just above the hold speed."""
    c = fx(instrument=True)
    c.instrument_reset()
    rho = [0.5, 0.2, 0.55, math.pi, 0.0, 0.0]
    status = c.step([0] * 9, rho, [1.1e-3, 0, 0, 0, 0, 0], [0, 10.0, 0, 0, 0, 0])[3]
    counts = sum(c.node_saturations(k) for k in range(len(plan("resolved").nodes)))
    assert status & SAT and counts > 0


def _circle_step(t=1.0):
    rho, rd, rdd = T.SHAPES["circle"].sample(t)
    return los.resolve(JR2, rho, rd, rdd)[0], rho, rd, rdd


def test_history_jump_gives_the_clamped_feedforward():
    """resolved_fd outside the history margins: eta_d_prev 30 m away. With ff_count 2 each difference enters the
    feedforward clamped to the largest step of a tracking task, as in the reference: no saturation, the command
    equals the reference's; with ff_count 0 (no history: after init or a safe command) it is not used."""
    eta, rho, rd, rdd = _circle_step()
    eta = eta + 0.02
    for count in (2, 0):
        c = fx(FD, instrument=True)
        ref = contract.reference(FD, JR2)
        c.instrument_reset()
        stale = np.r_[eta[:2] + 30.0, eta[2:]]
        c.set_state("eta_d_prev", stale)
        c.set_state("ff_count", count)
        ref.eta_d_prev, ref.ff_count = stale, count
        xi, kappa, _, status = c.step(eta, rho, rd, rdd)
        xr = ref.step(eta, rho, rd, rdd)[0]
        counts = sum(c.node_saturations(k) for k in range(len(plan(FD).nodes)))
        assert not status & SAT and counts == 0
        assert np.abs(xi - xr).max() < c.ctrl.tolerance()["xi"].atol
        assert c.get_state("ff_count") == ref.ff_count == min(count + 1, 2)
        assert np.abs(history(c)[0] - ref.eta_d_prev).max() < 1e-6


def test_history_follows_the_reference_through_a_safe_command():
    """resolved_fd step by step beside the reference: the same ff_count every step (0 -> 1 -> 2, back to 0 on an
    unreachable target, history otherwise kept), the stored eta_d and difference within a few LSB, xi within the
    fx tolerance."""
    tr = T.SHAPES["eight"]
    c, ref = fx(FD), contract.reference(FD, JR2)
    lsb = 2.0 ** -c.ctrl.formats["d_prev"]
    counts = []
    for k in range(40):
        rho, rd, rdd = tr.sample(tr.t0 + k / laws.DEFAULT_RATE)
        if k in (20, 21):
            rho = np.r_[rho[:2], 1.45, rho[3:]]  # out of reach twice: safe command, history restarts
        eta = los.resolve(JR2, rho, rd, rdd)[0] + 0.01 if k < 20 or k > 21 else np.zeros(9)
        kept = history(c)
        xi, _, _, status = c.step(eta, rho, rd, rdd)
        xr, _, _, flags = ref.step(eta, rho, rd, rdd)
        assert status == flags and c.get_state("ff_count") == ref.ff_count, k
        counts.append(c.get_state("ff_count"))
        if flags & laws.FLAG_UNREACHABLE:
            assert c.get_state("ff_count") == 0 and all(np.array_equal(a, b) for a, b in zip(kept, history(c)))
            continue
        eta_d_prev, d_prev = history(c)
        assert np.abs(eta_d_prev - ref.eta_d_prev).max() < 16 * lsb and np.abs(d_prev - ref.d_prev).max() < 16 * lsb
        assert np.abs(xi - xr).max() < c.ctrl.tolerance()["xi"].atol, k
    assert counts[:3] == [1, 2, 2] and counts[20:24] == [0, 0, 1, 2]


# ---------------------------------------------------------------- status bits
def _history_kept(c, before):
    """resolved_fd after a safe command: ff_count 0, the stored history unchanged (nothing for resolved)."""
    if c.law.name != FD:
        return True
    return c.get_state("ff_count") == 0 and all(np.array_equal(a, b) for a, b in zip(before, history(c)))


@pytest.mark.parametrize("law", FX_LAWS)
def test_out_of_domain_is_clamped_flagged_and_safe(law):
    c = fx(law, psi_hold=0.4)
    eta, rho, rd, rdd = _circle_step()
    xi, kappa, eta_d, status = c.step(eta + 0.02, rho, rd, rdd)
    assert status == 0 and np.abs(xi).max() > 0.01
    psi = c.get_state("psi_hold")
    far = eta.copy()
    far[0] = 60.0  # outside the 50 m world
    before = history(c) if law == FD else None
    xi, kappa, eta_d, status = c.step(far, rho, rd, rdd)
    assert status & STATUS["OUT_OF_DOMAIN"]
    assert not xi.any() and not kappa.any() and eta_d[0] == pytest.approx(contract.WORLD, abs=1e-6)
    assert c.get_state("psi_hold") == psi and _history_kept(c, before)
    xi, _, _, status = c.step(eta, rho, [5.0] + list(rd[1:]), rdd)  # 5 m/s > 3 m/s
    assert status & STATUS["OUT_OF_DOMAIN"] and not xi.any()


@pytest.mark.parametrize("field, value", [("ff_count", 3), ("ff_count", -1), ("d_prev", 2 ** 31 - 1),
                                          ("eta_d_prev", -2 ** 31)])
def test_history_out_of_domain_is_clamped_flagged_and_safe(field, value):
    c = fx(FD)
    eta, rho, rd, rdd = _circle_step()
    raw = c.raw_state(field)
    raw[-1 if raw.size == 1 else 4] = value
    c.set_raw_state(field, raw)
    before = history(c)
    xi, kappa, _, status = c.step(eta + 0.02, rho, rd, rdd)
    assert status & STATUS["OUT_OF_DOMAIN"] and not xi.any() and not kappa.any()
    assert _history_kept(c, before)


@pytest.mark.parametrize("law", FX_LAWS)
def test_unreachable_and_held_match_the_reference_flags(law):
    c = fx(law)
    ref = contract.reference(law, JR2)
    rho = np.array([0.0, 0.0, 1.45, math.pi, 0.0, 0.0])  # far above the arm's reach
    out, r = c.step(np.zeros(9), rho, np.zeros(6), np.zeros(6)), ref.step(np.zeros(9), rho, np.zeros(6), np.zeros(6))
    assert out[3] & 1 and r[3] & 1 and not out[0].any()
    rho[2] = 0.55
    out, r = c.step(np.zeros(9), rho, np.zeros(6), np.zeros(6)), ref.step(np.zeros(9), rho, np.zeros(6), np.zeros(6))
    assert out[3] == r[3] and out[3] & los.FLAG_HEADING_HELD
    assert np.abs(out[0] - r[0]).max() < 1e-3


# ---------------------------------------------------------------- the domain covers the paper's trajectories
@pytest.mark.parametrize("name", list(T.SHAPE_NAMES))
def test_domain_and_task_margins_cover_the_trajectories(name):
    tr = T.SHAPES[name]
    t = np.linspace(tr.t0, tr.t_end, 2001)
    rho, rd, rdd = tr.sample(t)
    d = dom("resolved")
    for arr, field in ((rho, "rho_d"), (rd, "rho_dot_d"), (rdd, "rho_ddot_d")):
        for i, (lo, hi) in enumerate(d.field_intervals(field)):
            assert lo <= arr[:, i].min() and arr[:, i].max() <= hi, (field, i)
    rate = np.abs(rd[:, 0] * rdd[:, 1] - rd[:, 1] * rdd[:, 0]) / (rd[:, 0] ** 2 + rd[:, 1] ** 2)
    assert rate.max() <= domain.HEADING_RATE_MAX
    f = los.resolve_function(JR2).map(len(t))
    eta_d = np.asarray(f(rho.T, rd.T, rdd.T, 0.0, 0.0, np.array(los.DEFAULT_BRANCH, float))[0]).T
    assert np.abs(np.sin(eta_d[:, 7])).min() >= domain.SINGULAR_MARGIN
    assert np.abs(np.sin(eta_d[:, 5])).min() >= domain.SINGULAR_MARGIN
    assert np.abs(eta_d[:, :2]).max() <= contract.WORLD
    # resolved_fd: what the step stores at the control rate lies in the history domain and margins
    h = 1.0 / laws.DEFAULT_RATE
    t = np.arange(tr.t0, tr.t_end, h)
    rho, rd, rdd = tr.sample(t)
    f = los.resolve_function(JR2).map(len(t))
    eta_d = np.asarray(f(rho.T, rd.T, rdd.T, 0.0, 0.0, np.array(los.DEFAULT_BRANCH, float))[0]).T
    for i, (lo, hi) in enumerate(dom(FD).field_intervals("eta_d_prev")):
        assert lo <= eta_d[:, i].min() and eta_d[:, i].max() <= hi, i
    diff = np.diff(eta_d, axis=0)
    diff[:, 2:] = np.angle(np.exp(1j * diff[:, 2:]))
    assert np.all(np.abs(diff).max(axis=0) <= np.array(dom(FD).history_step()))


# ---------------------------------------------------------------- accuracy in the loop
def check_figures(res):
    for key, tol in SIL_FX.items():
        assert res[key] <= tol, (key, res)


@pytest.mark.parametrize("law", FX_LAWS)
@pytest.mark.parametrize("ideal", [False, True])
@pytest.mark.parametrize("name", list(T.SHAPE_NAMES) + ["csv"])
def test_fixed_in_the_loop_full(name, ideal, law, tmp_path):
    if name == "csv":
        T.write_csv(tmp_path / "eight.csv", T.SHAPES["eight"], n=120)
        tr = T.load_csv(tmp_path / "eight.csv")
    else:
        tr = T.SHAPES[name]
    check_figures(sil.run(JR2, law, "fx", tr, ideal=ideal))


@pytest.mark.parametrize("law", FX_LAWS)
def test_rmc_sil_variant_fixed_json(law):
    r = subprocess.run([sys.executable, "-m", "rmc", "sil", "--variant", "fixed", "--law", law, "--trajectory", "circle",
                        "--ideal", "--json"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["variant"] == "fx" and res["law"] == law and res["steps"] == 6000 and res["ideal"] is True
    check_figures(res)
    assert res["max_abs_diff_xi"] < 1e-3


def test_exact_wrist_singularity_reports_a_fault_or_the_safe_command():
    """Outside the task margins: at the exact wrist singularity the reference's feedforward is NaN (it stops with
    NONFINITE_RESULT). The fixed-point step must not return a command as if nothing happened: either its acos
    derivative saturates and says so, or the rounding of the q5 acos argument (exactly +-1 here, on the reachability
    test's threshold) makes it unreachable, and the step returns the safe command. q6 and q4 are not determined
    there, so eta_d is not compared."""
    from test_ccontroller import wrist_singular_sample
    b = (-1, 1, 1)
    rho, rd, rdd = wrist_singular_sample()
    eta = los.resolve(JR2, rho, rd, rdd, branch=b, q6_seed=0.3)[0]
    ref = laws.ResolvedController(JR2, branch=b, q6_seed=0.3).step(eta, rho, rd, rdd)
    assert ref[3] & laws.FLAG_NONFINITE_RESULT
    c = fx(branch=b, q6_seed=0.3)
    xi, kappa, eta_d, status = c.step(eta, rho, rd, rdd)
    assert status & (SAT | contract.SAFE_BITS)
    if status & contract.SAFE_BITS:
        safe = contract.safe_command(c.law, {"eta": eta})
        assert np.array_equal(xi, safe["xi"]) and np.array_equal(kappa, safe["kappa"])
        return
    assert np.all(np.abs(xi) < 2.0 ** (31 - c.ctrl.formats["xi"]))
    eta_d_ref = los.resolve(JR2, rho, rd, rdd, branch=b, q6_seed=0.3)[0]
    assert np.allclose(eta_d[:3], eta_d_ref[:3], atol=1e-6)  # the base target does not depend on the wrist


@pytest.mark.parametrize("law", FX_LAWS)
def test_portable_and_assembly_products_give_the_same_step(law):
    """The generated step built with the host's 64-bit product and GCC's signed shifts and conversions, and with
    the portable C99 forms (the ARMv6-M C product; -O2, -Os, not inlined) gives the same fuzz digest: every
    output, status and state word equal."""
    ctrl = controller.generate(law, "fx", JR2)
    ref, rc, err = ctools.fuzz(ctrl, 3000, 13)
    assert rc == 0, err
    for tag, flags in (("_pm", ["-O2", "-DRMC_FX_PORTABLE_ARITH"]), ("_pm_os", ["-Os", "-DRMC_FX_PORTABLE_ARITH"]),
                       ("_pm_inl", ["-O2", "-DRMC_FX_PORTABLE_ARITH", "-DRMC_FX_NO_FORCE_INLINE"])):
        got, rc, err = ctools.fuzz(ctrl, 3000, 13, flags, tag)
        assert rc == 0, (tag, err)
        assert got["digest"] == ref["digest"], tag
