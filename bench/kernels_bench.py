"""Runtime kernels (codegen/kernels.py): worst error against libm on the host (10^7 inputs each; the one-argument 32-bit
kernels also on every argument of their domain, sin/cos on every 16th binary angle), estimated cycles and stack on
the emulated Cortex-M0+ and M3 (-O2) beside the recorded ones, code bytes, and bit-exactness of 200,000 inputs per
kernel and CPU against the host build. Writes the `kernels` results section."""
from concurrent.futures import ThreadPoolExecutor
import json
import os
import time

from bench.results import git_revision, machine, write_section
from rmc.codegen import kernels
from rmc.firmware import kernels as target
from rmc.host import ctools

CHECK_INPUTS = 10_000_000
BIT_EXACT_INPUTS = 200_000
# one-argument kernels swept over their domain: stride 1 is every argument
SWEEPS = {"rmc_fx_recip": 1, "rmc_fx_sqrt_unit_lo": 1, "rmc_fx_sqrt_unit_hi": 1, "rmc_fx_acos_lo": 1,
          "rmc_fx_acos_hi": 1, "rmc_fx_asin_lo": 1, "rmc_fx_asin_hi": 1, "rmc_fx_sincos_lo": 16,
          "rmc_fx_sincos_mid": 16, "rmc_fx_sincos_hi": 16}
OPT = ["-O2"]


def host_records():
    """{name: {"check": record, "sweep": record or None}} from parallel harness runs (optimised build)."""
    jobs = [("check", k.name) for k in kernels.KERNELS] + [("sweep", name) for name in SWEEPS]
    ctools.kernel_harness(OPT, "O2")  # build once before the parallel runs

    def one(job):
        kind, name = job
        if kind == "check":
            recs, rc, err = ctools.kernel_check(CHECK_INPUTS, [name], OPT, "O2")
        else:
            recs, rc, err = ctools.kernel_sweep(SWEEPS[name], [name], OPT, "O2")
        return job, (recs[0] if recs else {"violations": -1, "error": err}), rc

    out = {k.name: {"check": None, "sweep": None} for k in kernels.KERNELS}
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        for (kind, name), rec, rc in pool.map(one, jobs):
            rec["exit"] = rc
            out[name][kind] = rec
    return out


def bit_exact(k, cpu):
    rows = kernels.sample_inputs(k, BIT_EXACT_INPUTS)
    host, emulated = ctools.kernel_run(k.name, rows), target.run(cpu, k, rows)
    return len(rows), int((host != emulated).any(axis=1).sum())


def _bound(k):
    return str(k.bound).replace("|", "\\|")  # a table cell


def main():
    t0 = time.time()
    host = host_records()
    rows, data = [], {"machine": machine(), "revision": git_revision(), "kernels": {}}
    for k in kernels.KERNELS:
        cyc = target.measure(k)
        exact = {cpu: bit_exact(k, cpu) for cpu in kernels.CPUS}
        chk, sw = host[k.name]["check"], host[k.name]["sweep"]
        worst = max(r["max_err"] for r in (chk, sw) if r)
        excess = max(r["max_rel_excess"] for r in (chk, sw) if r)
        violations = sum(r["violations"] for r in (chk, sw) if r)
        data["kernels"][k.name] = {"family": k.family, "tier": k.tier, "signature": k.signature,
                                   "bound": {"absolute": k.bound.absolute, "unit": k.bound.unit,
                                             "relative": k.bound.relative},
                                   "check": chk, "sweep": sw, "cycles": cyc, "recorded_cycles": k.cycles,
                                   "code_bytes": target.function_bytes(k), "bit_exact": exact}
        tested = f"{chk['n']:,}" + (f" + sweep of {sw['n']:,}" + (" (all)" if SWEEPS[k.name] == 1 else
                                                                   f" (every {SWEEPS[k.name]}th)") if sw else "")
        err = f"{worst:.3g}" + (f" ({excess:.2g} rel beyond the LSB part)" if k.bound.relative else "")
        m0, m3 = cyc["cortex-m0plus"], cyc["cortex-m3"]
        rows.append(f"| `{k.name}` | {k.tier} | {_bound(k)} | {err} | {violations} | {tested} | "
                    f"{m0['min']}/{m0['mean']}/{m0['max']} | {m3['min']}/{m3['mean']}/{m3['max']} | "
                    f"{m0['stack_bytes']} | {target.function_bytes(k)} | "
                    f"{' '.join(f'{d}/{n:,}' for n, d in exact.values())} |")
    md = ["## Runtime kernels: accuracy tiers", "",
          f"Machine: {machine()}; revision {git_revision()}. The description every consumer reads is "
          "`codegen/kernels.py` (formats, stated bound, recorded cycles); this table remeasures it.", "",
          "Worst error against libm (double; long double for sqrt and div) on the host, -O2 build: "
          f"{CHECK_INPUTS:,} inputs per kernel (edges, sweeps and random ones of its family), and for the "
          "one-argument 32-bit kernels a sweep of their domain. `tests/test_kernels.py` runs 10^6 inputs each under "
          "ASan + UBSan in `make test`. Cycles: estimated (firmware/timing.py) over "
          f"{kernels.CYCLE_SAMPLES} inputs per kernel, -O2, zero wait states, from the kernel's entry to its return "
          "(min/mean/max); the minimum is an early exit (a zero argument). Stack: deepest over those calls. Bytes: "
          "the function's own code (tables not included). Bit-exact: inputs whose integers differ between the "
          f"emulated CPU and the host build / inputs run (M0+ then M3).", "",
          "| kernel | tier | stated bound | worst error | over bound | inputs | M0+ cycles | M3 cycles | M0+ stack B"
          " | M0+ bytes | differing M0+ M3 |",
          "|---|---|---|---|---|---|---|---|---|---|---|"] + rows
    md += ["", "Units: rad (Q29 results), value (Q30 sin/cos), lsb of the result's format plus a part relative to "
           "|exact|. A prototype study (M0+ -O2) measured sin+cos 153 cycles at 4e-6 and 273 at 9e-9, atan2 272 at "
           "1.5e-6 and 391 at 1.4e-8, acos 211-507, a 28-bit isqrt 297.", "",
           f"Benchmark time {time.time() - t0:.0f} s."]
    write_section("kernels", "\n".join(md), json.loads(json.dumps(data)))
    print("\n".join(md))


if __name__ == "__main__":
    main()
