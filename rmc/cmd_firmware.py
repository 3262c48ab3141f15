"""rmc footprint | cycles | pil | report: the controller compiled for Cortex-M and run on an emulated core."""
from rmc.codegen.variants import NAMES as VARIANTS
from rmc.model import contract

from .cli import (Unreachable, UsageError, add_robot, bounded_int, emit, load_robot, note, positive, progress,
                  robot_of, writable_file)

CPUS = ("cortex-m0plus", "cortex-m3", "cortex-m4f")
SAMPLES = bounded_int(1, 10000)


def _checked(args, robot):
    """The trajectory (loaded and checked) and the controller's law x variant, before any work."""
    from .cmd_codegen import controller_of
    from .cmd_sim import check_trajectory, load_trajectory
    ctrl = controller_of(args, robot)
    trajectory = load_trajectory(args.trajectory)
    check_trajectory(robot, trajectory, (ctrl.law.name,))
    return ctrl, trajectory


def _failures():
    from rmc.firmware import build, toolchain
    from rmc.firmware.emulator import EmulationError
    return build.BuildError, toolchain.ToolchainError, EmulationError


def _measure(args):
    from rmc.firmware import measure
    robot = robot_of(args)
    ctrl, trajectory = _checked(args, robot)
    try:
        return measure.measure(args.cpu, ctrl.variant.name, ctrl.law.name, robot, trajectory, args.samples,
                               "-" + args.opt, progress=progress(f"{args.command} {args.cpu} {ctrl.prefix}"))
    except _failures() as e:
        raise Unreachable(str(e).splitlines()[0]) from None


def cmd_footprint(args):
    r = _measure(args)
    keys = ("cpu", "variant", "law", "robot", "part", "opt", "flash_bytes", "ram_bytes", "stack_bytes",
            "stack_bytes_static_frame", "footprint_by_origin", "image_flash_bytes", "image_ram_bytes", "trajectory",
            "samples")
    emit(args, {k: r[k] for k in keys}, f"{r['cpu']} {r['law']} {r['variant']} ({r['robot']}): flash "
                                        f"{r['flash_bytes']} B, RAM {r['ram_bytes']} B, stack {r['stack_bytes']} B")


def cmd_cycles(args):
    r = _measure(args)
    keys = ("cpu", "variant", "law", "robot", "opt", "trajectory", "samples", "instructions_median",
            "instructions_max", "cycles_median", "cycles_max", "cycles_min", "instruction_classes_per_step",
            "cycles_per_step_by_function", "calls_per_step_by_function", "clock_hz", "max_control_rate_hz",
            "timing_model")
    emit(args, {k: r[k] for k in keys}, f"{r['cpu']} {r['law']} {r['variant']} ({r['robot']}): "
                                        f"{r['instructions_median']} instructions, {r['cycles_median']} cycles "
                                        f"median, {r['cycles_max']} max per step")


def cmd_pil(args):
    from rmc.firmware import pil
    from rmc.host import ccontroller

    from .cmd_sim import check_duration
    robot = robot_of(args)
    ctrl, trajectory = _checked(args, robot)
    check_duration(args, trajectory)
    try:
        r = pil.run(args.cpu, trajectory, robot, ctrl.law.name, ctrl.variant.name, ideal=args.ideal,
                    duration=args.duration, host=ccontroller.CController,
                    progress=progress(f"pil {args.cpu} {ctrl.prefix} {trajectory.name}"))
    except _failures() as e:
        raise Unreachable(str(e).splitlines()[0]) from None
    except ValueError as e:
        raise Unreachable(str(e)) from None
    emit(args, r)


def cmd_report(args):
    from rmc.files import write_atomic
    from rmc.firmware import report

    from .cmd_sim import check_trajectory, load_trajectory
    out = writable_file(args.out, "--out") if args.out else None
    before = _before(args.before) if args.before else None
    from rmc.model.robot import DEFAULT_NAME
    robots = [load_robot(spec) for spec in (args.robot or [DEFAULT_NAME])]
    trajectory = load_trajectory(args.trajectory)
    for robot in robots:
        check_trajectory(robot, trajectory, contract.C_LAWS)
    md, data = report.run(robots, trajectory, samples=args.samples, full_robots=1 if args.robot is None else
                          len(robots), progress=note, before=before)
    if out:
        write_atomic(out, md)
        note(f"report: wrote {out}")
    emit(args, data, md)


def _before(path):
    """The rows of an earlier report: `rmc report --json` output or a results.json (its "firmware" section)."""
    import json
    try:
        data = json.loads(open(path, encoding="utf-8").read())
        rows = (data["firmware"] if "firmware" in data else data)["rows"]
        if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
            raise TypeError("rows is not a list of objects")
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise UsageError(f"argument --before: {path}: not an earlier report ({e})") from None
    return {"rows": rows, "revision": (data.get("firmware") or data).get("revision", path)}


def _target_args(p, variant_default=None):
    p.add_argument("--cpu", required=True, choices=CPUS)
    p.add_argument("--variant", choices=VARIANTS, required=variant_default is None, default=variant_default,
                   help="fixed|float|double (aliases fx|f32|f64)")
    p.add_argument("--law", choices=contract.C_LAWS, default="resolved")
    add_robot(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")


def register(sub):
    p = sub.add_parser("footprint", help="flash, RAM and stack of the compiled step on a Cortex-M")
    _target_args(p)
    p.add_argument("--opt", choices=("O2", "Os", "O3"), default="O2", help="GCC optimisation level (default O2)")
    p.add_argument("--trajectory", default="circle", help="trajectory the stack is measured over (name or CSV)")
    p.add_argument("--samples", type=SAMPLES, default=50, help="steps over one run of the trajectory (1-10000)")
    p.set_defaults(func=cmd_footprint)

    p = sub.add_parser("cycles", help="estimated cycles per step on an emulated Cortex-M")
    _target_args(p)
    p.add_argument("--opt", choices=("O2", "Os", "O3"), default="O2", help="GCC optimisation level (default O2)")
    p.add_argument("--trajectory", default="circle", help="trajectory name or CSV file")
    p.add_argument("--samples", type=SAMPLES, default=100, help="steps over one run of the trajectory (1-10000)")
    p.set_defaults(func=cmd_cycles)

    p = sub.add_parser("pil", help="closed-loop simulation with the emulated ARM binary as the controller")
    _target_args(p, variant_default="fixed")
    p.add_argument("--trajectory", required=True, help="trajectory name or CSV file")
    p.add_argument("--ideal", action="store_true", help="no model uncertainty and no disturbance (the actuator "
                                                        "limits stay)")
    p.add_argument("--duration", type=positive, default=None, help="seconds to simulate (default: the whole run)")
    p.set_defaults(func=cmd_pil)

    p = sub.add_parser("report", help="footprint and cycle table of every CPU x law x variant (Markdown on stdout)")
    p.add_argument("--samples", type=SAMPLES, default=50, help="steps per row (1-10000)")
    p.add_argument("--trajectory", default="circle")
    p.add_argument("--out", metavar="FILE", help="also write the Markdown report to FILE")
    p.add_argument("--before", metavar="FILE", help="an earlier report (--json output, or results.json) to show "
                   "the figures beside")
    add_robot(p, multiple=True)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_report)
