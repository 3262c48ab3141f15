"""Processor in the loop on the emulated Cortex-M0+ and M3 (fixed point, every fixed-point law) over the four
shapes and a CSV trajectory for the default robot, and on the M0+ the circle for every other preset: bit-exactness
against the host build, and the tracking errors. python -m bench.firmware_pil"""
import pathlib
import sys
import tempfile

from bench.results import git_revision, machine, write_section
from rmc.codegen import fixed
from rmc.firmware import pil
from rmc.host.ccontroller import CController
from rmc.model import robot as robots
from rmc.model import trajectories as T


CPUS = ("cortex-m0plus", "cortex-m3")  # the M3 runs the default robot only


def main():
    rows = []
    jr2 = robots.default()
    with tempfile.TemporaryDirectory() as tmp:
        csv = pathlib.Path(tmp) / "circle_sampled.csv"
        T.write_csv(csv, T.get("circle"), n=60)
        runs = [(jr2, T.SHAPES[n]) for n in T.SHAPE_NAMES] + [(jr2, T.load_csv(csv))]
        others = [(robots.preset(n), T.SHAPES["circle"]) for n in robots.preset_names() if n != robots.DEFAULT_NAME]
        for cpu in CPUS:
            for law in fixed.fixed_laws():
                for robot, tr in runs + (others if cpu == CPUS[0] else []):
                    r = pil.run(cpu, tr, robot, law, host=CController)
                    if tr.name == csv.name:
                        r["trajectory"] = "circle_sampled.csv (60 rows)"
                    rows.append(r)
                    print(cpu, law, robot.name, r["trajectory"], r["steps"], r["bit_exact"],
                          round(r["rms_pos_norm_mm"], 3), file=sys.stderr, flush=True)
        for law in fixed.fixed_laws():  # the size build: its step runs from the table
            rows.append(pil.run(CPUS[0], T.SHAPES["circle"], jr2, law, host=CController, opt="-Os"))
            print(CPUS[0], "-Os", law, rows[-1]["steps"], rows[-1]["bit_exact"], file=sys.stderr, flush=True)
    md = ["## Processor in the loop: fixed-point step on the emulated Cortex-M0+ and M3", "",
          "The closed-loop simulator (default plant: uncertainty and disturbance) with the compiled ARM step as the "
          "controller; `bit_exact`: every output integer and status word equal to the host build's on the same "
          "inputs, every step. The M3 runs the default robot; the M0+ also runs its -Os build (the step from its "
          "table) on the circle.", "",
          "| CPU | build | robot | law | trajectory | steps | bit_exact | position RMS mm | orientation RMS rad | statuses |",
          "|---|---|---|---|---|---:|---|---:|---:|---|"]
    md += [f"| {r['cpu']} | {r['opt']} | {r['robot']} | {r['law']} | {r['trajectory']} | {r['steps']} | {r['bit_exact']} | "
           f"{r['rms_pos_norm_mm']:.3f} | {r['rms_orient_norm_rad']:.4f} | {r['statuses']} |" for r in rows]
    md += ["", f"Machine: {machine()}; revision {git_revision()}."]
    write_section("firmware_pil", "\n".join(md), {"cpus": list(CPUS), "rows": rows})
    print("\n".join(md))


if __name__ == "__main__":
    main()
