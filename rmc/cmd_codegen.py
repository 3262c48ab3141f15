"""Code generation and software-in-the-loop subcommands: `rmc codegen`, `rmc sil`."""

from codegen.interface import LAWS, canonical_variant

from .cli import UsageError, emit

FLOAT_VARIANTS = ("f64", "f32")
VARIANT_CHOICES = ("f64", "f32", "fx", "double", "float", "fixed")


def variant_of(text, law):
    v = canonical_variant(text)
    if v not in FLOAT_VARIANTS + ("fx",):
        raise UsageError(f"argument --variant: {text!r} is not one of {', '.join(VARIANT_CHOICES)}")
    if law not in LAWS:
        raise UsageError(f"argument --law: {law!r} is not one of {', '.join(LAWS)}")
    from .cmd_fixed import FIXED_LAWS
    if v == "fx" and law not in FIXED_LAWS:
        raise UsageError(f"argument --law: the fixed-point variant exists for {', '.join(map(repr, FIXED_LAWS))} "
                         f"only, not {law!r}")
    return v


def cmd_codegen(args):
    from codegen import write
    variant = variant_of(args.variant, args.law)
    if variant == "fx":  # its own generator (codegen/fixed.py, issue 5)
        from .cmd_fixed import result, write_fixed
        paths = write_fixed(args.out, args.law)
        emit(args, result(paths, args.law), text="\n".join(str(p) for p in paths))
        return
    try:
        paths = write.write(args.out, write.files(args.law, variant))
    except OSError as e:
        raise UsageError(f"argument --out: cannot write {args.out}: {e.strerror or e}") from None
    emit(args, {"law": args.law, "variant": variant, "files": [str(p) for p in paths]},
         text="\n".join(str(p) for p in paths))


def cmd_sil(args):
    from host import sil

    from .cmd_sim import check_reachable, load_trajectory
    variant = variant_of(args.variant, args.law)  # fx: the fixed-point laws
    if variant != "fx" and args.law not in sil.LAWS:
        raise UsageError(f"argument --law: {args.law!r} is not one of {', '.join(sil.LAWS)}")
    trajectory = load_trajectory(args.trajectory)
    check_reachable(trajectory)
    if variant == "fx":
        from host import fx_sil
        result = fx_sil.run(trajectory, ideal=args.ideal, law=args.law)
    else:
        result = sil.run(variant, trajectory, ideal=args.ideal, law=args.law)
    emit(args, result, text="\n".join(f"{k}: {v}" for k, v in result.items()))


def register(sub):
    p = sub.add_parser("codegen", help="write a controller's C sources, header, golden vectors and example main.c")
    p.add_argument("--variant", required=True, help="f64|f32|fx (aliases double|float|fixed)")
    p.add_argument("--law", default="resolved",
                   help="resolved (default), resolved_fd (difference feedforward, 200 Hz) or pinv (f64, f32 only)")
    p.add_argument("--out", required=True, help="output directory (created; files replaced atomically)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_codegen)

    p = sub.add_parser("sil", help="closed loop with the C controller beside the Python reference")
    p.add_argument("--variant", required=True, help="f64|f32|fx (aliases double|float|fixed)")
    p.add_argument("--law", default="resolved", help="resolved (default) or resolved_fd")
    p.add_argument("--trajectory", required=True, help="a built-in trajectory name or a CSV file")
    p.add_argument("--ideal", action="store_true", help="ideal plant (no actuator limits or noise)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_sil)


