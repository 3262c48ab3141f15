"""Simulation subcommands: simulate (one closed-loop run), table2 (the paper's Table 2), sweep (Fig. 8)."""
import argparse
import json
import os
import pathlib
import sys

from host import metrics, sim
from model import laws
from model import trajectories as T

from .cli import Unreachable, UsageError, emit, positive, to_jsonable, vector


def load_trajectory(text):
    if text in T.SHAPES:
        return T.SHAPES[text]
    if not os.path.exists(text):
        raise UsageError(f"argument --trajectory: {text!r} is neither a shape ({', '.join(T.SHAPE_NAMES)}) "
                         f"nor an existing CSV file")
    try:
        return T.load_csv(text)
    except T.TrajectoryError as e:
        raise UsageError(str(e)) from None


def check_reachable(tr):
    t_bad = sim.first_unreachable(tr)
    if t_bad is not None:
        raise Unreachable(f"trajectory {tr.name!r} leaves the arm's workspace at t = {t_bad:.3f} s "
                          f"(R_min = 0.75 m line of sight, default IK branch)")


def check_png(path, option="--plot"):
    p = pathlib.Path(path)
    if p.suffix.lower() != ".png":
        raise UsageError(f"argument {option}: {path!r} must end in .png")
    if not p.parent.is_dir():
        raise UsageError(f"argument {option}: directory {str(p.parent)!r} does not exist")
    if p.is_dir():
        raise UsageError(f"argument {option}: {path!r} is a directory")
    return p


def check_out(path):
    """Validate --out before any work; the directory itself is created only when there is something to write."""
    p = pathlib.Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"argument --out: {path!r} exists and is not a directory")
    return p


def make_out(p):
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"argument --out: cannot create {str(p)!r}: {e.strerror}") from None
    return p


def write_atomic(path, text):
    path = pathlib.Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def note(msg):
    print(msg, file=sys.stderr, flush=True)


def check_duration(args, tr):
    if args.duration is not None and args.duration > tr.t_end - tr.t0 + 1e-9:
        raise UsageError(f"argument --duration: {args.duration:g} s is longer than the trajectory "
                         f"({tr.t_end - tr.t0:g} s)")


def gain_of(args, law):
    if args.gain is not None:
        return args.gain
    return laws.DEFAULT_K1 if law.startswith("resolved") else laws.DEFAULT_K2


def cmd_simulate(args):
    tr = load_trajectory(args.trajectory)
    plot = check_png(args.plot) if args.plot else None
    check_duration(args, tr)
    check_reachable(tr)
    gain = gain_of(args, args.law)
    progress = sim.stderr_progress(f"simulate {args.law} {tr.name}") if sys.stderr.isatty() else None
    try:
        r = sim.simulate(sim.make_controller(args.law, gain, tr), tr, duration=args.duration, ideal=args.ideal,
                         seed=args.seed, progress=progress)
    except ValueError as e:
        raise Unreachable(str(e)) from None
    out = {"law": args.law, "trajectory": tr.name, "gain": gain, "ideal": bool(args.ideal), "seed": args.seed,
           "control_rate_hz": r.control_rate, "plant_rate_hz": r.plant_rate}
    out.update(metrics.summary(r))
    if plot:
        from host import plots
        plots.run_figure({args.law: r}, plot, title=f"{args.law} law, {tr.name}, gain {gain:g}"
                                                    f"{', ideal' if args.ideal else ''}")
    rms, itae = out["rms"], out["itae"]
    text = (f"{args.law} law on {tr.name} ({out['duration_s']:g} s, gain {gain:g}, "
            f"{'ideal' if args.ideal else f'disturbed, seed {args.seed}'})\n"
            + "  RMS:  " + "  ".join(f"{a} {rms[a]:.4g}" for a in metrics.AXES) + "   (mm, rad)\n"
            + "  ITAE: " + "  ".join(f"{a} {itae[a]:.4g}" for a in metrics.AXES) + "   (m s^2, rad s^2)\n"
            + f"  final position error {out['final_pos_err_mm']:.4g} mm, "
              f"max over the second half {out['max_pos_err_mm_last_half']:.4g} mm"
            + (f"\n  figure: {plot}" if plot else ""))
    emit(args, out, text=text)


