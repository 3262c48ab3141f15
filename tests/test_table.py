"""The table step of size builds (codegen/table.py): every preset's statements encode; the interpreter computes the
straight-line statements' integers and saturation counts, including the forms no preset's step has today; what the
table cannot hold leaves the straight-line step in place."""
import pytest

from conftest import PRESETS
from rmc.codegen import fixed, runtime, table
from rmc.host import ctools
from rmc.model import robot as robots

# statements as codegen/fixed.py writes them, with the forms no preset uses today: a call inside a call's operand,
# a selection on a compound condition, a constant condition, the logical forms, the pointer form of sin/cos,
# a kernel's value used unconverted, a conversion that saturates inside a selection, a conversion by 0 bits
# (it saturates INT32_MIN)
SYNTHETIC = """const int32_t v0 = x_in[0];
const int32_t v1 = x_in[1];
const int32_t v2 = x_in[2];
const int32_t v3 = x_in[3];
const int32_t v4 = rmc_fx_add32(rmc_fx_mul3(v0, v1, 32u), rmc_fx_cvt(v2, -2, &sat));
const int32_t v5 = (int32_t)(v4 != 0 && v3 != 0);
const int32_t v6 = (int32_t)(v1 != 0 || v5 != 0);
const int32_t v7 = (rmc_fx_shl(v0, 1u) <= v1) ? v2 : rmc_fx_cvt(v3, 3, &sat);
const int32_t v8 = ((1)) ? v5 : INT32_C(7);
const int32_t v9 = (int32_t)((v7 > -INT32_C(12345)));
int32_t sc10_s, sc10_c;
rmc_fx_sincos(rmc_fx_bam(v0, 28), &sc10_s, &sc10_c);
const int32_t v11 = rmc_fx_cvt(sc10_s, -1, &sat);
const int32_t v12 = rmc_fx_sub32s(sc10_c, v11, &sat);
const uint64_t sc13 = rmc_fx_sincos_hi(rmc_fx_bam(v1, 27));
const int32_t v14 = rmc_fx_sin_of(sc13);
const int32_t v15 = rmc_fx_cvt(rmc_fx_cos_of(sc13), -2, &sat);
const int32_t v16 = v3 != 0 ? rmc_fx_cvt(v2, 5, &sat) : 0;
const int32_t v17 = rmc_fx_wrap(v0, 26, 28, &sat);
const int32_t v18 = rmc_fx_shl(rmc_fx_mul3(v2, v3, 33u), 2u);
const int32_t v19 = (v6 >= INT32_MIN) ? rmc_fx_mul(v14, v15, 29u, &sat) : v16;
const int32_t v20 = rmc_fx_add32(v19, rmc_fx_add32(v17, v18));
const int32_t v21 = rmc_fx_cvt(v0, 0, &sat);""".splitlines()
VALUES = [f"v{k}" for k in range(4, 22) if k not in (10, 13)]
INPUTS = {f"x_in[{i}]": i for i in range(4)}


def _harness(lines, t):
    """C running the statements straight and from table t on the same inputs; prints the mismatches."""
    outs = len(VALUES)
    straight = [f"static uint32_t straight(const int32_t *x_in, int32_t *out)", "{", "    uint32_t sat = 0u;"]
    straight += ["    " + s for s in lines] + [f"    out[{i}] = {v};" for i, v in enumerate(VALUES)]
    straight += ["    return sat;", "}"]
    tabled = ["static uint32_t tabled(const int32_t *x_in, int32_t *out)", "{", f"    int32_t r[{t.nreg}];",
              "    uint32_t sat;", "    unsigned i;", "    for (i = 0u; i < 4u; ++i) r[i] = x_in[i];",
              "    sat = run_nodes(r);"]
    tabled += [f"    out[{i}] = table_value(r, {t.operand(v)}u);" for i, v in enumerate(VALUES)]
    tabled += ["    return sat;", "}"]
    main = ["int main(void)", "{",
            "    static const int32_t edge[] = {0, 1, -1, INT32_MAX, INT32_MIN, INT32_MAX - 1, INT32_MIN + 1, 1 << 29};",
            "    uint32_t seed = 12345u, n, bad = 0u, j;", "    for (n = 0u; n < 200000u; ++n) {",
            f"        int32_t x[4], a[{outs}], b[{outs}];",
            "        for (j = 0u; j < 4u; ++j) {", "            seed = seed * 1664525u + 1013904223u;",
            "            x[j] = (seed >> 28) < 3u ? edge[(seed >> 8) % 8u] : (int32_t)(seed ^ (seed << 7));", "        }",
            "        if (straight(x, a) != tabled(x, b)) ++bad;",
            f"        for (j = 0u; j < {outs}u; ++j) if (a[j] != b[j]) ++bad;", "    }",
            '    printf("%u\\n", (unsigned)bad);', "    return bad != 0u;", "}"]
    return "\n".join(["#include <stdio.h>", '#include "rmc_fx_runtime.h"', ""] + table.interpreter(t) + straight +
                     tabled + main) + "\n"


