"""rmc: resolved-motion control of a vehicle-manipulator, from a CasADi model to verified C for microcontrollers.

SPEC contract: --json prints one JSON object; bad input exits 2 with a one-line message before any work is done
and nothing is written; a computation that cannot be done exits 1. Subcommands live in their own modules
(COMMAND_MODULES), each with register(subparsers) that sets `func` on its parser; every subcommand that computes
takes --robot NAME|FILE."""
import argparse
import importlib
import json
import math
import pathlib
import sys

from . import __version__
from .files import check_writable_dir

COMMAND_MODULES = ["rmc.cmd_model", "rmc.cmd_sim", "rmc.cmd_codegen", "rmc.cmd_firmware"]


class UsageError(Exception):
    """Bad input: exit 2."""


class Unreachable(Exception):
    """A computation that cannot be done: exit 1."""


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line on stderr, exit 2 (argparse prints usage over several lines)
        raise UsageError(message)


def vector(n=None, name="value"):
    """argparse type: comma-separated finite numbers, exactly n of them when n is given."""
    def parse(text):
        parts = text.split(",")
        if n is not None and len(parts) != n:
            raise argparse.ArgumentTypeError(f"expected {n} comma-separated numbers, got {len(parts)}")
        out = []
        for k, p in enumerate(parts):
            try:
                v = float(p)
            except ValueError:
                raise argparse.ArgumentTypeError(f"element {k + 1} {p.strip()!r} is not a number") from None
            if not math.isfinite(v):
                raise argparse.ArgumentTypeError(f"element {k + 1} is {p.strip()}, not a finite number")
            out.append(v)
        return out
    parse.__name__ = name  # argparse names the type in its message
    return parse


def number(text):
    """argparse type: one finite number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def positive(text):
    v = number(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite positive number")
    return v


def bounded_int(lo, hi):
    """argparse type: an integer in [lo, hi]."""
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer from {lo} to {hi}")
        return v
    parse.__name__ = "integer"
    return parse


def add_robot(p, multiple=False):
    from rmc.model.robot import DEFAULT_NAME
    help_text = f"a robot preset (rmc robots) or a robot description file (default {DEFAULT_NAME})"
    if multiple:
        p.add_argument("--robot", action="append", metavar="NAME|FILE", help=help_text + "; may be repeated")
    else:
        p.add_argument("--robot", default=DEFAULT_NAME, metavar="NAME|FILE", help=help_text)


def robot_of(args):
    """The robot --robot names (a preset or a file); a bad one is a usage error naming the key."""
    return load_robot(args.robot)


def load_robot(spec):
    from rmc.model import robot
    try:
        return robot.load(spec)
    except robot.RobotError as e:
        raise UsageError(f"argument --robot: {e}") from None


def writable_file(path, option, suffix=None):
    """Check before any work that `path` can be written (its directory exists and takes files)."""
    p = pathlib.Path(path)
    if suffix and p.suffix.lower() != suffix:
        raise UsageError(f"argument {option}: {path!r} must end in {suffix}")
    if not str(path).strip() or p.is_dir():
        raise UsageError(f"argument {option}: {path!r} is not a file name")
    try:
        check_writable_dir(p.parent if str(p.parent) else ".", f"argument {option}")
    except OSError as e:
        raise UsageError(str(e)) from None
    return p


def writable_dir(path, option):
    """Check before any work that directory `path` exists and takes files, or can be created."""
    if not str(path).strip():
        raise UsageError(f"argument {option}: the directory is an empty path")
    p = pathlib.Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"argument {option}: {path!r} exists and is not a directory")
    existing = p
    while not existing.exists():
        existing = existing.parent
    try:
        check_writable_dir(existing, f"argument {option}")
    except OSError as e:
        raise UsageError(str(e)) from None
    return p


def progress(label):
    """A progress callable(fraction) writing `label: NN%` on stderr: in place on a terminal, else a line per 10 %."""
    tty = sys.stderr.isatty()
    shown = [-1]

    def report(fraction):
        pct = int(fraction * 100)
        if tty:
            print(f"\r{label}: {pct:3d}%", end="\n" if fraction >= 1 else "", file=sys.stderr, flush=True)
        elif pct // 10 > shown[0]:
            shown[0] = pct // 10
            print(f"{label}: {pct}%", file=sys.stderr, flush=True)
    return report


def note(msg):
    print(msg, file=sys.stderr, flush=True)


def to_jsonable(x):
    import numpy as np
    if isinstance(x, dict):
        return {k: to_jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return to_jsonable(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    return x


def emit(args, result, text=None):
    """Print the result: one JSON object with --json, else the given text (or indented JSON)."""
    if getattr(args, "json", False):
        print(json.dumps(to_jsonable(result), allow_nan=False))
    else:
        print(text if text is not None else json.dumps(to_jsonable(result), indent=2, allow_nan=False))


def build_parser():
    parser = Parser(prog="rmc", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"rmc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None):
    try:
        args = build_parser().parse_args(argv)
        args.func(args)
    except UsageError as e:
        print(f"rmc: error: {e}", file=sys.stderr)
        return 2
    except Unreachable as e:
        print(f"rmc: cannot compute: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    return 0
