"""Firmware: images build per CPU, the start-up code does its job, the emulator computes the right results,
the timing model agrees with published figures, the footprint/cycles JSON contract. The controller here is a
test fixture (tests/fixtures/fw_controller: known arithmetic behind the C API) unless marked otherwise."""
import json
import os
import struct
import subprocess
import sys

import numpy as np
import pytest
from capstone import Cs, CS_ARCH_ARM, CS_MODE_THUMB, CS_MODE_MCLASS
from elftools.elf.elffile import ELFFile
from unicorn import arm_const as R

from conftest import JR2, PRESETS, ROOT
from rmc.codegen import controller, golden
from rmc.firmware import build, calibrate, emulator, measure, pil, report, sources, timing, toolchain as tc
from rmc.firmware.target import EmulatedController
from rmc.host.ccontroller import CController
from rmc.model import contract, robot as robots
from rmc.model import trajectories as T

FIXTURE = ROOT / "tests" / "fixtures" / "fw_controller"
CPUS = list(tc.CPUS)


@pytest.fixture
def fixture_sources(monkeypatch):
    monkeypatch.setenv(build.SOURCES_ENV, str(FIXTURE))


def fixture_reference(real, eta, rho, rd, rdd, k1, psi_hold):
    """What the fixture's step computes, in the same precision and operation order."""
    t = real([1, 2, 3, 4])
    eta, rho, rd, rdd = (np.asarray(a, dtype=real) for a in (eta, rho, rd, rdd))
    k1, psi_hold = real(k1), real(psi_hold)
    xi = np.array([k1 * (rho[i % 6] - eta[i]) + rd[i % 6] / t[i % 4] for i in range(9)], dtype=real)
    kappa = np.array([xi[j % 9] * rdd[j % 6] for j in range(10)], dtype=real)
    return xi, kappa, eta + psi_hold


@pytest.mark.parametrize("cpu", CPUS)
def test_image_builds_and_reset_handler_copies_data_zeroes_bss_and_calls_main(cpu, fixture_sources):
    img = build.build(cpu, "double", "resolved")
    em = emulator.Emulator(img.elf, cpu)
    lo, hi = em.address("_sdata"), em.address("_ebss")
    em.write(lo, b"\x5a" * (hi - lo))  # garbage where .data and .bss live
    vectors = em.read(tc.CPUS[cpu].flash_origin, 8)
    sp0, reset = struct.unpack("<II", vectors)
    assert sp0 == tc.CPUS[cpu].ram_origin + tc.CPUS[cpu].ram_bytes
    assert reset == em.address("rmc_fw_reset_handler") and reset & 1  # Thumb bit set
    em.uc.reg_write(R.UC_ARM_REG_SP, sp0)
    em.uc.emu_start(reset, em.address("main") & ~1, timeout=5_000_000)
    assert em.uc.reg_read(R.UC_ARM_REG_PC) == em.address("main") & ~1
    with open(img.elf, "rb") as fh:
        data = ELFFile(fh).get_section_by_name(".data").data()
    assert em.read(lo, len(data)) == data
    table = em.address("rmc_resolved_f64_table")
    assert struct.unpack("<4d", em.read(table, 32)) == (1.0, 2.0, 3.0, 4.0)
    assert em.read(em.address("_sbss"), hi - em.address("_sbss")) == bytes(hi - em.address("_sbss"))
    cpacr = struct.unpack("<I", em.read(emulator.CPACR, 4))[0]
    assert cpacr == (0xF << 20 if tc.CPUS[cpu].has_fpu else 0)  # FPU enabled only where there is one


def test_m0plus_image_is_armv6m_throughout(fixture_sources):
    img = build.build("cortex-m0plus", "double", "resolved")
    cs = Cs(CS_ARCH_ARM, CS_MODE_THUMB | CS_MODE_MCLASS)
    cs.detail = True
    with open(img.elf, "rb") as fh:
        elf = ELFFile(fh)
        text = elf.get_section_by_name(".text")
        code, base = text.data(), text["sh_addr"]
        funcs = [(s["st_value"] & ~1, s["st_size"]) for s in elf.get_section_by_name(".symtab").iter_symbols()
                 if s["st_info"]["type"] == "STT_FUNC" and s["st_size"]]
    n = 0
    for addr, size in funcs:  # functions only: literal pools between them are data
        chunk = code[addr - base: addr - base + size]
        for insn in cs.disasm(chunk, addr):
            timing.check_v6m(insn)
            n += 1
    assert n > 1000  # the soft-double library is in there


