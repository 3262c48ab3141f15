"""Simulation subcommands: simulate (one closed-loop run), table2 (the paper's Table 2), sweep (Fig. 8), montecarlo
(many seeded runs with statistics). table2 and sweep take --runs N for Monte-Carlo cells."""
import json
import os

from rmc.codegen.variants import NAMES as VARIANT_NAMES
from rmc.files import write_atomic
from rmc.model import contract
from rmc.model import trajectories as T
from rmc.sim import loop as sim, metrics

from .cli import (Unreachable, UsageError, add_robot, bounded_int, emit, note, positive, progress, robot_of,
                  to_jsonable, vector, writable_dir, writable_file)


def load_trajectory(text):
    """A shape by name or a SPEC CSV file; a missing or malformed file is a usage error naming row and column."""
    if text in T.SHAPES:
        return T.SHAPES[text]
    if not os.path.exists(text):
        raise UsageError(f"argument --trajectory: {text!r} is neither a shape ({', '.join(T.SHAPE_NAMES)}) "
                         f"nor an existing CSV file")
    try:
        return T.load_csv(text)
    except T.TrajectoryError as e:
        raise UsageError(str(e)) from None


def check_trajectory(robot, tr, laws=("resolved",)):
    """Exit 1 (before any work) when the trajectory leaves the arm's workspace or a law's declared domain."""
    t_bad = sim.first_unreachable(robot, tr)
    if t_bad is not None:
        raise Unreachable(f"trajectory {tr.name!r} leaves the arm's workspace at t = {t_bad:.3f} s "
                          f"(robot {robot.name}: R_min = {robot.r_min:g} m line of sight, default IK branch)")
    for law in laws:
        msg = sim.domain_violation(robot, law, tr)
        if msg:
            raise Unreachable(f"trajectory {tr.name!r}: {msg}")


def check_duration(args, tr):
    if args.duration is not None and args.duration > tr.t_end - tr.t0 + 1e-9:
        raise UsageError(f"argument --duration: {args.duration:g} s is longer than the trajectory "
                         f"({tr.t_end - tr.t0:g} s)")


def gain_of(args, law):
    if args.gain is not None:
        return args.gain
    return contract.law(law).defaults[contract.law(law).gains()[0].name]


def plant_of(args, laws=()):
    """The plant --plant names (a profile or a file), at the --rate given; a law made for another rate refused."""
    from rmc.sim import plantspec
    try:
        spec = plantspec.load(args.plant)
    except plantspec.PlantError as e:
        raise UsageError(f"argument --plant: {e}") from None
    if args.rate is not None:
        spec = spec.with_rate(args.rate)
    try:
        sim.check_rates(spec.control_rate, sim.DEFAULT_PLANT_RATE)
    except ValueError:
        raise UsageError(f"argument --rate: {spec.control_rate:g} Hz does not divide the plant's "
                         f"{sim.DEFAULT_PLANT_RATE:g} Hz") from None
    for law in laws:
        rate = contract.law(law).rate
        if rate is not None and abs(rate - spec.control_rate) > 1e-9 * rate:
            raise UsageError(f"argument --rate: law {law} is generated for {rate:g} Hz, not "
                             f"{spec.control_rate:g} Hz (use --law resolved, whose feedforward has no rate)")
    return spec


def gains_of(args, law):
    """{gain field: value} from --gain (every gain of the law) and --k-pos/--k-orient (a law with a position and an
    orientation gain)."""
    fields = [g.name for g in contract.law(law).gains()]
    out = {name: args.gain for name in fields} if args.gain is not None else {}
    split = [(v, opt) for v, opt in ((getattr(args, "k_pos", None), "--k-pos"),
                                     (getattr(args, "k_orient", None), "--k-orient")) if v is not None]
    if split and len(fields) != 2:
        raise UsageError(f"argument {split[0][1]}: law {law} has one gain ({fields[0]}); use --gain")
    for (v, opt) in split:
        out[fields[0] if opt == "--k-pos" else fields[1]] = v
    return out


