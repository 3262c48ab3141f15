"""The short README of a generated folder (codegen/folder.py), written from the controller's contract."""
from rmc.model.contract import SAFE_BITS, STATUS_BITS

from . import runtime

WHAT_TO_DO = {
    "UNREACHABLE": "the target is outside the arm's workspace: the command is zero; replan the trajectory",
    "HEADING_HELD": "informational: the planar speed is near zero and the heading is held",
    "WRIST_SINGULAR": "informational: q6 comes from the seed",
    "NONFINITE_INPUT": "a NaN or inf went in: the command is zero; check the sensors and the trajectory",
    "BAD_STATE": "the state was corrupted or a pointer is null: the command is zero; call init again",
    "OUT_OF_DOMAIN": "an input or state element is outside the declared domain: the command is zero; wrap angles, "
                     "keep the trajectory inside the domain",
    "SATURATED": "fixed point: some arithmetic saturated (near a singularity, or a history jump): the command is as "
                 "computed; treat it as a fault",
    "NONFINITE_RESULT": "a result overflowed: the command is zero",
    "LIMITED": "the command exceeded an actuator limit and was scaled down as a whole: normal near the limits; "
               "persistent LIMITED means the trajectory is too fast for the robot",
}


def _files(ctrl):
    p = ctrl.prefix
    rows = [(f"{p}.h", "the interface: structs, status bits, lengths, domain, limits" +
             (", FRAC_BITS scalings" if ctrl.variant.fixed else "")), (f"{p}.c", "the step")]
    if ctrl.variant.fixed:
        rows.append(("rmc_fx_runtime.h, rmc_fx_*.c", "the integer runtime the step calls (versioned with it)"))
    if ctrl.variant.kernels:
        rows.append((runtime.F32_HEADER, "the inline float kernels the step calls instead of libm (versioned with it)"))
    rows += [(f"{p}.cmake", f"static library target `{p}` (C99) and the example target"),
             ("CMakeLists.txt", "includes every rmc_*.cmake here (`add_subdirectory` this folder)"),
             (f"rmc_example_{ctrl.law.name}_{ctrl.variant.name}.c", "runs the golden vectors, prints PASS or FAIL"),
             (f"rmc_golden_{ctrl.law.name}.txt", "golden vectors from the Python reference (SI units)"),
             (f"rmc_robot_{ctrl.robot.name}.toml", "the robot description the step was generated for"),
             ("rmc_manifest.json", "what rmc wrote here (rmc codegen refuses to overwrite other files)")]
    return ["| file | what |", "|---|---|"] + [f"| `{a}` | {b} |" for a, b in rows]


def _fields(ctrl):
    law = ctrl.law
    head = "| struct | field | elements | units | meaning |" + (" FRAC_BITS |" if ctrl.variant.fixed else "")
    out = [head, "|---|---|---:|---|---|" + ("---:|" if ctrl.variant.fixed else "")]
    for kind, fields in (("input", law.inputs), ("state", law.state), ("output", law.outputs)):
        for fl in fields:
            frac = ""
            if ctrl.variant.fixed:
                frac = f" {ctrl.formats[fl.name]} |" if fl.name in ctrl.formats else " (int8) |"
            out.append(f"| {kind} | `{fl.name}` | {fl.length} | {fl.unit_text() or '-'} | {fl.comment} |{frac}")
    return out


def _building(ctrl):
    p = ctrl.prefix
    srcs = " ".join(ctrl.sources)
    ex = f"rmc_example_{ctrl.law.name}_{ctrl.variant.name}"
    out = ["```sh", "cmake -S . -B build && cmake --build build && ./build/" + ex,
            f"# or by hand: cc -std=c99 -O2 -c {srcs}", f"#            cc -std=c99 -O2 {ex}.c {srcs} -lm -o {ex}",
            "```", "",
            "The sources are C99 and build warning-free with `-std=c99 -Wall -Wextra -Wpedantic -Wconversion -Werror`"
            + (" (float: also `-Wdouble-promotion`)" if ctrl.variant.name == "f32" else "") +
            f". Only `{p}_init` and `{p}_step`" + (" and the `rmc_fx_*` runtime functions" if ctrl.variant.fixed
                                                      else "") + " have external linkage; no malloc, no static state."]
    if ctrl.variant.fixed:
        out += ["", "At `-Os` the step runs its arithmetic from a byte table: smaller, and several times slower, "
                "with the same integers. `-DRMC_FX_TABLE_STEP=0` keeps the straight-line step at any level, "
                "`-DRMC_FX_TABLE_STEP=1` takes the table at any level."]
    if not ctrl.variant.fixed:
        out += ["", "Build without `-ffast-math` or `-ffinite-math-only`: they let the compiler drop the step's NaN "
                "and infinity checks" + ("; and without `-ffp-contract=fast` (GCC's default outside ISO C mode) "
                                         "if the bits should match another target's" if ctrl.variant.kernels
                                         else "") + "."]
    return out


