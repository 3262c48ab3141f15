"""Code generation and software-in-the-loop subcommands: `rmc codegen`, `rmc sil`."""
from rmc.codegen.variants import NAMES as VARIANTS
from rmc.model import contract

from .cli import Unreachable, UsageError, add_robot, emit, progress, robot_of, writable_dir

IDEAL_HELP = "no model uncertainty and no disturbance (the actuator limits stay)"


def controller_of(args, robot):
    """The generated controller --law x --variant names (a usage error when that combination does not exist)."""
    from rmc.codegen import controller
    try:
        controller.check(args.law, args.variant)
    except ValueError as e:
        raise UsageError(f"argument --law/--variant: {e}") from None
    return controller.generate(args.law, args.variant, robot, budgets_of(args))


def budgets_of(args):
    """The --budget values as the generator takes them (sorted items; empty without --budget)."""
    text = getattr(args, "budget", None)
    if text is None:
        return ()
    from rmc.codegen import budget
    from rmc.codegen.variants import variant
    if not variant(args.variant).fixed:
        raise UsageError("argument --budget: only the fixed-point variant (fx) has an error budget")
    try:
        return tuple(sorted(budget.budgets_of(text).items()))
    except ValueError as e:
        raise UsageError(f"argument --budget: {e}") from None


def cmd_codegen(args):
    from rmc.codegen import folder
    robot = robot_of(args)
    out = writable_dir(args.out, "--out")
    ctrl = controller_of(args, robot)
    try:
        paths = folder.write(out, folder.files(ctrl), force=args.force)
    except folder.FolderError as e:
        raise UsageError(f"argument --out: {e}") from None
    result = {"robot": robot.name, "law": ctrl.law.name, "variant": ctrl.variant.name, "prefix": ctrl.prefix,
              "files": [str(p) for p in paths]}
    if ctrl.formats:
        from rmc.codegen import budget, fixed
        result["frac_bits"] = ctrl.formats
        b = fixed.plan(ctrl.law.name, robot, ctrl.budgets).budget
        result["error_budget"] = {"method": budget.METHOD, "samples": b.samples, "outputs": b.summary()}
    emit(args, result, text="\n".join(str(p) for p in paths))


def cmd_sil(args):
    from rmc.host import sil

    from .cmd_sim import check_trajectory, load_trajectory
    robot = robot_of(args)
    ctrl = controller_of(args, robot)
    trajectory = load_trajectory(args.trajectory)
    check_trajectory(robot, trajectory, (ctrl.law.name,))
    try:
        result = sil.run(robot, ctrl.law.name, ctrl.variant.name, trajectory, ideal=args.ideal)
    except ValueError as e:
        raise Unreachable(str(e)) from None
    emit(args, result, text="\n".join(f"{k}: {v}" for k, v in result.items()))


def _law_variant(p):
    p.add_argument("--variant", required=True, choices=VARIANTS, help="f64|f32|fx (aliases double|float|fixed)")
    p.add_argument("--law", default="resolved", choices=contract.C_LAWS,
                   help="resolved (default), resolved_fd (difference feedforward) or pinv (f64, f32)")


def register(sub):
    p = sub.add_parser("codegen", help="write a controller's folder: C sources, header, runtime, CMake, example, "
                                       "golden vectors, README, robot file")
    _law_variant(p)
    p.add_argument("--out", required=True, help="output directory (created if needed)")
    p.add_argument("--force", action="store_true", help="overwrite files in --out that rmc did not write")
    p.add_argument("--budget", metavar="KIND=VALUE[,...]",
                   help="fx: the error budget per output kind (base m, heading and joint rad, xi SI; default "
                        + ",".join(f"{k}={v:g}" for k, v in contract.ERROR_BUDGETS.items())
                        + "): the arithmetic of every node follows from it")
    add_robot(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_codegen)

    p = sub.add_parser("sil", help="closed loop with the C controller beside the Python reference")
    _law_variant(p)
    p.add_argument("--trajectory", required=True, help="a built-in trajectory name or a CSV file")
    p.add_argument("--ideal", action="store_true", help=IDEAL_HELP)
    add_robot(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_sil)