def check_scheduler(args):
    """--scheduler: "local" or a Dask address, and dask.distributed installed."""
    if args.scheduler is None:
        return
    if args.scheduler != "local" and "://" not in args.scheduler:
        raise UsageError(f"argument --scheduler: {args.scheduler!r} is neither 'local' nor an address like "
                         "tcp://HOST:PORT")
    import importlib.util
    if importlib.util.find_spec("distributed") is None:
        raise UsageError("argument --scheduler: needs dask.distributed (pip install 'dask[distributed]')")


def check_engine(args, laws):
    """--engine c needs a C variant of every law; --variant one the laws have (and the C engine)."""
    from rmc.codegen import controller as codegen
    from rmc.host import montecarlo as mc
    for law in laws:
        if args.engine == "c" and mc.default_engine(law) != "c":
            raise UsageError(f"argument --engine: law {law} has no C variant; use --engine python")
        if args.variant is not None:
            if args.engine == "python":
                raise UsageError("argument --variant: the Python engine runs the Python reference")
            try:
                codegen.check(law, args.variant)
            except ValueError as e:
                raise UsageError(f"argument --variant: {e}") from None


def executor_of(args):
    return {"workers": args.workers, "scheduler": args.scheduler}


def mc_progress(label):
    bar = progress(label)
    return lambda done, total: bar(done / total)


def cmd_simulate(args):
    robot = robot_of(args)
    tr = load_trajectory(args.trajectory)
    plot = writable_file(args.plot, "--plot", ".png") if args.plot else None
    check_duration(args, tr)
    spec = plant_of(args, (args.law,))
    gains = gains_of(args, args.law)
    check_trajectory(robot, tr, (args.law,))
    gain = gain_of(args, args.law)
    try:
        r = sim.simulate(robot, sim.make_controller(robot, args.law, None, tr, gains), tr, duration=args.duration,
                         ideal=args.ideal, seed=args.seed, progress=progress(f"simulate {args.law} {tr.name}"),
                         plant=spec)
    except ValueError as e:
        raise Unreachable(str(e)) from None
    out = {"robot": robot.name, "law": args.law, "trajectory": tr.name, "gain": gain, "gains": gains,
           "ideal": bool(args.ideal), "seed": args.seed, "plant": spec.name, "control_rate_hz": r.control_rate,
           "plant_rate_hz": r.plant_rate}
    out.update(metrics.summary(r))
    if plot:
        from rmc.host import plots
        plots.run_figure({args.law: r}, plot, title=f"{args.law} law, {tr.name}, gain {gain:g}"
                                                    f"{', ideal' if args.ideal else ''}")
    rms, itae = out["rms"], out["itae"]
    text = (f"{args.law} law on {tr.name}, robot {robot.name}, {spec.name} plant ({out['duration_s']:g} s, "
            f"gain {gain:g}, "
            f"{'ideal' if args.ideal else f'disturbed, seed {args.seed}'})\n"
            + "  RMS:  " + "  ".join(f"{a} {rms[a]:.4g}" for a in metrics.AXES) + "   (mm, rad)\n"
            + "  ITAE: " + "  ".join(f"{a} {itae[a]:.4g}" for a in metrics.AXES) + "   (m s^2, rad s^2)\n"
            + f"  final position error {out['final_pos_err_mm']:.4g} mm, "
              f"max over the second half {out['max_pos_err_mm_last_half']:.4g} mm"
            + (f"\n  UNSTABLE ({out['unstable_reason']})" if out["unstable"] else "")
            + (f"\n  figure: {plot}" if plot else ""))
    emit(args, out, text=text)


