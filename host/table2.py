"""The paper's Table 2 reproduced: both laws on the four shapes with the default disturbance, ours beside theirs.

Also the gain sweep of Fig. 8. The CLI (rmc/cmd_sim.py) only parses arguments and writes files.
"""
import time

import numpy as np

from rmc.model import trajectories as T

from rmc.sim import loop as sim, metrics
from rmc.sim.plantspec import KINEMATIC

from . import montecarlo as mc

# Paper Table 2: conventional (eq. 5) and resolved (eq. 6) on eight, infinity, circle, square.
# Position RMS in mm, angle RMS in rad, ITAE in the paper's unstated "units".
PAPER = {
    "pinv": {"x_rms": (9.8, 7.6, 7.6, 4.1), "y_rms": (5.3, 8.9, 4.2, 3.3), "z_rms": (3.5, 3.1, 4.6, 3.4),
             "alpha_rms": (0.030, 0.029, 0.030, 0.014), "beta_rms": (0.025, 0.024, 0.025, 0.011),
             "gamma_rms": (0.015, 0.018, 0.015, 0.012),
             "x_itae": (9.51, 11.93, 9.31, 6.76), "y_itae": (9.49, 10.91, 8.00, 5.29),
             "z_itae": (5.27, 6.31, 8.82, 5.36), "alpha_itae": (58.93, 54.76, 60.76, 17.53),
             "beta_itae": (26.85, 25.82, 27.29, 12.22), "gamma_itae": (32.83, 37.06, 31.62, 16.78)},
    "resolved": {"x_rms": (15.1, 9.1, 7.2, 3.9), "y_rms": (7.1, 13.2, 4.8, 3.7), "z_rms": (7.3, 7.5, 7.1, 7.3),
                 "alpha_rms": (0.008, 0.009, 0.008, 0.006), "beta_rms": (0.014, 0.015, 0.015, 0.012),
                 "gamma_rms": (0.006, 0.005, 0.006, 0.004),
                 "x_itae": (17.23, 8.43, 8.54, 4.44), "y_itae": (7.76, 15.42, 8.15, 6.52),
                 "z_itae": (10.31, 10.27, 9.87, 5.20), "alpha_itae": (14.65, 14.92, 14.05, 8.29),
                 "beta_itae": (23.20, 23.03, 22.85, 11.64), "gamma_itae": (11.18, 10.50, 10.21, 7.67)},
}
SHAPES = ("eight", "infinity", "circle", "square")
LAWS = ("pinv", "resolved")  # the paper's column order: conventional first
LAW_TITLE = {"pinv": "Conventional (eq. 5, pinv)", "resolved": "Resolved motion (eq. 6)"}
ROWS = [(f"{a}_{m}", a, m) for m in ("rms", "itae") for a in metrics.AXES]
ROW_LABEL = {"rms": {"x": "x RMS (mm)", "y": "y RMS (mm)", "z": "z RMS (mm)", "alpha": "α RMS (rad)",
                     "beta": "β RMS (rad)", "gamma": "γ RMS (rad)"},
             "itae": {"x": "x ITAE (m·s²)", "y": "y ITAE (m·s²)", "z": "z ITAE (m·s²)",
                      "alpha": "α ITAE (rad·s²)", "beta": "β ITAE (rad·s²)", "gamma": "γ ITAE (rad·s²)"}}


def run_all(robot, seed=0, gain=None, progress=None, ideal=False, plant=KINEMATIC, gains=None):
    """runs[shape][law] = SimResult, for the four shapes and both laws (8 runs). gains: law -> {gain field: value}."""
    runs = {s: {} for s in SHAPES}
    k, n = 0, len(SHAPES) * len(LAWS)
    for shape in SHAPES:
        tr = T.SHAPES[shape]
        for law in LAWS:
            k += 1
            t0 = time.perf_counter()
            c = sim.make_controller(robot, law, gain, tr, (gains or {}).get(law))
            runs[shape][law] = sim.simulate(robot, c, tr, ideal=ideal, seed=seed, plant=plant)
            if progress:
                progress(f"table2: run {k}/{n} {law:8s} {shape:8s} {time.perf_counter() - t0:5.1f} s")
    return runs