def cmd_table2(args):
    from host import plots, table2
    out = check_out(args.out)
    for shape in table2.SHAPES:
        check_reachable(T.SHAPES[shape])
    runs = table2.run_all(seed=args.seed, gain=args.gain, progress=note)
    make_out(out)
    tab = table2.table(runs)
    md = table2.markdown(tab, header=f"# Table 2 reproduced (seed {args.seed}, gains "
                                     f"k1 = {gain_of(args, 'resolved'):g}, k2 = {gain_of(args, 'pinv'):g}, "
                                     f"default disturbance and uncertainty)\n")
    figs = {"paths": out / "fig4_paths.png", "positions": out / "fig6_positions.png",
            "orientations": out / "fig7_orientations.png", "errors": out / "errors.png"}
    plots.paths_figure(runs, figs["paths"])
    plots.trends_figure(runs, figs["positions"])
    plots.trends_figure(runs, figs["orientations"], angles=True)
    plots.errors_figure(runs, figs["errors"])
    data = {"seed": args.seed, "rows": tab["rows"], "summary": tab["summary"], "shapes": tab["shapes"],
            "laws": tab["laws"], "figures": {k: str(v) for k, v in figs.items()}}
    write_atomic(out / "table2.json", json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n")
    write_atomic(out / "table2.md", md)
    note(f"table2: wrote {out / 'table2.md'}, {out / 'table2.json'} and figures {', '.join(str(f) for f in figs.values())}")
    emit(args, data, text=md)


def settle(row):
    t = row["settling_time_10mm_s"]
    return "never" if t is None else f"{t:.2f}"


def cmd_sweep(args):
    from host import plots, table2
    tr = load_trajectory(args.trajectory)
    if any(g <= 0 for g in args.gains):
        raise UsageError(f"argument --gains: every gain must be positive, got {args.gains}")
    plot = check_png(args.plot) if args.plot else None
    check_duration(args, tr)
    out = check_out(args.out) if args.out else None
    check_reachable(tr)
    runs = table2.sweep(args.gains, tr, law=args.law, seed=args.seed, ideal=args.ideal, duration=args.duration,
                        progress=note)
    if out:
        make_out(out)
    rows = []
    for g, r in runs.items():
        m = metrics.summary(r)
        rows.append({"gain": g, "rms_pos_norm_mm": m["rms_pos_norm_mm"], "rms_orient_norm_rad": m["rms_orient_norm_rad"],
                     "final_pos_err_mm": m["final_pos_err_mm"], "max_pos_err_mm_last_half": m["max_pos_err_mm_last_half"],
                     "settling_time_10mm_s": table2.settling_time(r, 10.0),
                     "max_abs_kappa": float(abs(r.ctrl_kappa).max()), "limited_steps": m["limited_steps"],
                     "rms": m["rms"], "itae": m["itae"]})
    title = f"Gain sensitivity, {args.law} law, {tr.name}{', ideal' if args.ideal else ''} (cf. paper Fig. 8)"
    figures = []
    for p in ([plot] if plot else []) + ([out / "fig8_sweep.png"] if out else []):
        figures.append(str(plots.sweep_figure(runs, p, title)))
    data = {"law": args.law, "trajectory": tr.name, "ideal": bool(args.ideal), "seed": args.seed, "runs": rows,
            "figures": figures}
    if out:
        write_atomic(out / "sweep.json", json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n")
    lines = [f"{title}", "| gain | RMS pos (mm) | RMS orient (rad) | final (mm) | max 2nd half (mm) | "
             "settles < 10 mm (s) | max actuator (rad/s) |", "|---:|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['gain']:g} | {r['rms_pos_norm_mm']:.3f} | {r['rms_orient_norm_rad']:.4f} | "
              f"{r['final_pos_err_mm']:.3f} | {r['max_pos_err_mm_last_half']:.3f} | {settle(r)} | "
              f"{r['max_abs_kappa']:.2f} |" for r in rows]
    lines += [f"figure: {f}" for f in figures]
    emit(args, data, text="\n".join(lines))


def nonneg_int(text):
    try:
        v = int(text)
    except ValueError:
        v = -1
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a non-negative integer")
    return v


def register(sub):
    p = sub.add_parser("simulate", help="one closed-loop run: RMS / ITAE of the end-effector error")
    p.add_argument("--law", required=True, choices=sim.LAWS)
    p.add_argument("--trajectory", required=True, metavar="eight|infinity|circle|square|FILE.csv")
    p.add_argument("--gain", type=positive, help="k1 (resolved) or k2 (pinv, dls); default 5")
    p.add_argument("--ideal", action="store_true", help="no model uncertainty, no disturbance (limits stay)")
    p.add_argument("--seed", type=nonneg_int, default=0, help="seed of the uncertainty and disturbance draws")
    p.add_argument("--duration", type=positive, help="seconds to run (default: the whole trajectory)")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("table2", help="the paper's Table 2: both laws on the four shapes, with figures")
    p.add_argument("--out", default="results/table2", metavar="DIR")
    p.add_argument("--gain", type=positive, help="k1 = k2 (default 5)")
    p.add_argument("--seed", type=nonneg_int, default=0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_table2)

    p = sub.add_parser("sweep", help="gain sensitivity study (paper Fig. 8)")
    p.add_argument("--gains", type=vector(None, "gains"), default=[2.0, 4.0, 6.0, 8.0, 10.0])
    p.add_argument("--trajectory", default="eight", metavar="eight|infinity|circle|square|FILE.csv")
    p.add_argument("--law", default="resolved", choices=sim.LAWS)
    p.add_argument("--ideal", action="store_true")
    p.add_argument("--seed", type=nonneg_int, default=0)
    p.add_argument("--duration", type=positive, help="seconds to run (default: the whole trajectory)")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--out", metavar="DIR", help="write fig8_sweep.png and sweep.json here")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_sweep)
