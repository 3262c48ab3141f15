"""rmc footprint | cycles | pil | report: the controller compiled for Cortex-M and run on an emulated core."""

from .cli import UsageError, Unreachable, emit, positive

CPUS = ("cortex-m0plus", "cortex-m3", "cortex-m4f")
VARIANTS = ("fixed", "float", "double")
LAWS = ("resolved", "resolved_fd", "pinv")


def _positive_int(text):
    import argparse
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive integer")
    return v


def _target_args(p, variant_default=None):
    p.add_argument("--cpu", required=True, choices=CPUS)
    p.add_argument("--variant", choices=VARIANTS, required=variant_default is None, default=variant_default)
    p.add_argument("--law", choices=LAWS, default="resolved")
    p.add_argument("--opt", choices=("O2", "Os", "O3"), default="O2", help="GCC optimisation level (default O2)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _measure(args):
    from firmware import build, measure, toolchain
    from firmware.emulator import EmulationError
    try:
        build.ctrl_name(args.variant, args.law)
        return measure.measure(args.cpu, args.variant, args.law, args.trajectory, args.samples, "-" + args.opt)
    except ValueError as e:  # bad combination or trajectory (TrajectoryError is a ValueError)
        raise UsageError(str(e)) from None
    except (build.BuildError, toolchain.ToolchainError, EmulationError) as e:
        raise Unreachable(str(e).splitlines()[0]) from None


def cmd_footprint(args):
    r = _measure(args)
    keys = ("cpu", "variant", "law", "part", "opt", "flash_bytes", "ram_bytes", "stack_bytes",
            "stack_bytes_static_frame", "footprint_by_origin", "image_flash_bytes", "image_ram_bytes", "trajectory",
            "samples")
    out = {k: r[k] for k in keys}
    emit(args, out, f"{r['cpu']} {r['law']} {r['variant']}: flash {r['flash_bytes']} B, RAM {r['ram_bytes']} B, "
                    f"stack {r['stack_bytes']} B")


def cmd_cycles(args):
    r = _measure(args)
    keys = ("cpu", "variant", "law", "opt", "trajectory", "samples", "instructions_median", "instructions_max",
            "cycles_median", "cycles_max", "cycles_min", "instruction_classes_per_step", "cycles_per_step_by_function", "calls_per_step_by_function",
            "clock_hz",
            "max_control_rate_hz", "timing_model")
    out = {k: r[k] for k in keys}
    emit(args, out, f"{r['cpu']} {r['law']} {r['variant']}: {r['instructions_median']} instructions, "
                    f"{r['cycles_median']} cycles median, {r['cycles_max']} max per step")


def cmd_pil(args):
    from firmware import pil
    try:
        r = pil.run(args.cpu, args.trajectory, variant=args.variant, ideal=args.ideal, duration=args.duration,
                    law=args.law)
    except pil.Unavailable as e:
        raise Unreachable(str(e)) from None
    except ValueError as e:
        raise UsageError(str(e)) from None
    emit(args, r)


def cmd_report(args):
    from firmware import report
    try:
        md, data = report.run(samples=args.samples, trajectory=args.trajectory)
    except ValueError as e:
        raise UsageError(str(e)) from None
    emit(args, data, md)


def register(sub):
    p = sub.add_parser("footprint", help="flash, RAM and stack of the compiled step on a Cortex-M")
    _target_args(p)
    p.add_argument("--trajectory", default="circle", help="trajectory the stack is measured over (name or CSV)")
    p.add_argument("--samples", type=_positive_int, default=50)
    p.set_defaults(func=cmd_footprint)

    p = sub.add_parser("cycles", help="estimated cycles per step on an emulated Cortex-M")
    _target_args(p)
    p.add_argument("--trajectory", default="circle", help="trajectory name or CSV file")
    p.add_argument("--samples", type=_positive_int, default=100, help="steps over one run of the trajectory")
    p.set_defaults(func=cmd_cycles)

    p = sub.add_parser("pil", help="closed-loop simulation with the emulated ARM binary as the controller")
    p.add_argument("--cpu", required=True, choices=CPUS)
    p.add_argument("--trajectory", required=True, help="trajectory name or CSV file")
    p.add_argument("--variant", choices=VARIANTS, default="fixed")
    p.add_argument("--law", choices=LAWS[:2], default="resolved",
                   help="resolved (default) or resolved_fd (difference feedforward)")
    p.add_argument("--ideal", action="store_true", help="no model uncertainty or disturbance in the plant")
    p.add_argument("--duration", type=positive, default=None, help="seconds to simulate (default: the whole run)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_pil)

    p = sub.add_parser("report", help="footprint and cycle table of every CPU x variant x law, into the results file")
    p.add_argument("--samples", type=_positive_int, default=50)
    p.add_argument("--trajectory", default="circle")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_report)
