"""Benchmark: Monte-Carlo studies and the speed of the closed loop.

1. Speed, side by side in one process: the Python closed loop (rmc.sim.loop.simulate with the Python reference) for
   one run; the same run with the C loop (generated step and plant in C, host/closedloop.py); a batch of 1000
   Monte-Carlo runs of it (threads over the cores). Goals: the C run at least 10x faster than the Python run; the
   1000-run batch at most 30 times one C run.
2. The gain sweep (eight, resolved law, gains 2 to 12) under both plants, RUNS_SWEEP runs per gain on the same
   seeds: mean position and orientation RMS with 95 % intervals, the optimum and its paired comparison with the
   neighbouring gains. Figures in results/montecarlo/.
3. Table 2 under both plants, RUNS_TABLE runs per cell, and the paired resolved - pinv differences, set beside the
   paper's split (its resolved law worse in position, 2 to 4 times better in orientation).
"""
import time

import numpy as np

from bench.results import RESULTS, git_revision, machine, write_section
from rmc.host import closedloop, montecarlo as mc, plots, table2
from rmc.model import robot as robots
from rmc.model import trajectories as T
from rmc.sim import loop, plantspec
from rmc.cmd_sim import sweep_markdown

ROBOT = robots.default()
GAINS = [float(g) for g in range(2, 13)]
RUNS_SWEEP = 40
RUNS_TABLE = 20
BATCH = 1000
SPEEDUP_GOAL = 10.0
BATCH_RATIO_GOAL = 30.0
OUT = RESULTS / "montecarlo"