def _fixed_point(ctrl):
    if not ctrl.variant.fixed:
        return []
    P = ctrl.prefix.upper()
    return ["## Fixed point", "",
            f"Every real field is an `int32_t` x with value = x / 2^n, n = `{P}_<FIELD>_FRAC_BITS`:",
            "", "```c", f"in.eta[0] = (int32_t)lround(x_v * (1 << {P}_ETA_FRAC_BITS));   /* SI to integer */",
            f"double u = out.xi[0] / (double)(1L << {P}_XI_FRAC_BITS);         /* integer to SI */", "```", "",
            "(Round to nearest; the firmware itself needs no floating point: scale with shifts.) The branch signs are "
            "plain `int8_t` +1 or -1.", ""] + _accuracy(ctrl)


def _accuracy(ctrl):
    from . import budget, fixed
    b = fixed.plan(ctrl.law.name, ctrl.robot, ctrl.budgets).budget
    out = ["### Accuracy (error budget)", "",
           "How far each output may be from the exact law at the inputs the integers represent:", "",
           "| output | budget | budgeted part | floor | met | predicted bound (whole step) | + interface |",
           "|---|---:|---:|---:|---|---:|---:|"]
    for name, g in b.summary().items():
        out.append(f"| `{name}` | {budget_text(g['budget'])} | {g['budgeted']:.2g} | {g['floor']:.2g} | "
                   f"{'yes' if g['met'] else 'no'} | {g['predicted']:.2g} | {g['interface']:.2g} |")
    return out + ["", f"SI units (m, rad, m/s, rad/s). Predicted bound: {budget.METHOD}; {b.samples} samples. "
                  "Budgeted part: the bound without the errors that telescope in a difference of the stored history "
                  "(docs/fixed-point.md); floor: that part with every node at its most accurate arithmetic; at "
                  f"samples where it is over the budget the generator aims at {budget.FLOOR_FACTOR:g} x that "
                  "sample's floor. Budget none: the stored element has no sampled effect on the next step."]


def _status(ctrl):
    safe = [name for name, bit, _ in STATUS_BITS if bit & SAFE_BITS]
    out = ["| bit | name | what the caller must do |", "|---|---|---|"]
    out += [f"| 0x{bit:03x} | `RMC_STATUS_{name}` | {WHAT_TO_DO[name]} |" for name, bit, _ in STATUS_BITS]
    law = ctrl.law
    reset = (f" A safe command also sets {', '.join(f'`{k} = {v:g}`' for k, v in sorted(law.reset_on_safe.items()))}."
             if law.reset_on_safe else "")
    return out + ["", f"On any of {', '.join('`' + s + '`' for s in safe)} the step writes the safe command "
                  "(zero rates" + (", `eta_d` = the measured `eta`" if "eta_d" in law.safe else "") +
                  ") and keeps the state." + reset]


def _use(ctrl):
    p, P, law = ctrl.prefix, ctrl.prefix.upper(), ctrl.law
    rate = (f"Call the step at exactly {law.rate:g} Hz (`{P}_RATE_HZ`): its feedforward is a difference over the "
            "last two steps, made for that period." if law.rate else "Call the step once per control period.")
    return ["```c", f'#include "{p}.h"', f"static {p}_state state;", f"{p}_init(&state);            /* once */",
            f"uint32_t status = {p}_step(&in, &state, &out);   /* every period */", "```", "", rate,
            f"The inputs must lie inside the declared domain (`{P}_<FIELD>_MIN` / `_MAX`): in particular wrap the "
            "measured angles to within four turns. The command is within the actuator limits "
            f"(`{P}_{law.limited[0].upper()}_LIMIT`): an over-limit command is scaled down as a whole."]


def text(ctrl):
    r = ctrl.robot
    lines = [f"# {ctrl.prefix}: {ctrl.law.title}", "",
             f"Generated by rmc codegen for robot `{r.name}` (parameter digest `{r.digest()}`, "
             f"`rmc_robot_{r.name}.toml`), variant {ctrl.variant.name} ({ctrl.variant.ctype}). Do not edit: "
             "regenerate.", "", "## Files", ""]
    lines += _files(ctrl) + ["", "## Building", ""] + _building(ctrl) + ["", "## Calling it", ""] + _use(ctrl)
    lines += ["", "## Fields (SPEC order)", ""] + _fields(ctrl) + [""]
    fx = _fixed_point(ctrl)
    if fx:
        lines += fx + [""]
    lines += ["## Status word", ""] + _status(ctrl) + [""]
    return "\n".join(lines)


def budget_text(value):
    """A budget as the accuracy tables print it (none: not budgeted)."""
    return "none" if value is None else f"{value:.2g}"
