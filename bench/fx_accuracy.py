"""Fixed-point accuracy report: runtime functions against libm, then per fixed-point law the whole step against
its double reference in the loop (four shapes and a CSV, default disturbance and --ideal), the 1,000,000-input
sanitizer fuzz, range-analysis statistics, op counts and Cortex-M0+ code size. Writes the `fixed_point` results
section."""
import collections
import json
import pathlib
import re
import tempfile
import time

import numpy as np

from bench.results import machine, write_section
from rmc.codegen import budget, controller, domain, fixed, graph, ranges, readme
from rmc.host import budgetcheck, ccontroller, ctools, sil
from rmc.model import contract
from rmc.model import robot as robots
from rmc.model import trajectories as T
from rmc.model.contract import STATUS

ROBOT = robots.default()


def _plain(x):
    return x.item() if isinstance(x, np.generic) else str(x)


def op_counts(law):
    p = fixed.plan(law, ROBOT)
    src = graph.op_histogram(graph.nodes(contract.law(law).function(ROBOT)))
    text = "\n".join(fixed.node_statements(p))  # the straight-line step (the size builds' table makes the same calls)
    calls = collections.Counter(re.findall(r"rmc_fx_(mul|div|sincos|atan2|acos|asin|sqrt|add|sub|cvt)\(", text))
    return {"graph_ops": src, "fixed_graph_ops": graph.op_histogram(p.nodes), "c_calls": dict(sorted(calls.items()))}


def ranges_summary(law):
    p = fixed.plan(law, ROBOT)
    arith = [(n, r) for n, r in zip(p.nodes, p.ranges) if n.op not in ("const", "input", "output")
             and n.op not in ranges.BOOL_OPS]
    return {"nodes": len(p.nodes), "arithmetic_nodes": len(arith), "proven": sum(r.proven for _, r in arith),
            "sampled": sum(not r.proven for _, r in arith), "task_samples": p.kept, "output_frac_bits": p.out_frac}


def fresh_task_samples(law, seeds=range(100, 110), m=3000):
    """In-domain task samples the range analysis never saw, through the instrumented build: (count, saturated)."""
    p, d = fixed.plan(law, ROBOT), domain.of(law, ROBOT)
    c = ccontroller.controller(law, "fx", ROBOT, instrument=True)
    total = saturated = 0
    for seed in seeds:
        rng = np.random.default_rng(seed)
        inputs = ranges.consistent_history(p.nodes, ranges.sample_inputs(m, rng, d), rng, d)
        mask = ranges.task_mask(p.nodes, ranges.evaluate_np(p.nodes, inputs), inputs, d)
        for i in np.nonzero(mask)[0]:
            given = {name: x[i] for name, x in zip(d.names, inputs)}
            for fl in c.law.state:
                c.set_state(fl.name, given[fl.name] if fl.size else given[fl.name][0])
            status = c.step(*[given[fl.name] for fl in c.law.inputs])[3]
            total += 1
            saturated += bool(status & STATUS["SATURATED"])
    return total, saturated


def loops(law):
    rows = []
    with tempfile.TemporaryDirectory() as d:
        T.write_csv(f"{d}/eight.csv", T.SHAPES["eight"], n=120)
        trajs = [T.SHAPES[n] for n in T.SHAPE_NAMES] + [T.load_csv(f"{d}/eight.csv")]
        for tr in trajs:
            for ideal in (False, True):
                rows.append(sil.run(ROBOT, law, "fx", tr, ideal=ideal))
    return rows


def budget_report(law):
    """(markdown lines, data): the error budget per output and the check on fresh in-domain samples."""
    b = fixed.plan(law, ROBOT).budget
    checks, compared, (flips, unexplained) = budgetcheck.check(law, ROBOT)
    worst = {}
    for r, c in zip([r for r in b.rows if r.kind != "compare"], checks):
        w = worst.setdefault(budget.group(r), [0.0, 0.0])
        w[0], w[1] = max(w[0], c.worst), max(w[1], c.worst_ratio)
    md = [f"#### Error budget ({law})", "",
          f"Predicted bound: {budget.METHOD}; {b.samples} samples. Check: {compared} fresh in-domain task samples "
          f"(seed {budgetcheck.FRESH_SEED}, which the generator never sees), the C at the integer inputs against the "
          f"law's Function at the values they represent; status flips {flips}, of them unexplained by a comparison "
          f"within its operands' budget {unexplained}.", "",
          "| output | budget | budgeted part | floor | met | predicted bound (whole step) | worst error on fresh samples "
          "| worst / bound |", "|---|---:|---:|---:|---|---:|---:|---:|"]
    rows = []
    for name, g in b.summary().items():
        w = worst.get(name, [float("nan")] * 2)
        md.append(f"| {name} | {readme.budget_text(g['budget'])} | {g['budgeted']:.2g} | {g['floor']:.2g} | "
                  f"{'yes' if g['met'] else 'no'} | {g['predicted']:.2g} | {w[0]:.2g} | {w[1]:.2f} |")
        rows.append(dict(g, output=name, worst=w[0], worst_ratio=w[1]))
    md += ["", f"Every output within its predicted bound: {'yes' if all(c.within for c in checks) else 'NO'}.", ""]
    return md, {"rows": rows, "compared": compared, "flips": flips, "unexplained_flips": unexplained,
                "all_within": all(c.within for c in checks), "cost_model_cycles": b.cost}