def best_of(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def speed():
    tr = T.SHAPES["eight"]
    job = mc.Job(ROBOT, "resolved", tr)
    mc.run(job, [0], workers=1)  # build (cached) and warm

    def python_run():
        loop.simulate(ROBOT, loop.make_controller(ROBOT, "resolved", None, tr), tr, seed=0)

    def c_run():
        closedloop.Engine(ROBOT, "resolved", tr).run([0])
    python_run()
    t_py = best_of(python_run, 2)
    t_c = best_of(c_run, 5)
    seeds = mc.run_seeds(0, BATCH)
    t0, cpu0 = time.perf_counter(), time.process_time()
    summaries = mc.run(mc.Job(ROBOT, "resolved", tr), seeds)
    t_batch, cpu_batch = time.perf_counter() - t0, time.process_time() - cpu0
    return {"python_run_s": t_py, "c_run_s": t_c, "speedup": t_py / t_c, "batch_runs": BATCH,
            "batch_s": t_batch, "batch_cpu_s": cpu_batch, "batch_over_c_run": t_batch / t_c,
            "batch_per_run_ms": 1e3 * t_batch / BATCH,
            "workers": mc.workers_default(), "batch_unstable": sum(s["unstable"] for s in summaries)}


def sweeps():
    tr = T.SHAPES["eight"]
    seeds = mc.run_seeds(0, RUNS_SWEEP)
    out = {}
    for name in ("realistic", "kinematic"):
        spec = plantspec.profile(name)
        by_gain = {g: mc.run(mc.Job(ROBOT, "resolved", tr, spec, (("k1", g),)), seeds) for g in GAINS}
        data = {"plant": name, "runs": RUNS_SWEEP, **mc.sweep_rows(by_gain)}
        OUT.mkdir(parents=True, exist_ok=True)
        fig = plots.sweep_intervals_figure(data, OUT / f"sweep_{name}.png",
                                           f"Gain sweep, resolved law, eight, {name} plant, {RUNS_SWEEP} runs per gain")
        data["figure"] = str(fig.relative_to(RESULTS.parent))
        out[name] = data
    return out


def tables():
    seeds = mc.run_seeds(0, RUNS_TABLE)
    return {name: table2.table_mc(table2.run_all_mc(ROBOT, seeds, plantspec.profile(name)))
            for name in ("kinematic", "realistic")}


def split_vs_paper(tab):
    """Per shape: resolved / pinv ratio of the mean position and orientation RMS, ours and the paper's."""
    rows = []
    for k, shape in enumerate(table2.SHAPES):
        ours = {law: tab["norms"][law][shape] for law in table2.LAWS}
        paper = {law: (np.linalg.norm([table2.PAPER[law][f"{a}_rms"][k] for a in "xyz"]),
                       np.linalg.norm([table2.PAPER[law][f"{a}_rms"][k] for a in ("alpha", "beta", "gamma")]))
                 for law in table2.LAWS}
        pd = tab["paired_resolved_minus_pinv"][shape]
        rows.append({"shape": shape,
                     "pos_ratio": ours["resolved"]["pos_rms_mm"]["mean"] / ours["pinv"]["pos_rms_mm"]["mean"],
                     "orient_ratio": (ours["resolved"]["orient_rms_rad"]["mean"]
                                      / ours["pinv"]["orient_rms_rad"]["mean"]),
                     "paper_pos_ratio": paper["resolved"][0] / paper["pinv"][0],
                     "paper_orient_ratio": paper["resolved"][1] / paper["pinv"][1],
                     "pos_diff": pd["pos_rms_mm"], "orient_diff": pd["orient_rms_rad"]})
    return rows


def fmt_interval(d, digits):
    return f"{d['mean']:+.{digits}f} [{d['ci95'][0]:+.{digits}f}, {d['ci95'][1]:+.{digits}f}]" + \
        ("*" if d["significant"] else "")


def main():
    sp = speed()
    sw = sweeps()
    tabs = tables()
    md = ["## Monte-Carlo studies and closed-loop speed", "",
          f"Machine: {machine()}. Revision {git_revision()}. Method: `python -m bench.montecarlo_bench`; the "
          f"machine's two cores may be shared with other work (wall times).", "",
          "### Speed (eight, resolved law, kinematic plant, seed 0, 8000 control steps)", "",
          "| run | wall time (s) |", "|---|---:|",
          f"| the Python closed loop: Python reference and Python plant (`loop.simulate`), best of 2 | "
          f"{sp['python_run_s']:.2f} |",
          f"| the same run in the C loop (generated step and plant, `closedloop.Engine`, set-up included), best "
          f"of 5 | {sp['c_run_s']:.4f} |",
          f"| {BATCH} Monte-Carlo runs of it (`montecarlo.run`, {sp['workers']} threads; CPU time "
          f"{sp['batch_cpu_s']:.1f} s) | {sp['batch_s']:.2f} |",
          "",
          f"C run vs Python run: {sp['speedup']:.0f}x faster (goal >= {SPEEDUP_GOAL:g}x: "
          f"{'met' if sp['speedup'] >= SPEEDUP_GOAL else 'NOT met'}). {BATCH}-run batch: "
          f"{sp['batch_over_c_run']:.0f} times one C run, {sp['batch_per_run_ms']:.1f} ms per run (goal <= "
          f"{BATCH_RATIO_GOAL:g} times: {'met' if sp['batch_over_c_run'] <= BATCH_RATIO_GOAL else 'NOT met'}; "
          f"the batch is {sp['python_run_s'] and sp['batch_s'] / sp['python_run_s']:.1f} times one Python run).", ""]
    for name, data in sw.items():
        md += [f"### Gain sweep, {name} plant ({RUNS_SWEEP} runs per gain, same seeds)", "",
               sweep_markdown({**data, "figures": [data["figure"]]}, f"Resolved law, eight, {name} plant"), ""]
    for name, tab in tabs.items():
        md += [f"### Table 2, {name} plant, {RUNS_TABLE} runs per cell", "",
               table2.markdown_mc(tab), "",
               "Resolved / pinv ratio of the mean RMS norms (ours; the paper's from its per-axis Table 2), and the "
               "paired difference resolved - pinv [95 % interval] (* excludes 0):", "",
               "| shape | position ratio (paper) | orientation ratio (paper) | position diff (mm) | "
               "orientation diff (rad) |", "|---|---:|---:|---:|---:|"]
        for r in split_vs_paper(tab):
            md.append(f"| {r['shape']} | {r['pos_ratio']:.3f} ({r['paper_pos_ratio']:.2f}) | "
                      f"{r['orient_ratio']:.3f} ({r['paper_orient_ratio']:.2f}) | {fmt_interval(r['pos_diff'], 3)} | "
                      f"{fmt_interval(r['orient_diff'], 5)} |")
        md.append("")
    data = {"machine": machine(), "speed": sp, "sweeps": sw,
            "table2": {name: {"rows": tab["rows"], "paired": tab["paired_resolved_minus_pinv"],
                              "unstable_runs": tab["unstable_runs"], "split": split_vs_paper(tab)}
                       for name, tab in tabs.items()}}
    write_section("montecarlo", "\n".join(md), data)
    print("\n".join(md))


if __name__ == "__main__":
    main()
