"""`rmc report`: flash, RAM, stack, instructions, estimated cycles, control rate and accuracy for every CPU x law x
variant of the contract (model/contract.py), per robot, plus the timing model's check against published figures.
It returns Markdown and data; the caller writes them (`rmc report --out FILE`, `make bench` into results/)."""
from rmc.codegen.variants import variant
from rmc.model import contract

from . import build as fwbuild
from . import calibrate, measure, toolchain as tc
from .emulator import EmulationError

COMBOS = tuple((variant(v).alias, name) for name in contract.C_LAWS for v in contract.law(name).variants)
FIXED_LAWS = tuple(name for name in contract.C_LAWS if "fx" in contract.law(name).variants)
CALIBRATION_CHECKED = ("__aeabi_fadd", "__aeabi_fmul", "__aeabi_fdiv")
CALIBRATION_TOLERANCE = 0.20  # published figures are approximate averages from an older GCC: ratio within 1 +- 0.2
# the project's cost goals, for the fixed-point step on the M0+ and M3 (docs/firmware.md)
GOALS = {"m0plus_flash_os": 8192, "m0plus_ram_stack": 1024, "m0plus_cycles": 10000, "m3_cycles": 6000,
         "pinv_ratio": 20.0, "m4f_float_cycles": 3500}


def _verdict(ok):
    return "met" if ok else "MISSED"


def goals(rows, robot):
    by = {(r["cpu"], r["variant"], r["law"], r["opt"]): r for r in rows
          if "cycles_max" in r and r.get("robot") == robot}
    lines = []
    r4, p4 = by.get(("cortex-m4f", "float", "resolved", tc.OPT)), by.get(("cortex-m4f", "float", "pinv", tc.OPT))
    if r4:
        lines.append(f"- resolved float on M4F: cycles max {r4['cycles_max']} (goal <= {GOALS['m4f_float_cycles']}: "
                     f"{_verdict(r4['cycles_max'] <= GOALS['m4f_float_cycles'])})"
                     + (f"; pinv float beside it: cycles max {p4['cycles_max']}" if p4 else ""))
    pinv0 = by.get(("cortex-m0plus", "float", "pinv", tc.OPT))
    for law in FIXED_LAWS:
        fx0, fx3 = by.get(("cortex-m0plus", "fixed", law, tc.OPT)), by.get(("cortex-m3", "fixed", law, tc.OPT))
        os0 = by.get(("cortex-m0plus", "fixed", law, "-Os"))
        if fx0:
            lines.append(f"- {law} fixed on M0+: cycles max {fx0['cycles_max']} (goal <= {GOALS['m0plus_cycles']}: "
                         f"{_verdict(fx0['cycles_max'] <= GOALS['m0plus_cycles'])}), RAM + stack "
                         f"{fx0['ram_bytes'] + fx0['stack_bytes']} B (goal <= {GOALS['m0plus_ram_stack']}: "
                         f"{_verdict(fx0['ram_bytes'] + fx0['stack_bytes'] <= GOALS['m0plus_ram_stack'])})")
        if os0:
            lines.append(f"- {law} fixed on M0+ at -Os: flash {os0['flash_bytes']} B (goal <= "
                         f"{GOALS['m0plus_flash_os']}: {_verdict(os0['flash_bytes'] <= GOALS['m0plus_flash_os'])}); "
                         f"the size build: cycles max {os0['cycles_max']}, RAM + stack "
                         f"{os0['ram_bytes'] + os0['stack_bytes']} B")
        if fx3:
            lines.append(f"- {law} fixed on M3: cycles max {fx3['cycles_max']} (goal <= {GOALS['m3_cycles']}: "
                         f"{_verdict(fx3['cycles_max'] <= GOALS['m3_cycles'])})")
        if fx0 and pinv0:
            ratio = pinv0["cycles_median"] / fx0["cycles_median"]
            lines.append(f"- pinv float / {law} fixed on M0+: {ratio:.1f}x the cycles (goal >= {GOALS['pinv_ratio']:g}x: "
                         f"{_verdict(ratio >= GOALS['pinv_ratio'])})")
    return lines


def plan(robots, full_robots=1):
    """(cpu, variant, law, robot, opt) to measure: every combination for the first full_robots robots (and
    -Os builds of the fixed-point laws on the M0+), the M0+ fixed-point and float rows for the others."""
    runs = []
    for i, robot in enumerate(robots):
        if i < full_robots:
            runs += [(cpu, variant, law, robot, tc.OPT) for cpu in tc.CPUS for variant, law in COMBOS]
        else:
            runs += [("cortex-m0plus", variant, law, robot, tc.OPT) for variant, law in COMBOS
                     if variant in ("fixed", "float")]
        runs += [("cortex-m0plus", "fixed", law, robot, "-Os") for law in FIXED_LAWS]
    return runs


