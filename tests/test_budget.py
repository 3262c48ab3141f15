"""The fixed-point error budget (codegen/budget.py, codegen/arith.py): its sensitivities against CasADi's
Jacobian, its predicted bounds against the C on fresh samples, and what the arithmetic tiers may and may not do."""
import dataclasses

import casadi as ca
import numpy as np
import pytest

from conftest import JR2, PRESETS
from rmc.codegen import arith, budget, controller, fixed, ranges
from rmc.codegen.controller import Controller
from rmc.host import budgetcheck, ccontroller
from rmc.model import resolve as los
from rmc.model import trajectories as T
from rmc.model.contract import STATUS
from rmc.model.ops import CasadiOps, wrap

FX_LAWS = list(fixed.fixed_laws())

CA_OPS = {
    "assign": lambda a: a, "neg": lambda a: -a, "sq": lambda a: a * a, "twice": lambda a: 2 * a, "sqrt": ca.sqrt,
    "sin": ca.sin, "cos": ca.cos, "asin": ca.asin, "acos": ca.acos, "fabs": ca.fabs, "ceil": ca.ceil,
    "wrap": lambda a: wrap(CasadiOps, a), "not": lambda a: ca.logic_not(a), "add": lambda a, b: a + b,
    "sub": lambda a, b: a - b, "mul": lambda a, b: a * b, "div": lambda a, b: a / b, "atan2": ca.atan2,
    "fmin": ca.fmin, "fmax": ca.fmax, "lt": lambda a, b: a < b, "le": lambda a, b: a <= b,
    "eq": lambda a, b: a == b, "ne": lambda a, b: a != b, "and": ca.logic_and, "or": ca.logic_or,
    "if_else_zero": lambda c, a: ca.if_else(c, a, 0),
}


def casadi_jacobian(p, rows):
    """d row / d perturbation of every node, from the graph rebuilt in CasADi with a perturbation per node."""
    ns, dom = p.nodes, p.dom
    syms = [ca.SX.sym(name, len(iv)) for name, iv in zip(dom.names, dom.intervals)]
    P = ca.SX.sym("p", len(ns))
    val = [None] * len(ns)
    for k, n in enumerate(ns):
        if n.op == "input":
            val[k] = syms[n.input[0]][n.input[1]] + P[k]
        elif n.op == "const":
            val[k] = ca.SX(n.value)
        elif n.op == "output":
            val[k] = val[n.args[0]]
        else:
            x = CA_OPS[n.op](*(val[j] for j in n.args))
            val[k] = x if n.op in ranges.BOOL_OPS else x + P[k]
    J = ca.jacobian(ca.vertcat(*[val[k] for k in rows]), P)
    return ca.Function("J", syms + [P], [ca.densify(J)])