def test_every_preset_and_law_runs_from_a_table_in_size_builds():
    """Each statement reads back into the same text (table.read checks it) and encodes; the source has both
    steps, the table under RMC_FX_TABLE_STEP."""
    for name in PRESETS:
        for law in fixed.fixed_laws():
            p = fixed.plan(law, robots.load(name))
            t, _ = fixed.step_table(p)
            assert t is not None, (name, law)
            assert t.count < len(p.nodes) and len(t.code) < 4 * t.count, (name, law)
            src = fixed.source_text(p)
            assert "#if RMC_FX_TABLE_STEP" in src and "sat += run_nodes(r);" in src


def test_synthetic_statements_give_the_same_integers_and_saturations():
    """Forms the presets do not use today, run straight and from the table under the sanitizers on 200,000
    inputs (edge values among them): every value and every saturation count equal."""
    t = table.build(SYNTHETIC, INPUTS, VALUES)
    shapes = {shape[0] for shape, _ in t.opcodes}
    assert {"logic", "sel", "selnz", "sincos", "cmp", "mov", "call"} <= shapes
    assert ("sincos", "rmc_fx_sincos", "pointers") in {shape for shape, _ in t.opcodes}
    files = dict(runtime.all_files())
    files["table_check.c"] = _harness(SYNTHETIC, t)
    src = ctools.folder(files, "table_check")
    exe = src / "check"
    cfiles = [src / n for n in sorted(files) if n.endswith(".c")]
    r = ctools.build_executable(["gcc"] + ctools.STRICT + ctools.SANITIZE + [f"-I{src}"] + cfiles + ["-lm"], exe)
    assert r.returncode == 0, r.stderr
    r = ctools.run([exe])
    assert r.returncode == 0 and r.stdout.strip() == "0", (r.stdout, r.stderr)


@pytest.mark.parametrize("line", [
    "const int32_t v5 = (int32_t)(rmc_fx_align(v1, 3) < rmc_fx_align(v2, 0));",  # 64-bit values
    "const int32_t v5 = rmc_fx_add32(v1, v9);",  # a value never defined
    "const int32_t v5 = rmc_fx_add32(v1, v2;",  # not the generator's C
    "v5 = 3;",
])
def test_what_the_table_cannot_hold_keeps_the_straight_line_step(line):
    lines = ["const int32_t v1 = x_in[1];", "const int32_t v2 = x_in[2];", line]
    with pytest.raises(table.Unencodable):
        table.build(lines, INPUTS, ["v5"])


def test_reading_renders_the_same_text():
    for text in ("rmc_fx_shl(rmc_fx_mul3(INT32_C(5), v2, 32u), 1u)", "((v3 <= -INT32_C(7))) ? v3 : INT32_C(9)",
                 "(int32_t)(v1 != 0 && v2 != 0)", "v4 != 0 ? rmc_fx_cvt(v5, -3, &sat) : 0"):
        assert str(table.read(text)) == text
    with pytest.raises(table.Unencodable):
        table.read("v1 + v2")


def test_a_law_the_table_cannot_hold_builds_straight_at_every_level(monkeypatch, tmp_path):
    """The generated source says why, and its -Os build is the straight-line step."""
    import subprocess
    monkeypatch.setattr(table, "MAX_OPCODES", 2)
    p = fixed.plan("resolved_fd", robots.default())
    files = {**fixed.generate_plan(p), **fixed.runtime_files(p)}
    src = files["rmc_resolved_fd_fx.c"]
    assert "the table cannot hold it" in src and "run_nodes" not in src and "RMC_FX_TABLE_STEP" not in src
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    r = subprocess.run(["gcc", *ctools.STRICT, "-Wconversion", "-Os", "-c", str(tmp_path / "rmc_resolved_fd_fx.c"),
                        "-o", str(tmp_path / "step.o")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("law", fixed.fixed_laws())
def test_table_step_fuzzes_clean_and_like_the_straight_step(law):
    """The generated fuzz harness (every contract check) on the table step under the sanitizers: no failed check,
    and the digest of every output, status and state word equal to the straight-line step's."""
    from rmc.codegen import controller
    ctrl = controller.generate(law, "fx", robots.load("ur5e"))
    ref, rc, err = ctools.fuzz(ctrl, 3000, 7)
    assert rc == 0, err
    got, rc, err = ctools.fuzz(ctrl, 3000, 7, ctools.SANITIZE + ["-DRMC_FX_TABLE_STEP=1"], "_table")
    assert rc == 0 and got["failed_checks"] == 0, err
    assert got["digest"] == ref["digest"]