def row(r):
    if "unavailable" in r:
        return (f"| {r['robot']} | {r['cpu']} | {r['law']} | {r['variant']} | {r['opt']} | not built: "
                f"{r['unavailable']} |||||||| |")
    return (f"| {r['robot']} | {r['cpu']} | {r['law']} | {r['variant']} | {r['opt']} | {r['flash_bytes']} | "
            f"{r['ram_bytes']} | {r['stack_bytes']} | {r['instructions_median']} | {r['cycles_median']} | "
            f"{r['cycles_max']} | {r['max_control_rate_hz'] / 1e3:.2f} | {r['max_abs_diff_xi_vs_double']:.2e} |")


def _key(r):
    return r.get("robot"), r.get("cpu"), r.get("law"), r.get("variant"), r.get("opt")


def beside(rows, before):
    """Markdown: the rows' flash and max cycles beside those of an earlier report ({"rows", "revision"})."""
    old = {_key(r): r for r in before["rows"] if "cycles_max" in r}
    out = [f"Beside the earlier figures (revision {before['revision']}):", "",
           "| robot | CPU | law | variant | opt | flash B before | flash B now | cycles max before | cycles max now "
           "| now / before |", "|---|---|---|---|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        b = old.get(_key(r))
        if b and "cycles_max" in r:
            out.append(f"| {' | '.join(str(x) for x in _key(r))} | {b['flash_bytes']} | {r['flash_bytes']} | "
                       f"{b['cycles_max']} | {r['cycles_max']} | {r['cycles_max'] / b['cycles_max']:.2f} |")
    return out if len(out) > 4 else []


def run(robots, trajectory, samples=50, full_robots=1, progress=None, before=None):
    """(Markdown, data) of the firmware table for robots over samples of trajectory; before: an earlier report's
    {"rows", "revision"}, shown beside."""
    rows = []
    runs = plan(robots, full_robots)
    for k, (cpu, variant, law, robot, opt) in enumerate(runs):
        if progress:
            progress(f"report: {k + 1}/{len(runs)} {robot.name} {cpu} {law} {variant} {opt}")
        try:
            rows.append(measure.measure(cpu, variant, law, robot, trajectory, samples, opt))
        except (fwbuild.BuildError, tc.ToolchainError, EmulationError, ValueError) as e:
            rows.append({"cpu": cpu, "variant": variant, "law": law, "robot": robot.name, "opt": opt,
                         "unavailable": str(e).splitlines()[0][:160]})
    cal = calibrate.measure()
    rate_laws = [name for name in contract.C_LAWS if contract.law(name).rate]
    md = ["## Firmware: footprint and estimated cycles on Cortex-M", "",
          f"Trajectory `{getattr(trajectory, 'name', 'trajectory')}`, {samples} steps per row; GCC `{tc.OPT}` "
          "unless stated, newlib-nano; cycles from the TRM timing model at zero wait states (docs/firmware.md); "
          "rate = clock / max cycles. Accuracy: largest |xi - xi_double_python| over the samples (m/s, rad/s). "
          f"{', '.join(rate_laws)}: each sample follows {measure.WARM_UP_STEPS} unpriced steps at its control rate. "
          "Parts: " + ", ".join(f"{c.name} = {c.part} at {c.clock_hz / 1e6:g} MHz" for c in tc.CPUS.values()) + ".",
          "", "| robot | CPU | law | variant | opt | flash B | RAM B | stack B | instructions median | cycles median "
          "| cycles max | rate kHz | accuracy |", "|---|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    md += [row(r) for r in rows]
    for law in FIXED_LAWS:
        head = next((r for r in rows if r.get("cpu") == "cortex-m0plus" and r.get("variant") == "fixed"
                     and r.get("law") == law and r.get("opt") == tc.OPT and r.get("robot") == robots[0].name
                     and "cycles_max" in r), None)
        if head:
            md += ["", f"Where the {law} fixed step spends its cycles on M0+ ({robots[0].name}; estimated cycles "
                   "per step, own blocks): " + ", ".join(
                       f"`{k}` {v} ({head['calls_per_step_by_function'].get(k, 0):g} calls)"
                       for k, v in head["cycles_per_step_by_function"].items())
                   + "; flash by origin: " + ", ".join(f"{k} {v}" for k, v in head["footprint_by_origin"].items())
                   + "."]
    for robot in robots:
        md += ["", f"Goals, {robot.name}:", *goals(rows, robot.name)]
    if before:
        md += [""] + beside(rows, before)
    md += ["", f"Timing model check on Cortex-M0+ against {calibrate.PUBLISHED_SOURCE}; estimated = mean over "
           f"{cal[0]['samples']} random non-exceptional arguments + 3 cycles for the caller's BL:", "",
           "| routine | published cycles | estimated cycles | ratio |", "|---|---:|---:|---:|"]
    md += [f"| `{c['routine']}` | {c['published_cycles']} | {c['estimated_cycles']} | {c['ratio']:.2f} |" for c in cal]
    data = {"rows": rows, "calibration": cal, "trajectory": getattr(trajectory, "name", "trajectory"),
            "samples": samples, "opt": tc.OPT, "robots": [r.name for r in robots]}
    return "\n".join(md) + "\n", data