@pytest.mark.parametrize("law", FX_LAWS)
def test_reverse_mode_sensitivities_equal_casadi_jacobian(law):
    p = fixed.plan(law, JR2)
    rows = [r.node for r in p.budget.rows if r.kind == "out"][::3]
    values = budget.task_values(p.nodes, p.dom, n_samples=40, seed=3)
    A = budget.sensitivities(p.nodes, values, rows)
    J = casadi_jacobian(p, rows)
    inputs = {k: n.input for k, n in enumerate(p.nodes) if n.op == "input"}
    # the CasADi graph perturbs every node but constants, outputs and comparisons (exact: no rounding to carry)
    perturbed = np.array([n.op not in ("const", "output") and n.op not in ranges.BOOL_OPS for n in p.nodes])
    for s in range(0, 40, 7):
        args = [np.zeros(len(iv)) for iv in p.dom.intervals]
        for k, (i, e) in inputs.items():
            args[i][e] = values[k][s]
        want = np.abs(np.asarray(J(*args, np.zeros(len(p.nodes)))))
        have = A[:, :, s]
        keep = np.isfinite(want) & perturbed[None, :]
        assert np.allclose(have[keep], want[keep], rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("law", FX_LAWS)
def test_no_output_error_exceeds_its_predicted_bound_on_fresh_samples(law):
    """10,000 in-domain samples from a seed neither the range analysis nor the budget used: every eta_d, xi and
    next-state element within its predicted bound (limited commands within the limiter's propagated bound); a
    status that differs from the reference's only where a comparison's operands were within their predicted
    errors of each other."""
    checks, compared, (flips, unexplained) = budgetcheck.check(law, JR2, 10000)
    assert compared >= 9900
    assert unexplained == 0 and flips <= 20
    over = [c for c in checks if not c.within]
    assert not over, over


@pytest.mark.slow
@pytest.mark.parametrize("robot", [r for r in PRESETS if r != "jr2"])
def test_presets_keep_their_predicted_bounds(robot):
    from rmc.model import robot as robots
    checks, compared, (flips, unexplained) = budgetcheck.check("resolved_fd", robots.load(robot), 10000)
    assert compared >= 9900 and unexplained == 0
    assert all(c.within for c in checks), [c for c in checks if not c.within]


def _sensitivities(p):
    """(Graph, A, B) of a plan's budget, as plan_budget computes them."""
    values = budget.task_values(p.nodes, p.dom)
    scale = budget.limiter_scale(p.law, p.robot, p.law.function(p.robot), p.nodes, values)
    history, cut = budget.history_cut(p.nodes, p.dom, [r for r in p.budget.rows if r.kind == "next"])
    A, B = budget.budget_sensitivities(p.nodes, values, list(p.budget.rows), history, cut, scale, p.law)
    return arith.Graph(p.nodes, p.ranges), A, B


@pytest.mark.parametrize("law", FX_LAWS)
def test_allocation_meets_every_target_it_can(law):
    """At every sample every row meets its budget, or FLOOR_FACTOR times that sample's floor where the floor is
    over the budget, or sits at its floor; the plan reports the worst sample; a looser budget never costs more."""
    p = fixed.plan(law, JR2)
    b = p.budget
    g, A, B = _sensitivities(p)
    opts, pick, P, F = budget.allocate(g, list(b.rows), B, p.formats())
    target = np.maximum(np.array([r.budget for r in b.rows])[:, None], budget.FLOOR_FACTOR * F)
    ok = (P <= target * (1 + 1e-9)) | (P <= F * (1 + 1e-6))
    assert ok.all(), [(b.rows[r].name, P[r, s], F[r, s]) for r, s in zip(*np.nonzero(~ok))][:5]
    assert np.allclose(P.max(axis=1), b.budgeted) and np.allclose(F.max(axis=1), b.floor)
    chosen = [os[i] if os else None for os, i in zip(opts, pick)]
    assert np.allclose(budget.predict(g, list(b.rows), A, chosen, p.formats()), b.predicted)
    rows = [dataclasses.replace(r, budget=r.budget * 10) for r in b.rows]
    opts, pick, _, _ = budget.allocate(g, rows, B, p.formats())
    assert sum(os[i].cost for os, i in zip(opts, pick) if os) <= b.cost


def test_allocation_keeps_no_spare_upgrade():
    """No node can step back one Option with every row still within its target (or no worse where it was stuck)."""
    p = fixed.plan("resolved_fd", JR2)
    b = p.budget
    g, _, B = _sensitivities(p)
    opts, pick, P, F = budget.allocate(g, list(b.rows), B, p.formats())
    target = np.maximum(np.maximum(np.array([r.budget for r in b.rows])[:, None], budget.FLOOR_FACTOR * F), P)
    stepped = [k for k in range(len(opts)) if pick[k] > 0]
    assert len(stepped) > 50
    for k in stepped:
        trial = P + budget._effect(B, budget._delta(opts[k][pick[k]], opts[k][pick[k] - 1]))
        assert not np.all(trial <= target * (1 + 1e-9)), (k, opts[k][pick[k]].tier)


def test_unchecked_forms_only_where_proven():
    """An unchecked sum where the node's proven interval fits its format; an unchecked shift where the operand's
    does; the 3-MULS product only at shifts where its result cannot leave int32."""
    for law in FX_LAWS:
        p = fixed.plan(law, JR2)
        g = arith.Graph(p.nodes, p.ranges)
        for k, o in enumerate(p.chosen):
            if o is None or o.emit is None or o.tier.startswith("rmc_fx_sincos"):  # a kernel call
                continue
            expr = o.emit(fixed._namer(p.nodes, g.fr))
            if o.tier == "add32":
                assert g.fits(k, g.fr[k]) and "32s" not in expr, (k, expr)
            if o.tier in ("mul3", "mul3s"):
                n = p.nodes[k]
                a = (n.args[0], n.args[0]) if n.op == "sq" else n.args
                f_in = [g.fr[j] for j in a]
                if o.tier == "mul3s":  # operands shifted up, each proven to fit where it lands
                    f_in = list(arith.widened(g, k))
                    assert f_in != [g.fr[j] for j in a] and all(g.shift_proven(j, f) for j, f in zip(a, f_in)), k
                    assert all(f"rmc_fx_shl(v{j}, {f - g.fr[j]}u)" in expr for j, f in zip(a, f_in) if f > g.fr[j])
                s = sum(f_in) - g.fr[k]
                assert s >= 32 or (s >= 32 - arith.MUL3_MAX_SHIFT and g.fits(k, g.fr[k])), (k, s)
            if o.tier == "mul64" and "rmc_fx_mul_fit(" in expr:  # no saturation check: the result proven to fit
                assert g.fits(k, g.fr[k]), k


def _with_clamps_at_q31(p):
    """The plan with every clamp to [-1, 1] (fmin/fmax against a constant, the acos arguments) at Q31."""
    rs = list(p.ranges)
    for k, n in enumerate(p.nodes):
        if n.op in ("fmin", "fmax") and any(p.nodes[j].op == "const" for j in n.args) and \
                -1 <= rs[k].lo and rs[k].hi <= 1:
            rs[k] = dataclasses.replace(rs[k], frac=31)
    b, chosen = budget.plan_budget(p.law, p.robot, p.dom, p.nodes, rs, p.out_frac)
    return dataclasses.replace(p, ranges=rs, budget=b, chosen=chosen)


def test_clamp_against_one_at_q31_does_not_saturate():
    """A clamp's constant 1 at Q31 is the largest int32 (1 - 2^-31), not a saturating conversion of 1 at Q30:
    with the clamps moved to Q31 a normal step reports no saturation."""
    p = _with_clamps_at_q31(fixed.plan("resolved_fd", JR2))
    assert any(p.ranges[k].frac == 31 for k, n in enumerate(p.nodes) if n.op in ("fmin", "fmax"))
    files = fixed.generate_plan(p)
    files.update(fixed.runtime_files(p))
    ctrl = Controller(p.law, fixed.FX, JR2, files, p.formats())
    c = ccontroller.CController(ctrl)
    for t in (0.5, 1.0, 2.0):
        rho, rd, rdd = T.SHAPES["circle"].sample(t)
        status = c.step(los.resolve(JR2, rho, rd, rdd)[0], rho, rd, rdd)[3]
        assert not status & STATUS["SATURATED"], status


def test_generated_step_does_what_the_plan_says():
    """The tiers the budget chose are the ones the C calls: the straight-line statements and the size builds'
    table alike."""
    p = fixed.plan("resolved_fd", JR2)
    src = "\n".join(fixed.node_statements(p))
    counts = {t: sum(1 for o in p.chosen if o is not None and o.tier == t) for t in ("mul3", "mul3s", "mul64")}
    assert counts["mul3s"] > 0
    assert src.count("rmc_fx_mul3(") == counts["mul3"] + counts["mul3s"]
    assert src.count("rmc_fx_mul(") + src.count("rmc_fx_mul_fit(") == counts["mul64"]
    t, _ = fixed.step_table(p)
    ops = [shape[1] for shape, _ in t.opcodes if shape[0] == "call"]
    assert sum(n for name, n in t.calls().items() if name == "rmc_fx_mul3") == counts["mul3"] + counts["mul3s"]
    assert t.calls()["rmc_fx_mul"] + t.calls()["rmc_fx_mul_fit"] == counts["mul64"] and "rmc_fx_mul3" in ops


def test_cli_budget_reaches_the_generator(tmp_path):
    """rmc codegen --budget: the folder's error budget is the one asked for, and a looser one costs no more."""
    import json
    import subprocess
    import sys
    out = {}
    for name, budget_arg in (("default", []), ("loose", ["--budget", "joint=1e-3,xi=1e-2"])):
        r = subprocess.run([sys.executable, "-m", "rmc", "codegen", "--variant", "fx", "--law", "resolved_fd",
                            "--out", str(tmp_path / name), "--json"] + budget_arg, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        out[name] = json.loads(r.stdout)["error_budget"]["outputs"]
    assert out["loose"]["eta_d joints"]["budget"] == 1e-3 and out["loose"]["xi"]["budget"] == 1e-2
    assert out["default"]["eta_d joints"]["budget"] == 2e-5
    loose = fixed.plan("resolved_fd", JR2, (("joint", 1e-3), ("xi", 1e-2)))
    assert loose.budget.cost <= fixed.plan("resolved_fd", JR2).budget.cost


@pytest.mark.parametrize("arg, word", [("joint=-1", "positive"), ("speed=1", "KIND"), ("xi=abc", "not a number")])
def test_cli_bad_budget_exits_2_naming_it(tmp_path, arg, word):
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "rmc", "codegen", "--variant", "fx", "--out", str(tmp_path / "x"),
                        "--budget", arg], capture_output=True, text=True)
    assert r.returncode == 2 and "--budget" in r.stderr and word in r.stderr
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("law", FX_LAWS)
def test_only_the_history_differences_are_cut(law):
    """resolved_fd's history (eta_d_prev) is found as the nine differences wrap(eta_d - eta_d_prev) and only their
    edges into eta_d are cut; the budgeted part never exceeds the whole step's bound, and the rows that do not see
    the differences (eta_d) are budgeted whole; a law without history is budgeted whole everywhere."""
    p = fixed.plan(law, JR2)
    b, ns = p.budget, p.nodes
    nexts = [r for r in b.rows if r.kind == "next"]
    history, cut = budget.history_cut(ns, p.dom, nexts)
    if "eta_d_prev" not in p.dom.names:
        assert not history and not cut and np.allclose(b.budgeted, b.predicted)
        return
    assert set(history) == {("eta_d_prev", i) for i in range(9)}
    source = {r.element: ns[r.node].args[0] for r in nexts if r.field == "eta_d_prev"}
    assert cut == {(k, source[i]) for (_, i), subs in history.items() for k in subs}
    assert all(ns[k].op == "sub" and ns[k].args[0] == j for k, j in cut)
    for r, part, whole in zip(b.rows, b.budgeted, b.predicted):
        assert part <= whole * (1 + 1e-6)
        if r.field == "eta_d":
            assert part == pytest.approx(whole, rel=1e-5)  # float32 sums in another order
    xi = [part / whole for r, part, whole in zip(b.rows, b.budgeted, b.predicted) if r.field == "xi"]
    assert min(xi) < 1 - 1e-3  # the cut takes the feedforward's spikes out of xi's budgeted part