def test_armv7m_code_is_refused_on_m0plus():
    elf = calibrate.calibration_image()  # M0+ build; relink the same routine for M3 and run it as M0+
    target = tc.cpu("cortex-m3")
    obj = tc.compile_c(target, elf.parent / "empty.c", tc.build_dir("calibration", "m3") / "empty.o")
    m3 = tc.link(target, [obj], tc.build_dir("calibration", "m3") / "cal.elf", entry="rmc_cal_empty",
                 keep=("__aeabi_fmul",), libs=("-lgcc",))
    em = emulator.Emulator(m3, "cortex-m0plus")
    with pytest.raises(emulator.EmulationError, match="not ARMv6-M"):
        em.call("__aeabi_fmul", 0x3F800000, 0x40000000)


@pytest.mark.parametrize("cpu,variant", [("cortex-m0plus", "double"), ("cortex-m3", "float"), ("cortex-m4f", "float"),
                                         ("cortex-m4f", "double")])
def test_emulated_fixture_step_gives_the_known_result(cpu, variant, fixture_sources):
    real = np.float64 if variant == "double" else np.float32
    ctrl = EmulatedController(cpu, variant, k1=2.5, psi_hold=0.125)
    rng = np.random.default_rng(3)
    psi = 0.125
    for call in range(1, 4):
        eta, rho, rd, rdd = rng.normal(size=9), rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
        xi, kappa, eta_d, status = ctrl.step(eta, rho, rd, rdd)
        want = fixture_reference(real, eta, rho, rd, rdd, 2.5, psi)
        assert status == call << 8
        for got, exp in zip((xi, kappa, eta_d), want):
            assert np.array_equal(np.asarray(got, dtype=real), exp)
        psi = float(real(eta[2]))
        assert ctrl.last_run is not None and ctrl.last_run.stack_bytes > 0


def test_timing_model_prices_a_known_sequence_by_the_trm():
    # push {r4, lr}; ldr r0, [r1]; muls r0, r0; cmp r0, #0; beq +2; adds r0, #1; pop {r4, pc}
    code = bytes.fromhex("10b5" "0868" "4043" "0028" "00d0" "0130" "10bd")
    cs = Cs(CS_ARCH_ARM, CS_MODE_THUMB | CS_MODE_MCLASS)
    cs.detail = True
    insns = list(cs.disasm(code, 0x100))
    m0 = [timing.cost_m0plus(i) for i in insns]
    # M0+ TRM: PUSH 1+N, LDR 2, MULS 1 (fast multiplier), CMP 1, B<cc> 1 not taken / 2 taken, ADDS 1, POP+PC 3+N
    assert [c.cycles for c in m0] == [3, 2, 1, 1, 1, 1, 5]
    assert m0[4].taken == 2
    m3 = [timing.cost_m3(i, p) for i, p in zip(insns, [None] + insns[:-1])]
    # M3 TRM with P = 2: PUSH 1+N, LDR 2, MUL 1, CMP 1, B<cc> 1 / 1+P, ADD 1, POP with PC 1+N+P
    assert [c.cycles for c in m3] == [3, 2, 1, 1, 1, 1, 5]
    assert m3[4].taken == 3


def test_timing_model_agrees_with_published_softfloat_figures():
    """Ratio estimated / published within the stated tolerance for the three routines the issue names; every
    routine's result equals the host's IEEE result. The other routines' ratios are reported, not asserted."""
    rows = {r["routine"]: r for r in calibrate.measure(samples=60)}
    for name in report.CALIBRATION_CHECKED:
        assert abs(rows[name]["ratio"] - 1) <= report.CALIBRATION_TOLERANCE, rows[name]
    for name in ("__aeabi_fadd", "__aeabi_fsub", "__aeabi_fmul", "__aeabi_fdiv", "sqrtf", "__aeabi_dadd",
                 "__aeabi_dmul", "__aeabi_ddiv", "sqrt"):
        assert rows[name]["worst_rel_error"] == 0.0, name  # correctly rounded, bit for bit
    for name in ("sinf", "cosf", "atan2f"):
        assert rows[name]["worst_rel_error"] < 1e-6, name