def law_report(law):
    """(markdown lines, data) of one fixed-point law."""
    ctrl = controller.generate(law, "fx", ROBOT)
    fuzz, frc, ferr = ctools.fuzz(ctrl, 1000000, 2026)
    tfuzz, tfrc, _ = ctools.fuzz(ctrl, 1000000, 2026, ctools.SANITIZE + ["-DRMC_FX_TABLE_STEP=1"], "_table")
    same = bool(fuzz and tfuzz and fuzz["digest"] == tfuzz["digest"])
    sizes = {}
    if ctools.have_arm():
        with tempfile.TemporaryDirectory() as d:
            for opt in ("-O2", "-Os"):
                sizes[opt] = ctools.sizes(ctools.objects(ctrl, pathlib.Path(d) / opt, ctools.STRICT + [opt],
                                                         cc=ctools.M0PLUS))
    rows = loops(law)
    ops, rng = op_counts(law), ranges_summary(law)
    rng["fresh_task_samples"], rng["fresh_task_saturated"] = fresh_task_samples(law)
    md = [f"### Law {law} ({ctrl.prefix}: {ctrl.law.title}): whole step against its double reference (closed loop "
          "and replay, full trajectories)", "",
           "| trajectory | ideal | max joint target err (rad) | max heading target err (rad) | max base target err (m)"
           " | max abs diff xi | pos RMS diff (mm) | orient RMS diff (rad) | saturations |",
           "|---|---|---|---|---|---|---|---|---|"]
    md += [f"| {r['trajectory']} | {r['ideal']} | {r['max_joint_target_err_rad']:.3g} | "
           f"{r['max_heading_target_err_rad']:.3g} | {r['max_base_target_err_m']:.3g} | {r['max_abs_diff_xi']:.3g} | "
           f"{r['pos_rms_diff_mm']:.3g} | {r['orient_rms_diff_rad']:.3g} | {r['saturations']} |" for r in rows]
    md += ["", "Targets: joint target err <= 1e-4 rad, pos RMS diff <= 0.1 mm, orientation RMS diff <= 1e-3 rad, "
           "saturations = 0.", "",
           "The error budget below predicts a bound per output; these whole-step figures are measured.", "",
           f"#### Range analysis ({law})", "",
           f"{rng['arithmetic_nodes']} arithmetic nodes: {rng['proven']} with interval-arithmetic bounds (proven on "
           "the whole declared domain, given the saturation range of sampled nodes upstream), "
           f"{rng['sampled']} with sampled bounds over {rng['task_samples']} in-domain "
           f"task samples (guarded by saturation + RMC_STATUS_SATURATED). Output formats (fraction bits): "
           f"{rng['output_frac_bits']}. Check on {rng['fresh_task_samples']} fresh task samples (other seeds): "
           f"{rng['fresh_task_saturated']} saturated.", "",
           f"#### Fuzz ({law}; ASan + UBSan, -fno-sanitize-recover=all)", "",
           f"{fuzz['inputs'] if fuzz else 'FAILED'} inputs (host/fuzz.py, written from the contract), exit status "
           f"{frc}, failed checks {fuzz['failed_checks'] if fuzz else '-'}; safe commands "
           f"{fuzz and fuzz['safe']}, normal steps {fuzz and fuzz['normal']} (of them limited "
           f"{fuzz and fuzz['limited']}), chained steps {fuzz and fuzz['chained']}.", "",
           f"The same inputs through the table step of size builds (-DRMC_FX_TABLE_STEP=1, same sanitizers): exit "
           f"status {tfrc}, failed checks {tfuzz['failed_checks'] if tfuzz else '-'}; every output, status and state "
           f"word equal to the straight-line step's (digest): {'yes' if same else 'NO'}.", "",
           f"#### Op counts and code size ({law})", "",
           f"Graph: {ops['graph_ops']}.", "", f"Fixed-point graph (divisions by constants as products, shared "
           f"denominators inverted once): {ops['fixed_graph_ops']}.", "",
           f"Runtime calls in the generated step's node statements: {ops['c_calls']}.", ""]
    if sizes:
        md += ["Cortex-M0+ object sizes (bytes of text; arm-none-eabi-gcc -mcpu=cortex-m0plus -mthumb): " +
               "; ".join(f"{opt}: " + ", ".join(f"{k} {v['text']}" for k, v in s.items()) for opt, s in sizes.items())
               + ".", ""]
    budget_md, budget_data = budget_report(law)
    md += budget_md
    return md, {"loops": rows, "fuzz": fuzz, "fuzz_exit": frc, "table_fuzz": tfuzz, "table_fuzz_exit": tfrc,
                "table_fuzz_same_digest": same, "ranges": rng, "ops": ops, "m0plus_sizes": sizes,
                "error_budget": budget_data}


def main():
    t0 = time.time()
    runtime, rc, _ = ctools.runtime_check(1000000)
    md = ["## Fixed-point steps", "", f"Machine: {machine()}; robot {ROBOT.name}.", "",
          "### Runtime functions (host check against libm, whole input range and edges)", "",
          "| function | worst error | unit | stated bound | inputs |", "|---|---|---|---|---|"]
    md += [f"| {r['name']} | {r['max_err']:.3g} | {r['unit']} | {r['bound']:.3g} | {r['n']} |" for r in runtime]
    md.append("")
    data = {"runtime": runtime, "runtime_exit": rc, "machine": machine()}
    for law in fixed.fixed_laws():
        lines, data[law] = law_report(law)
        md += lines
    md.append(f"Benchmark time {time.time() - t0:.0f} s.")
    write_section("fixed_point", "\n".join(md), json.loads(json.dumps(data, default=_plain)))
    print("\n".join(md))


if __name__ == "__main__":
    main()
