"""`rmc report`: flash, RAM, stack, instructions, estimated cycles, control rate and accuracy for every
CPU x variant x law, plus the timing model's check against published figures, into the results file."""
from bench import results

from . import build as fwbuild
from . import calibrate, measure, toolchain as tc
from .emulator import EmulationError

COMBOS = (("fixed", "resolved"), ("float", "resolved"), ("double", "resolved"), ("fixed", "resolved_fd"),
          ("float", "resolved_fd"), ("float", "pinv"), ("double", "pinv"))
RESOLVED_LAWS = tuple(measure.laws.RESOLVED_LAWS)  # the exact (jtimes) and the difference feedforward
CALIBRATION_CHECKED = ("__aeabi_fadd", "__aeabi_fmul", "__aeabi_fdiv")
CALIBRATION_TOLERANCE = 0.20  # published figures are approximate averages from an older GCC: ratio within 1 +- 0.2


def _goals(rows):
    by = {(r["cpu"], r["variant"], r["law"]): r for r in rows if "cycles_max" in r and r["opt"] == tc.OPT}
    lines = []
    pinv0 = by.get(("cortex-m0plus", "float", "pinv"))
    for law in RESOLVED_LAWS:
        fx0, fx3 = by.get(("cortex-m0plus", "fixed", law)), by.get(("cortex-m3", "fixed", law))
        if fx0:
            lines.append(f"- {law} fixed on M0+: flash {fx0['flash_bytes']} B (goal <= 6144: "
                         f"{'met' if fx0['flash_bytes'] <= 6144 else 'MISSED'}), RAM + stack "
                         f"{fx0['ram_bytes'] + fx0['stack_bytes']} B (goal <= 1024: "
                         f"{'met' if fx0['ram_bytes'] + fx0['stack_bytes'] <= 1024 else 'MISSED'}), cycles max "
                         f"{fx0['cycles_max']} (goal <= 6000: {'met' if fx0['cycles_max'] <= 6000 else 'MISSED'})")
        else:
            lines.append(f"- {law} fixed on M0+: not measured (the fixed-point variant did not build)")
        if fx3:
            lines.append(f"- {law} fixed on M3: cycles max {fx3['cycles_max']} (goal <= 3000: "
                         f"{'met' if fx3['cycles_max'] <= 3000 else 'MISSED'})")
        if fx0 and pinv0:
            ratio = pinv0["cycles_median"] / fx0["cycles_median"]
            lines.append(f"- pinv float / {law} fixed on M0+: {ratio:.1f}x the cycles (goal >= 20x: "
                         f"{'met' if ratio >= 20 else 'MISSED'})")
    return lines


def run(samples=50, trajectory=measure.DEFAULT_TRAJECTORY):
    rows = []
    runs = [(cpu, variant, law, tc.OPT) for cpu in tc.CPUS for variant, law in COMBOS]
    runs += [("cortex-m0plus", "fixed", law, "-Os") for law in RESOLVED_LAWS]  # size-optimised headline builds
    for cpu, variant, law, opt in runs:
        try:
            rows.append(measure.measure(cpu, variant, law, trajectory, samples, opt))
        except (fwbuild.BuildError, tc.ToolchainError, EmulationError, ValueError) as e:
            rows.append({"cpu": cpu, "variant": variant, "law": law, "opt": opt,
                         "unavailable": str(e).splitlines()[0][:160]})
    cal = calibrate.measure()
    md = ["## Firmware: footprint and estimated cycles on Cortex-M", "",
          f"Trajectory `{trajectory}`, {samples} steps per row; GCC `{tc.OPT}`, newlib-nano; cycles from the "
          "TRM timing model at zero wait states (docs/firmware.md); rate = clock / max cycles. Accuracy: largest "
          "|xi - xi_double_python| over the samples (m/s, rad/s). resolved_fd (difference feedforward): each "
          f"sample follows {measure.WARM_UP_STEPS} unpriced steps at {measure.laws.DEFAULT_RATE:g} Hz. Parts: "
          + ", ".join(f"{c.name} = {c.part} at {c.clock_hz / 1e6:g} MHz" for c in tc.CPUS.values()) + ".", "",
          "| CPU | law | variant | opt | flash B | RAM B | stack B | instructions median | cycles median | cycles max | rate kHz | accuracy |",
          "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if "unavailable" in r:
            md.append(f"| {r['cpu']} | {r['law']} | {r['variant']} | {r['opt']} | not built: {r['unavailable']} |||||||| |")
            continue
        md.append(f"| {r['cpu']} | {r['law']} | {r['variant']} | {r['opt']} | {r['flash_bytes']} | {r['ram_bytes']} | "
                  f"{r['stack_bytes']} | {r['instructions_median']} | {r['cycles_median']} | {r['cycles_max']} | "
                  f"{r['max_control_rate_hz'] / 1e3:.2f} | {r['max_abs_diff_xi_vs_double']:.2e} |")
    for law in RESOLVED_LAWS:
        head = next((r for r in rows if r.get("cpu") == "cortex-m0plus" and r.get("variant") == "fixed"
                     and r.get("law") == law and r.get("opt") == tc.OPT and "cycles_max" in r), None)
        if head:
            md += ["", f"Where the {law} fixed step spends its cycles on M0+ (estimated cycles per step, own "
                   "blocks): " + ", ".join(f"`{k}` {v} ({head['calls_per_step_by_function'].get(k, 0):g} calls)"
                                          for k, v in head["cycles_per_step_by_function"].items())
                   + "; flash by origin: " + ", ".join(f"{k} {v}" for k, v in head["footprint_by_origin"].items())
                   + "."]
    md += ["", "Goals (issue 6):", *_goals(rows), "",
           f"Timing model check on Cortex-M0+ against {calibrate.PUBLISHED_SOURCE}; estimated = mean over "
           f"{cal[0]['samples']} random non-exceptional arguments + 3 cycles for the caller's BL:", "",
           "| routine | published cycles | estimated cycles | ratio |", "|---|---:|---:|---:|"]
    md += [f"| `{c['routine']}` | {c['published_cycles']} | {c['estimated_cycles']} | {c['ratio']:.2f} |" for c in cal]
    md.append("")
    md.append(f"Machine: {results.machine()}; revision {results.git_revision()}.")
    data = {"rows": rows, "calibration": cal, "trajectory": trajectory, "samples": samples, "opt": tc.OPT}
    text = "\n".join(md)
    results.write_section("firmware", text, data)
    return text, data


if __name__ == "__main__":
    print(run()[0])