def rmc(*args, env=None):
    return subprocess.run([sys.executable, "-m", "rmc", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=300, env={**os.environ, **(env or {})})


def test_footprint_and_cycles_json_contract():
    env = {build.SOURCES_ENV: str(FIXTURE)}
    p = rmc("footprint", "--cpu", "cortex-m0plus", "--variant", "double", "--samples", "3", "--json", env=env)
    assert p.returncode == 0, p.stderr
    fp = json.loads(p.stdout)
    assert {"flash_bytes", "ram_bytes", "stack_bytes"} <= fp.keys() and fp["robot"] == "jr2"
    # the fixture's own code and data: table (32 B) + calls (4 B) in RAM; soft-double add/sub/mul/div in flash
    assert fp["ram_bytes"] == 36
    assert 1000 < fp["flash_bytes"] < 8000 and 0 < fp["stack_bytes"] < 512
    assert "footprint cortex-m0plus rmc_resolved_f64: 100%" in p.stderr  # progress
    p = rmc("cycles", "--cpu", "cortex-m3", "--variant", "float", "--samples", "3", "--json", env=env)
    assert p.returncode == 0, p.stderr
    cy = json.loads(p.stdout)
    assert {"instructions_median", "cycles_median", "cycles_max"} <= cy.keys()
    assert 0 < cy["instructions_median"] <= cy["cycles_median"] <= cy["cycles_max"]


def test_difference_feedforward_law_is_measured_on_a_warmed_up_history():
    """resolved_fd on target: every measured sample follows unpriced steps at the control rate, so its
    feedforward comes from a full history; the double build matches the double reference to rounding."""
    r = measure.measure("cortex-m3", "double", "resolved_fd", JR2, T.SHAPES["circle"], samples=3)
    assert r["status_words"] == [0] and r["instructions_median"] > 1000
    assert r["max_abs_diff_xi_vs_double"] < 1e-9


def test_conventional_law_is_measured_on_target():
    """pinv has no rho_ddot_d field: the measurement feeds each law the inputs its contract has."""
    r = measure.measure("cortex-m3", "double", "pinv", JR2, T.SHAPES["circle"], samples=2)
    assert r["status_words"] == [0] and r["max_abs_diff_xi_vs_double"] < 1e-9


@pytest.mark.parametrize("args,needle", [
    (("cycles", "--cpu", "cortex-m7", "--variant", "fixed"), "cortex-m7"),
    (("cycles", "--cpu", "cortex-m3", "--variant", "fixed", "--law", "pinv"), "no fx variant"),
    (("footprint", "--cpu", "cortex-m3", "--variant", "half"), "half"),
    (("cycles", "--cpu", "cortex-m3", "--variant", "float", "--samples", "0"), "--samples"),
    (("cycles", "--cpu", "cortex-m3", "--variant", "float", "--samples", "100001"), "--samples"),
    (("cycles", "--cpu", "cortex-m3", "--variant", "float", "--robot", "nobody"), "nobody"),
])
def test_bad_firmware_arguments_exit_2_with_one_line(args, needle):
    p = rmc(*args, "--json")
    assert p.returncode == 2 and needle in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert p.stdout == ""


# --- the generated controllers ---

def sample_inputs(n, robot=JR2):
    rho, rd, rdd = measure.trajectory_samples(T.SHAPES["eight"], n)
    return rho, rd, rdd, measure.measured_configurations(robot, rho, rd, rdd)


ON_TARGET = [("cortex-m0plus", "double", "resolved"), ("cortex-m3", "double", "resolved"),
             ("cortex-m0plus", "float", "resolved"), ("cortex-m4f", "float", "resolved"),
             ("cortex-m4f", "float", "pinv"), ("cortex-m0plus", "double", "pinv"),
             ("cortex-m0plus", "double", "resolved_fd"), ("cortex-m0plus", "fixed", "resolved"),
             ("cortex-m3", "fixed", "resolved_fd")]


@pytest.mark.parametrize("cpu,variant,law", ON_TARGET)
def test_generated_step_on_target_passes_the_golden_vectors(cpu, variant, law, monkeypatch):
    """The golden vectors from the Python reference (codegen/golden.py), with the per-field tolerances of
    codegen/tolerances.py, through the compiled step on the emulated CPU: outputs, status and next state."""
    monkeypatch.delenv(build.SOURCES_ENV, raising=False)
    img = build.build(cpu, variant, law, JR2)
    spec, tol = img.law, img.controller.tolerance()
    _, X, Y = golden.parse(golden.text(spec, JR2))
    ins, outs = golden.columns(spec)
    ctrl = EmulatedController(cpu, variant, law, JR2, image=img)
    worst = 0.0
    for x, y in zip(X, Y):
        xin, want = golden.split(ins, x), golden.split(outs, y)
        for fl in spec.state:
            ctrl.set_state(fl.name, xin[fl.name])
        xi, kappa, eta_d, status = ctrl.step(*[xin[f.name] for f in spec.inputs])
        assert status == int(want["status"])
        got = {"xi": xi, "kappa": kappa, "eta_d": eta_d}
        got.update({fl.name: ctrl.get_state(fl.name) for fl in spec.state})
        worst = max(worst, golden.tolerance_ratio(spec, got, want, tol))
    assert worst <= 1.0, f"worst element at {worst:.3g} of the {variant} tolerance"


@pytest.mark.parametrize("cpu", ["cortex-m0plus", "cortex-m3"])
def test_generated_double_step_on_target_matches_the_python_reference(cpu, monkeypatch):
    monkeypatch.delenv(build.SOURCES_ENV, raising=False)
    ctrl, ref = EmulatedController(cpu, "double", "resolved", JR2), contract.reference("resolved", JR2)
    rho, rd, rdd, etas = sample_inputs(8)
    for k in range(len(rho)):
        got, want = ctrl.step(etas[k], rho[k], rd[k], rdd[k]), ref.step(etas[k], rho[k], rd[k], rdd[k])
        assert got[3] == want[3]
        assert np.max(np.abs(got[0] - want[0])) <= 1e-9 and np.max(np.abs(got[2] - want[2])) <= 1e-9


@pytest.mark.parametrize("law", ["resolved", "resolved_fd"])
@pytest.mark.parametrize("cpu", CPUS)
def test_generated_fixed_step_on_target_is_bit_exact_with_the_host_build(cpu, law, monkeypatch):
    monkeypatch.delenv(build.SOURCES_ENV, raising=False)
    ctrl = EmulatedController(cpu, "fixed", law, JR2)
    rec = pil.Recording(ctrl)
    rho, rd, rdd, etas = sample_inputs(12)
    for k in range(len(rho)):
        rec.step(etas[k], rho[k], rd[k], rdd[k])
    first, _ = pil.compare(CController(ctrl.image.controller), rec)
    assert first is None


@pytest.mark.parametrize("law", ["resolved", "resolved_fd"])
def test_size_build_of_the_fixed_step_is_bit_exact_with_the_host_build(law, monkeypatch):
    """At -Os the step runs from its table (RMC_FX_TABLE_STEP) and the runtime keeps its shared parts out of line
    (RMC_FX_SHARED): the same integers as the host build all the same."""
    monkeypatch.delenv(build.SOURCES_ENV, raising=False)
    img = build.build("cortex-m0plus", "fixed", law, JR2, "-Os")
    ctrl = EmulatedController("cortex-m0plus", "fixed", law, JR2, image=img)
    rec = pil.Recording(ctrl)
    rho, rd, rdd, etas = sample_inputs(12)
    for k in range(len(rho)):
        rec.step(etas[k], rho[k], rd[k], rdd[k])
    first, _ = pil.compare(CController(img.controller), rec)
    assert first is None


def test_layout_table_comes_from_the_contract(monkeypatch):
    """The emulator reads every field's offset from the image (rmc_fw_layout, written from the contract): the
    state of resolved_fd, set through it, is what the host build reads back from the same bytes."""
    monkeypatch.delenv(build.SOURCES_ENV, raising=False)
    ctrl = EmulatedController("cortex-m0plus", "double", "resolved_fd", JR2)
    law = ctrl.law
    assert len(ctrl.layout.where) == len(law.inputs + law.state + law.outputs) == len(sources.layout_fields(law))
    ctrl.set_state("d_prev", np.arange(9) * 0.5)
    ctrl.set_state("ff_count", 2.0)
    assert np.array_equal(ctrl.get_state("d_prev"), np.arange(9) * 0.5) and ctrl.get_state("ff_count") == 2.0
    offsets = {name: off for name, (kind, off) in ctrl.layout.where.items() if kind == "state"}
    assert list(offsets) == [f.name for f in law.state] and sorted(offsets.values()) == list(offsets.values())


def test_pil_json_short_run(monkeypatch):
    monkeypatch.delenv(build.SOURCES_ENV, raising=False)
    for law in ("resolved", "resolved_fd"):
        p = rmc("pil", "--cpu", "cortex-m3", "--law", law, "--trajectory", "eight", "--duration", "0.5", "--json")
        assert p.returncode == 0, p.stderr
        r = json.loads(p.stdout)
        assert r["law"] == law and r["steps"] == 100 and r["bit_exact"] is True and "rms_pos_norm_mm" in r
        assert r["statuses"] == [0] and "pil cortex-m3" in p.stderr


@pytest.mark.parametrize("cpu,law", [("cortex-m4f", law) for law in ("resolved", "resolved_fd", "pinv")]
                         + [("cortex-m0plus", "resolved")])
def test_pil_float_is_bit_exact_with_the_host_build(cpu, law, monkeypatch):
    """f32 calls no libm but sqrtf (correctly rounded everywhere): the host build and the target agree bit for bit,
    on the M4F's FPU and in the M0+'s soft float."""
    monkeypatch.delenv(build.SOURCES_ENV, raising=False)
    r = pil.run(cpu, T.SHAPES["eight"], JR2, law, variant="float", duration=0.25 if cpu == "cortex-m4f" else 0.1,
                host=CController)
    assert r["steps"] >= 20 and r["bit_exact"], r


@pytest.mark.parametrize("robot", [p for p in PRESETS if p != "jr2"][:2])
def test_pil_fixed_m0plus_is_bit_exact_on_other_presets(robot, monkeypatch):
    monkeypatch.delenv(build.SOURCES_ENV, raising=False)
    r = pil.run("cortex-m0plus", T.SHAPES["circle"], robots.preset(robot), "resolved_fd", duration=2.0,
                host=CController)
    assert r["steps"] == 400 and r["bit_exact"], r


@pytest.mark.slow
@pytest.mark.parametrize("law", ["resolved", "resolved_fd"])
@pytest.mark.parametrize("trajectory", ["eight", "infinity", "circle", "square", "csv"])
def test_pil_fixed_m0plus_is_bit_exact(trajectory, law, tmp_path, monkeypatch):
    monkeypatch.delenv(build.SOURCES_ENV, raising=False)
    if trajectory == "csv":
        path = tmp_path / "user.csv"
        T.write_csv(path, T.get("circle"), n=60)
        tr = T.load_csv(path)
    else:
        tr = T.SHAPES[trajectory]
    r = pil.run("cortex-m0plus", tr, JR2, law, host=CController)
    assert r["steps"] > 1000 and r["bit_exact"], r


@pytest.mark.slow
@pytest.mark.parametrize("robot", [p for p in PRESETS if p != "jr2"])
@pytest.mark.parametrize("law", ["resolved", "resolved_fd"])
def test_pil_fixed_m0plus_is_bit_exact_on_every_preset(robot, law, monkeypatch):
    monkeypatch.delenv(build.SOURCES_ENV, raising=False)
    r = pil.run("cortex-m0plus", T.SHAPES["eight"], robots.preset(robot), law, host=CController)
    assert r["steps"] > 1000 and r["bit_exact"], r


@pytest.mark.parametrize("cpu", CPUS)
def test_block_accounting_covers_every_executed_instruction(cpu, fixture_sources):
    """The block trace, expanded into instructions, is the sequence a per-instruction hook sees, except for
    instructions skipped inside IT blocks (the hook does not fire for those; the model prices them as issued)."""
    from capstone import arm as A
    from unicorn import UC_HOOK_CODE
    variant = "float" if cpu == "cortex-m4f" else "double"
    ctrl = EmulatedController(cpu, variant)
    seen = []
    h = ctrl.em.uc.hook_add(UC_HOOK_CODE, lambda uc, addr, size, _: seen.append(addr))
    ctrl.step_raw(np.arange(9.0), [0.5] * 6, [0.25] * 6, [2.0] * 6)
    ctrl.em.uc.hook_del(h)
    cs = ctrl.em.timer.cs
    expanded = [(i.address, i.cc) for a, n in ctrl.em._trace for i in cs.disasm(ctrl.em.read(a, n), a)]
    assert len(expanded) == ctrl.last_run.instructions
    j = skipped = 0
    for addr, cc in expanded:
        if j < len(seen) and seen[j] == addr:
            j += 1
        else:
            assert cc not in (A.ARM_CC_AL, A.ARM_CC_INVALID), f"{addr:#x} missing from the block trace"
            skipped += 1
    assert j == len(seen) > 100
    assert skipped < 0.1 * len(seen)
    if cpu == "cortex-m0plus":
        assert skipped == 0  # ARMv6-M has no IT


def test_a_priced_step_after_unpriced_ones_is_priced_in_full(fixture_sources):
    """Blocks first translated without the pricing hook stay cached without it unless the emulator flushes
    them: a priced step after unpriced ones (the warm-up of a difference feedforward) must cost the same as one
    priced from the start."""
    args = (np.arange(9.0), [0.5] * 6, [0.25] * 6, [2.0] * 6)
    fresh = EmulatedController("cortex-m3", "float")
    fresh.step_raw(*args)
    fresh.step_raw(*args)  # the second step of each: the same state, so the same work
    warmed = EmulatedController("cortex-m3", "float")
    warmed.step_raw(*args, price=False)
    warmed.step_raw(*args)
    assert fresh.last_run.instructions > 100
    assert (warmed.last_run.instructions, warmed.last_run.cycles) == (fresh.last_run.instructions,
                                                                      fresh.last_run.cycles)


def test_control_loop_runs_the_step_every_tick_from_reset(fixture_sources):
    """From the reset vector: start-up, init, then the loop calls the step once per tick (weak hooks)."""
    from unicorn import UC_HOOK_CODE
    cpu = "cortex-m0plus"
    img = build.build(cpu, "double", "resolved")
    em = emulator.Emulator(img.elf, cpu)
    step = em.address("rmc_resolved_f64_step") & ~1
    calls = []

    def on_step(uc, addr, size, _):
        calls.append(addr)
        if len(calls) == 4:
            uc.emu_stop()
    em.uc.hook_add(UC_HOOK_CODE, on_step, begin=step, end=step)
    sp0, reset = struct.unpack("<II", em.read(tc.CPUS[cpu].flash_origin, 8))
    em.uc.reg_write(R.UC_ARM_REG_SP, sp0)
    em.uc.emu_start(reset, 0, timeout=10_000_000)
    assert len(calls) == 4
    counter = em.address("rmc_resolved_f64_calls")
    assert struct.unpack("<I", em.read(counter, 4))[0] == 3  # three steps completed, the fourth entered


def test_report_shows_the_figures_beside_an_earlier_run():
    """Rows of the same robot x CPU x law x variant x opt side by side with their ratio; rows with no earlier
    figure (or no figure now) are left out."""
    now = [{"robot": "jr2", "cpu": "cortex-m0plus", "law": "resolved_fd", "variant": "fixed", "opt": "-O2",
            "flash_bytes": 9000, "cycles_max": 12000},
           {"robot": "jr2", "cpu": "cortex-m3", "law": "resolved_fd", "variant": "fixed", "opt": "-O2",
            "unavailable": "no toolchain"}]
    earlier = {"revision": "abc123", "rows": [dict(now[0], flash_bytes=10000, cycles_max=24000)]}
    md = report.beside(now, earlier)
    assert "abc123" in md[0]
    assert md[-1] == "| jr2 | cortex-m0plus | resolved_fd | fixed | -O2 | 10000 | 9000 | 24000 | 12000 | 0.50 |"
    assert len(md) == 5 and report.beside(now, {"revision": "x", "rows": []}) == []