def cmd_table2(args):
    from rmc.host import plots, table2
    robot = robot_of(args)
    out = writable_dir(args.out, "--out") if args.out else None
    spec = plant_of(args, table2.LAWS)
    gains = {law: gains_of(args, law) for law in table2.LAWS}
    check_scheduler(args)
    for shape in table2.SHAPES:
        check_trajectory(robot, T.SHAPES[shape], table2.LAWS)
    head = (f"robot {robot.name}, {spec.name} plant, seed {args.seed}, gains k1 = {gain_of(args, 'resolved'):g}, "
            f"k2 = {gains['pinv'].get('k2', gain_of(args, 'pinv')):g}, "
            f"k2_orient = {gains['pinv'].get('k2_orient', gain_of(args, 'pinv')):g}, default disturbance and "
            "uncertainty")
    if args.runs:
        return table2_mc(args, robot, spec, gains, out, head)
    runs = table2.run_all(robot, seed=args.seed, progress=note, plant=spec, gains=gains)
    tab = table2.table(runs)
    md = table2.markdown(tab, header=f"# Table 2 reproduced ({head})\n")
    data = {"robot": robot.name, "seed": args.seed, "plant": spec.name, "rows": tab["rows"], "summary": tab["summary"],
            "shapes": tab["shapes"], "laws": tab["laws"], "figures": {}}
    if out:
        out.mkdir(parents=True, exist_ok=True)
        figs = {"paths": out / "fig4_paths.png", "positions": out / "fig6_positions.png",
                "orientations": out / "fig7_orientations.png", "errors": out / "errors.png"}
        plots.paths_figure(runs, figs["paths"])
        plots.trends_figure(runs, figs["positions"])
        plots.trends_figure(runs, figs["orientations"], angles=True)
        plots.errors_figure(runs, figs["errors"])
        data["figures"] = {k: str(v) for k, v in figs.items()}
        write_atomic(out / "table2.json", json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n")
        write_atomic(out / "table2.md", md)
        note(f"table2: wrote {out / 'table2.md'}, {out / 'table2.json'} and figures "
             f"{', '.join(str(f) for f in figs.values())}")
    emit(args, data, text=md)


def table2_mc(args, robot, spec, gains, out, head):
    from rmc.host import montecarlo as mc, table2
    seeds = mc.run_seeds(args.seed, args.runs)
    summaries = table2.run_all_mc(robot, seeds, spec, gains, progress=note, **executor_of(args))
    tab = table2.table_mc(summaries)
    md = table2.markdown_mc(tab, header=f"# Table 2, {args.runs} runs per cell ({head})\n")
    data = {"robot": robot.name, "seed": args.seed, "runs": args.runs, "plant": spec.name, **tab}
    if out:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(out / "table2_mc.json", json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n")
        write_atomic(out / "table2_mc.md", md)
        note(f"table2: wrote {out / 'table2_mc.md'} and {out / 'table2_mc.json'}")
    emit(args, data, text=md)


def settle(row):
    t = row["settling_time_10mm_s"]
    return "never" if t is None else f"{t:.2f}"


def cmd_sweep(args):
    from rmc.host import plots, table2
    robot = robot_of(args)
    tr = load_trajectory(args.trajectory)
    if any(g <= 0 for g in args.gains):
        raise UsageError(f"argument --gains: every gain must be positive, got {args.gains}")
    plot = writable_file(args.plot, "--plot", ".png") if args.plot else None
    check_duration(args, tr)
    out = writable_dir(args.out, "--out") if args.out else None
    spec = plant_of(args, (args.law,))
    check_scheduler(args)
    check_trajectory(robot, tr, (args.law,))
    title = (f"Gain sensitivity, {args.law} law, {tr.name}, {spec.name} plant{', ideal' if args.ideal else ''}"
             + (f", {args.runs} runs per gain" if args.runs else "") + " (cf. paper Fig. 8)")
    if args.runs:
        return sweep_mc(args, robot, tr, spec, plot, out, title)
    runs = table2.sweep(robot, args.gains, tr, law=args.law, seed=args.seed, ideal=args.ideal,
                        duration=args.duration, progress=note, plant=spec)
    rows = []
    for g, r in runs.items():
        m = metrics.summary(r)
        rows.append({"gain": g, "rms_pos_norm_mm": m["rms_pos_norm_mm"], "rms_orient_norm_rad": m["rms_orient_norm_rad"],
                     "final_pos_err_mm": m["final_pos_err_mm"], "max_pos_err_mm_last_half": m["max_pos_err_mm_last_half"],
                     "settling_time_10mm_s": table2.settling_time(r, 10.0),
                     "max_abs_kappa": float(abs(r.ctrl_kappa).max()), "limited_steps": m["limited_steps"],
                     "unstable": m["unstable"], "unstable_reason": m["unstable_reason"],
                     "rms": m["rms"], "itae": m["itae"]})
    unstable = {r["gain"] for r in rows if r["unstable"]}
    figures = []
    if out:
        out.mkdir(parents=True, exist_ok=True)
    for p in ([plot] if plot else []) + ([out / "fig8_sweep.png"] if out else []):
        figures.append(str(plots.sweep_figure(runs, p, title, unstable)))
    data = {"robot": robot.name, "law": args.law, "trajectory": tr.name, "ideal": bool(args.ideal),
            "seed": args.seed, "plant": spec.name, "runs": rows, "unstable_gains": sorted(unstable),
            "figures": figures}
    if out:
        write_atomic(out / "sweep.json", json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n")
    lines = [f"{title}", "| gain | RMS pos (mm) | RMS orient (rad) | final (mm) | max 2nd half (mm) | "
             "settles < 10 mm (s) | max actuator (rad/s) |", "|---:|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['gain']:g}{' UNSTABLE (' + r['unstable_reason'] + ')' if r['unstable'] else ''} | "
              f"{r['rms_pos_norm_mm']:.3f} | {r['rms_orient_norm_rad']:.4f} | "
              f"{r['final_pos_err_mm']:.3f} | {r['max_pos_err_mm_last_half']:.3f} | {settle(r)} | "
              f"{r['max_abs_kappa']:.2f} |" for r in rows]
    lines += [f"figure: {f}" for f in figures]
    emit(args, data, text="\n".join(lines))


def sweep_mc(args, robot, tr, spec, plot, out, title):
    from rmc.host import montecarlo as mc, plots
    seeds = mc.run_seeds(args.seed, args.runs)
    by_gain = {}
    for k, g in enumerate(args.gains):
        gains = tuple((f.name, g) for f in contract.law(args.law).gains())
        job = mc.Job(robot, args.law, tr, spec, gains, mc.default_engine(args.law), args.duration, args.ideal)
        by_gain[g] = mc.run(job, seeds, progress=mc_progress(f"sweep gain {g:g} ({k + 1}/{len(args.gains)})"),
                            **executor_of(args))
    data = {"robot": robot.name, "law": args.law, "trajectory": tr.name, "ideal": bool(args.ideal),
            "seed": args.seed, "plant": spec.name, "runs": args.runs, **mc.sweep_rows(by_gain), "figures": []}
    if out:
        out.mkdir(parents=True, exist_ok=True)
    for p in ([plot] if plot else []) + ([out / "fig8_sweep.png"] if out else []):
        data["figures"].append(str(plots.sweep_intervals_figure(data, p, title)))
    if out:
        write_atomic(out / "sweep.json", json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n")
    emit(args, data, text=sweep_markdown(data, title))


def interval_text(d, digits):
    if d["mean"] is None:
        return "n/a"
    if d["ci95"] is None:
        return f"{d['mean']:.{digits}f}"
    return f"{d['mean']:.{digits}f} [{d['ci95'][0]:.{digits}f}, {d['ci95'][1]:.{digits}f}]"


def sweep_markdown(data, title):
    lines = [title, "", "| gain | position RMS (mm), mean [95 % interval] | orientation RMS (rad) | unstable runs |",
             "|---:|---:|---:|---:|"]
    lines += [f"| {r['gain']:g}{' †' if r['unstable_runs'] else ''} | {interval_text(r['pos_rms_mm'], 3)} | "
              f"{interval_text(r['orient_rms_rad'], 5)} | {r['unstable_runs']}/{r['runs']} |" for r in data["rows"]]
    best = data["best_gain_pos"]
    lines.append("")
    lines.append(f"Lowest mean position RMS at gain {best:g}." if best is not None else
                 "No gain had every run stable.")
    for n in data["best_vs_neighbours"]:
        d = n["pos_rms_mm_minus_best"]
        lines.append(f"- gain {n['gain']:g} minus gain {best:g} (same seeds): {interval_text(d, 3)} mm, "
                     + ("significant" if d["significant"] else "not significant (the interval contains 0)"))
    lines += [f"figure: {f}" for f in data["figures"]]
    return "\n".join(lines)


def codegen_variant(name):
    from rmc.codegen.variants import variant
    return variant(name).name


def cmd_montecarlo(args):
    from rmc.host import montecarlo as mc
    robot = robot_of(args)
    tr = load_trajectory(args.trajectory)
    check_duration(args, tr)
    laws = (args.law,) + ((args.compare,) if args.compare else ())
    spec = plant_of(args, laws)
    gains = {law: gains_of(args, law) for law in laws}
    check_scheduler(args)
    check_engine(args, laws)
    check_trajectory(robot, tr, laws)
    seeds = mc.run_seeds(args.seed, args.runs)
    results = {}
    for law in laws:
        variant = mc.C_VARIANT if args.variant is None else codegen_variant(args.variant)
        job = mc.Job(robot, law, tr, spec, tuple(sorted(gains[law].items())), args.engine or mc.default_engine(law),
                     args.duration, args.ideal, variant=variant)
        results[law] = mc.run(job, seeds, progress=mc_progress(f"montecarlo {law} {tr.name}"), **executor_of(args))
    d = mc.describe(results[args.law])
    data = {"runs": args.runs, "law": args.law, "plant": spec.name, "metrics": d["metrics"],
            "unstable_runs": d["unstable_runs"], "unstable_reasons": d["unstable_reasons"], "robot": robot.name,
            "engine": args.engine or mc.default_engine(args.law), "variant": args.variant and codegen_variant(args.variant),
            "trajectory": tr.name, "seed": args.seed, "gains": gains[args.law], "ideal": bool(args.ideal),
            "control_rate_hz": spec.control_rate, "plant_parameters": spec.parameters()}
    if args.compare:
        other = mc.describe(results[args.compare])
        data["compare"] = {"law": args.compare, "metrics": other["metrics"], "unstable_runs": other["unstable_runs"],
                           "gains": gains[args.compare],
                           "paired_difference": mc.compare(results[args.law], results[args.compare])}
    emit(args, data, text=montecarlo_text(data))


def montecarlo_text(data):
    lines = [f"{data['runs']} runs, {data['law']} law on {data['trajectory']}, robot {data['robot']}, "
             f"{data['plant']} plant, seed {data['seed']}: {data['unstable_runs']} unstable",
             "| metric | mean [95 % interval] | std |" + (f" {data['compare']['law']}: mean [95 %] | paired "
                                                       f"{data['law']} - {data['compare']['law']} |"
                                                       if "compare" in data else ""),
             "|---|---:|---:|" + ("---:|---:|" if "compare" in data else "")]
    for name, d in data["metrics"].items():
        row = f"| {name} | {interval_text(d, 5)} | {d['std']:.3g} |" if d["std"] is not None else \
            f"| {name} | {interval_text(d, 5)} | n/a |"
        if "compare" in data:
            p = data["compare"]["paired_difference"][name]
            row += (f" {interval_text(data['compare']['metrics'][name], 5)} | {interval_text(p, 5)}"
                    f"{' *' if p['significant'] else ''} |")
        lines.append(row)
    return "\n".join(lines)


SEED = bounded_int(0, 2 ** 32 - 1)
RUNS = bounded_int(1, 1_000_000)
WORKERS = bounded_int(1, 1024)
IDEAL_HELP = ("no model uncertainty, disturbance or measurement noise (the velocity limits and the plant's "
              "actuator dynamics and latency stay)")


def add_plant(p, gains=True):
    p.add_argument("--plant", default="kinematic", metavar="kinematic|realistic|FILE.toml",
                   help="a plant profile or a plant description file (docs/simulation.md; default kinematic)")
    p.add_argument("--rate", type=positive, metavar="HZ", help="control rate (default: the plant's, 200 Hz)")
    if gains:
        p.add_argument("--k-pos", type=positive, help="conventional law: position gain k2 (default --gain)")
        p.add_argument("--k-orient", type=positive, help="conventional law: orientation gain k2_orient "
                                                         "(default --gain)")


def add_executor(p, runs_required=False):
    p.add_argument("--runs", type=RUNS, required=runs_required,
                   help="Monte-Carlo runs" + ("" if runs_required else " per cell: mean and 95 %% interval"))
    p.add_argument("--scheduler", metavar="local|tcp://HOST:PORT",
                   help="run on a Dask distributed cluster: 'local' starts one here")
    p.add_argument("--workers", type=WORKERS, help="local parallel workers (default: the cores)")


def register(sub):
    p = sub.add_parser("simulate", help="one closed-loop run: RMS / ITAE of the end-effector error")
    p.add_argument("--law", required=True, choices=sim.LAWS)
    p.add_argument("--trajectory", required=True, metavar="eight|infinity|circle|square|FILE.csv")
    p.add_argument("--gain", type=positive, help="k1 (resolved laws) or k2 = k2_orient (pinv, dls); default 5")
    p.add_argument("--ideal", action="store_true", help=IDEAL_HELP)
    p.add_argument("--seed", type=SEED, default=0, help="seed of the uncertainty, disturbance and noise draws")
    p.add_argument("--duration", type=positive, help="seconds to run (default: the whole trajectory)")
    p.add_argument("--plot", metavar="FILE.png")
    add_plant(p)
    add_robot(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("table2", help="the paper's Table 2: both laws on the four shapes, with figures")
    p.add_argument("--out", metavar="DIR", help="write table2.md, table2.json and the figures here")
    p.add_argument("--gain", type=positive, help="k1 = k2 = k2_orient (default 5)")
    p.add_argument("--seed", type=SEED, default=0)
    add_plant(p)
    add_executor(p)
    add_robot(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_table2)

    p = sub.add_parser("sweep", help="gain sensitivity study (paper Fig. 8)")
    p.add_argument("--gains", type=vector(None, "gains"), default=[2.0, 4.0, 6.0, 8.0, 10.0])
    p.add_argument("--trajectory", default="eight", metavar="eight|infinity|circle|square|FILE.csv")
    p.add_argument("--law", default="resolved", choices=sim.LAWS)
    p.add_argument("--ideal", action="store_true", help=IDEAL_HELP)
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--duration", type=positive, help="seconds to run (default: the whole trajectory)")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--out", metavar="DIR", help="write fig8_sweep.png and sweep.json here")
    add_plant(p, gains=False)
    add_executor(p)
    add_robot(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("montecarlo", help="N seeded runs of one law: mean, std and 95 %% interval per metric")
    p.add_argument("--law", required=True, choices=sim.LAWS)
    p.add_argument("--trajectory", required=True, metavar="eight|infinity|circle|square|FILE.csv")
    p.add_argument("--compare", choices=sim.LAWS, help="also run this law on the same seeds: paired differences")
    p.add_argument("--gain", type=positive, help="every gain of the law (default 5)")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the whole batch")
    p.add_argument("--duration", type=positive, help="seconds to run (default: the whole trajectory)")
    p.add_argument("--ideal", action="store_true", help=IDEAL_HELP)
    p.add_argument("--engine", choices=("c", "python"),
                   help="c: generated step and plant in one C loop (default when the law has a C variant); "
                        "python: the Python reference")
    p.add_argument("--variant", choices=VARIANT_NAMES, help="the generated variant the C engine steps (default f64)")
    add_plant(p)
    add_executor(p, runs_required=True)
    add_robot(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_montecarlo)