def table(runs):
    """{'rows': [{key, label, ours: {law: [4]}, paper: {law: [4]}}], 'summary': {law: {shape: summary}}}."""
    summ = {law: {shape: metrics.summary(runs[shape][law]) for shape in SHAPES} for law in LAWS}
    rows = []
    for key, axis, m in ROWS:
        rows.append({"key": key, "label": ROW_LABEL[m][axis],
                     "ours": {law: [summ[law][s][m][axis] for s in SHAPES] for law in LAWS},
                     "paper": {law: list(PAPER[law][key]) for law in LAWS}})
    return {"shapes": list(SHAPES), "laws": list(LAWS), "rows": rows, "summary": summ}


def _fmt(v, key):
    if key.endswith("_itae"):
        return f"{v:.3g}" if v < 10 else f"{v:.1f}"
    if key[0] in "xyz":
        return f"{v:.2f}"
    return f"{v:.4f}"


def markdown(tab, header=""):
    """Table 2 layout: a row per quantity, a column per law and shape, 'ours (paper)' in each cell."""
    cols = [f"{LAW_TITLE[law].split(' (')[0]} {s}" for law in LAWS for s in SHAPES]
    out = [header] if header else []
    out += ["| quantity | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]
    for row in tab["rows"]:
        cells = [f"{_fmt(row['ours'][law][k], row['key'])} ({row['paper'][law][k]:g})"
                 for law in LAWS for k in range(len(SHAPES))]
        out.append(f"| {row['label']} | " + " | ".join(cells) + " |")
    out.append("")
    out.append("Each cell: ours (paper). Extra figures of our runs (not in the paper's table):")
    out.append("")
    out.append("| run | final position error (mm) | max position error, 2nd half (mm) | RMS position norm (mm) "
               "| limited steps |")
    out.append("|---|---:|---:|---:|---:|")
    for law in LAWS:
        for s in SHAPES:
            m = tab["summary"][law][s]
            out.append(f"| {law} {s} | {m['final_pos_err_mm']:.2f} | {m['max_pos_err_mm_last_half']:.2f} "
                       f"| {m['rms_pos_norm_mm']:.2f} | {m['limited_steps']} |")
    return "\n".join(out) + "\n"


def sweep(robot, gains, trajectory, law="resolved", seed=0, ideal=False, duration=None, progress=None,
          plant=KINEMATIC):
    """runs[gain] = SimResult for each gain (Fig. 8)."""
    runs = {}
    for k, g in enumerate(gains):
        t0 = time.perf_counter()
        runs[g] = sim.simulate(robot, sim.make_controller(robot, law, g, trajectory), trajectory, duration=duration,
                               ideal=ideal, seed=seed, plant=plant)
        if progress:
            progress(f"sweep: run {k + 1}/{len(gains)} gain {g:g} {time.perf_counter() - t0:5.1f} s")
    return runs


def settling_time(result, threshold_mm=10.0):
    """First time after which the position error norm stays below threshold_mm (None if it never does)."""
    p, _ = metrics.norms(metrics.pose_error(result.rho_d, result.rho))
    above = np.nonzero(p >= threshold_mm)[0]
    if len(above) == 0:
        return 0.0
    if above[-1] == len(p) - 1:
        return None
    return float(result.t[above[-1] + 1] - result.t[0])


# ---- Monte-Carlo: each cell the mean and interval over runs on the same seeds --------------------------------------
def cell_text(d, key):
    """'mean ± half-width' of a described metric."""
    if d["mean"] is None:
        return "n/a"
    if d["ci95"] is None:
        return _fmt(d["mean"], key)
    return f"{_fmt(d['mean'], key)} ± {_fmt((d['ci95'][1] - d['ci95'][0]) / 2, key)}"


def run_all_mc(robot, seeds, plant=KINEMATIC, gains=None, ideal=False, engine=None, progress=None, **executor):
    """summaries[shape][law] (one per seed, the same seeds in every cell)."""
    out = {s: {} for s in SHAPES}
    cells = [(s, law) for s in SHAPES for law in LAWS]
    for k, (shape, law) in enumerate(cells):
        t0 = time.perf_counter()
        job = mc.Job(robot, law, T.SHAPES[shape], plant, tuple(sorted((gains or {}).get(law, {}).items())),
                     engine or mc.default_engine(law), None, ideal)
        out[shape][law] = mc.run(job, seeds, **executor)
        if progress:
            progress(f"table2: cell {k + 1}/{len(cells)} {law:8s} {shape:8s} {len(seeds)} runs "
                     f"{time.perf_counter() - t0:5.1f} s")
    return out


RUN_KEY = {key: f"{a}_{m}_{(metrics.RMS_UNITS if m == 'rms' else metrics.ITAE_UNITS)[metrics.AXES.index(a)]}"
           for key, a, m in ROWS}  # Table 2 row -> Monte-Carlo metric name


def table_mc(summaries):
    """Rows of Table 2 with each cell described over the runs, the paired resolved - pinv differences per shape."""
    desc = {law: {s: mc.describe(summaries[s][law]) for s in SHAPES} for law in LAWS}
    rows = []
    for key, axis, m in ROWS:
        name = RUN_KEY[key]
        rows.append({"key": key, "metric": name, "label": ROW_LABEL[m][axis],
                     "ours": {law: [desc[law][s]["metrics"][name] for s in SHAPES] for law in LAWS},
                     "paper": {law: list(PAPER[law][key]) for law in LAWS}})
    paired = {s: mc.compare(summaries[s]["resolved"], summaries[s]["pinv"]) for s in SHAPES}
    unstable = {law: {s: desc[law][s]["unstable_runs"] for s in SHAPES} for law in LAWS}
    return {"shapes": list(SHAPES), "laws": list(LAWS), "rows": rows, "paired_resolved_minus_pinv": paired,
            "unstable_runs": unstable, "norms": {law: {s: {k: desc[law][s]["metrics"][k] for k in
                                                            ("pos_rms_mm", "orient_rms_rad", "pos_rms_post_mm",
                                                             "orient_rms_post_rad")} for s in SHAPES} for law in LAWS}}


def markdown_mc(tab, header=""):
    """Table 2 with 'mean ± 95 % half-width (paper)' cells, a dagger where runs were unstable, and the paired
    differences of the two laws."""
    cols = [f"{LAW_TITLE[law].split(' (')[0]} {s}" for law in LAWS for s in SHAPES]
    out = [header] if header else []
    out += ["| quantity | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]
    for row in tab["rows"]:
        cells = [f"{cell_text(row['ours'][law][k], row['key'])}{' †' if tab['unstable_runs'][law][s] else ''} "
                 f"({row['paper'][law][k]:g})" for law in LAWS for k, s in enumerate(SHAPES)]
        out.append(f"| {row['label']} | " + " | ".join(cells) + " |")
    unstable = ", ".join(f"{law} {s} {n}" for law in LAWS for s, n in tab["unstable_runs"][law].items() if n)
    out += ["", "Each cell: mean ± half-width of the 95 % interval over the runs (paper). † : some runs unstable "
            f"(left out of the statistics): {unstable or 'none'}.", "",
            "Paired differences resolved − pinv on the same seeds (mean [95 % interval]; * the interval excludes 0):",
            "", "| quantity | " + " | ".join(SHAPES) + " |", "|---|" + "---:|" * len(SHAPES)]
    for row in tab["rows"] + [{"metric": k, "label": k, "key": k} for k in ("pos_rms_mm", "orient_rms_rad",
                                                                             "pos_rms_post_mm", "orient_rms_post_rad")]:
        cells = []
        for s in SHAPES:
            d = tab["paired_resolved_minus_pinv"][s][row["metric"]]
            cells.append("n/a" if d["ci95"] is None else
                         f"{_fmt_signed(d['mean'], row['key'])} [{_fmt_signed(d['ci95'][0], row['key'])}, "
                         f"{_fmt_signed(d['ci95'][1], row['key'])}]{'*' if d['significant'] else ''}")
        out.append(f"| {row['label']} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def _fmt_signed(v, key):
    return ("-" if v < 0 else "+") + _fmt(abs(v), key)
