"""Build the bare-metal image of one CPU x variant x law, and the step-only link the footprint is read from.

The generated controller comes from `rmc codegen` into build/gen/<ctrl>/ (the same sources the host build
compiles; the fixed-point runtime is compiled from codegen/runtime/ in place, never copied). The image is
startup.c + control_loop.c + layout.c + the controller; the step-only link is the controller alone with
--gc-sections from rmc_<ctrl>_step and rmc_<ctrl>_init, so it holds exactly the code and data they reach.

    python -m firmware.build --cpu cortex-m0plus --variant fixed --law resolved     (what `make firmware` runs)
"""
import argparse
import hashlib
from dataclasses import dataclass
import os
import pathlib
import subprocess
import sys

from . import toolchain as tc

VARIANTS = {"fixed": "fx", "float": "f32", "double": "f64"}
LAWS = ("resolved", "resolved_fd", "pinv")  # resolved_fd: difference feedforward
RUNTIME = tc.ROOT / "codegen" / "runtime"
FIRMWARE_SOURCES = ("startup.c", "control_loop.c", "layout.c")
# A directory holding rmc_<ctrl>.c/.h (and any helper .c named after the controller) to build instead of
# running `rmc codegen`: for trying the firmware against other sources during development.
SOURCES_ENV = "RMC_FW_SOURCES"


class BuildError(RuntimeError):
    pass


@dataclass(frozen=True)
class Image:
    cpu: tc.Cpu
    variant: str
    law: str
    ctrl: str              # e.g. resolved_fx
    elf: pathlib.Path      # the full image: vector table, reset handler, control loop
    step_elf: pathlib.Path  # the controller alone, linked from its step
    objects: tuple          # the controller's objects (with their .su stack-usage files)
    header: pathlib.Path    # the controller's public header (states the fixed-point scalings)


def ctrl_name(variant, law):
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; choose one of {', '.join(VARIANTS)}")
    if law not in LAWS:
        raise ValueError(f"unknown law {law!r}; choose one of {', '.join(LAWS)}")
    if law == "pinv" and variant == "fixed":
        raise ValueError("the conventional (pinv) law has no fixed-point variant (docs/c-api.md)")
    return f"{law}_{VARIANTS[variant]}"


def generate(variant, law, out_dir):
    """Run `rmc codegen` for the controller into out_dir (unless RMC_FW_SOURCES names a directory)."""
    override = os.environ.get(SOURCES_ENV)
    if override:
        return pathlib.Path(override)
    out_dir.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "rmc", "codegen", "--variant", variant, "--law", law, "--out", str(out_dir)]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=tc.ROOT)
    if p.returncode != 0:
        raise BuildError(f"`rmc codegen --variant {variant} --law {law}` failed: "
                         f"{(p.stderr.strip().splitlines() or ['no message'])[-1]}")
    return out_dir


def controller_sources(src_dir, ctrl):
    """The controller's own C files (never an example main) and, for fixed point, the runtime's."""
    header = src_dir / f"rmc_{ctrl}.h"
    if not header.exists():
        raise BuildError(f"{header} not found: the code generator did not write controller {ctrl}")
    files = sorted(p for p in src_dir.glob("*.c") if ctrl in p.stem and "example" not in p.stem and "main" not in p.stem)
    includes = [src_dir]
    if ctrl.endswith("_fx") and RUNTIME.is_dir():
        files += sorted(RUNTIME.glob("*.c"))
        includes.append(RUNTIME)
    return files, includes


def build(cpu_name, variant, law, opt=tc.OPT):
    target = tc.cpu(cpu_name)
    ctrl = ctrl_name(variant, law)
    src_dir = generate(variant, law, tc.ROOT / "build" / "gen" / ctrl)
    tag = "" if opt == tc.OPT else opt.replace("-", "_")
    if os.environ.get(SOURCES_ENV):  # other sources build apart, never over the generated ones' objects
        tag += "-" + hashlib.sha1(str(src_dir.resolve()).encode()).hexdigest()[:8]
    out = tc.BUILD / f"{target.name}-{ctrl}{tag}"
    files, includes = controller_sources(src_dir, ctrl)
    objs = tuple(tc.compile_c(target, f, out / "obj" / (f.stem + ".o"), includes=includes, opt=opt) for f in files)
    fw_defines = (f"RMC_FW_CTRL={ctrl}", f"RMC_FW_LAW_{law}", f'RMC_FW_HEADER="rmc_{ctrl}.h"')
    fw_objs = [tc.compile_c(target, tc.FIRMWARE / f, out / "obj" / (pathlib.Path(f).stem + ".o"),
                            defines=fw_defines, includes=[*includes, tc.FIRMWARE], opt=opt) for f in FIRMWARE_SOURCES]
    elf = tc.link(target, [*fw_objs, *objs], out / "image.elf", keep=("rmc_fw_layout",))
    api = f"rmc_{ctrl}"
    step_elf = tc.link(target, objs, out / "step.elf", entry=f"{api}_step", keep=(f"{api}_init",))
    return Image(target, variant, law, ctrl, elf, step_elf, objs, src_dir / f"rmc_{ctrl}.h")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m firmware.build", description="build one firmware image")
    ap.add_argument("--cpu", required=True, choices=sorted(tc.CPUS))
    ap.add_argument("--variant", required=True, choices=sorted(VARIANTS))
    ap.add_argument("--law", default="resolved", choices=LAWS)
    ap.add_argument("--opt", default=tc.OPT, choices=("-O2", "-Os", "-O3"))
    args = ap.parse_args(argv)
    try:
        img = build(args.cpu, args.variant, args.law, args.opt)
    except (ValueError, BuildError, tc.ToolchainError) as e:
        print(f"firmware: error: {e}", file=sys.stderr)
        return 2
    from .measure import FLASH_SECTIONS, RAM_SECTIONS, section_sizes
    sizes = section_sizes(img.elf)
    print(f"{img.elf}: flash {sum(sizes.get(x, 0) for x in FLASH_SECTIONS)} B, "
          f"RAM {sum(sizes.get(x, 0) for x in RAM_SECTIONS)} B (static; stack from the top of RAM)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
