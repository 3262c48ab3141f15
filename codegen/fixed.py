"""Fixed-point C for the resolved steps: walks the same SSA graph as every other variant (codegen.graph), with the
formats of codegen.ranges, calling the integer runtime in codegen/runtime. Output: rmc_resolved_fx.c / .h (law
"resolved", exact feedforward) or rmc_resolved_fd_fx.c / .h (law "resolved_fd", difference feedforward, whose state
adds the history eta_d_prev, d_prev, ff_count: written back on success, ff_count reset to 0 on a safe command).

Every node becomes one int32 local at its own binary point; shifts are compile-time constants. See
docs/fixed-point.md for how formats are chosen and docs/c-api.md for the interface.
"""
from functools import lru_cache
import math
import os

from model import laws
from model import params as P
from model import resolve as los

from . import domain as D
from . import interface, ranges

RUNTIME_DIR = os.path.join(os.path.dirname(__file__), "runtime")
LAWS = tuple(laws.RESOLVED_LAWS)  # the laws with a fixed-point variant: both resolved-motion ones
PREFIX = "rmc_resolved_fx"  # of the default law "resolved"; prefix(law) in general
UPPER = PREFIX.upper()
IN_FIELDS = ("eta", "rho_d", "rho_dot_d", "rho_ddot_d")
STATE_FIELDS = ("psi_hold", "q6_seed", "k1")
HISTORY_FIELDS = (("eta_d_prev", 9), ("d_prev", 9), ("ff_count", 0))  # resolved_fd's extra state (0: scalar)
OUT_FIELDS = (("xi", 9), ("kappa", 10), ("eta_d", 9))
STATUS = [(f"RMC_STATUS_{name}", bit) for name, bit, _ in interface.STATUS_BITS]  # docs/c-api.md
STATE_FRAC = D.input_fields()["psi_hold"]["frac_bits"]  # psi_hold and q6_seed (k1 has its own)
assert D.input_fields()["q6_seed"]["frac_bits"] == STATE_FRAC


def check_law(law):
    if law not in LAWS:
        raise ValueError(f"the fixed-point variant exists for {', '.join(LAWS)}, not {law!r}")
    return law


def prefix(law="resolved"):
    return f"rmc_{check_law(law)}_fx"


def history(law):
    """The law's extra state fields ((name, size), ...): empty for the exact feedforward."""
    return HISTORY_FIELDS if law in D.HISTORY_LAWS else ()


def step_function(robot=P.DEFAULT, law="resolved"):
    return laws.resolved_step_function(robot, feedforward=laws.RESOLVED_LAWS[check_law(law)], rate=laws.DEFAULT_RATE)


@lru_cache(maxsize=None)
def plan(robot=P.DEFAULT, n_samples=40000, law="resolved"):
    """(nodes, ranges, output formats, task samples kept): everything the generator and the reports need."""
    f = step_function(robot, law)
    ns = ranges.fixed_nodes(f, law)
    rs, kept = ranges.analyse(ns, n_samples, law=law)
    out_frac = {}
    for k, n in enumerate(ns):
        if n.op == "output" and n.output[0] < 3:
            name = OUT_FIELDS[n.output[0]][0]
            out_frac[name] = min(out_frac.get(name, 62), rs[k].frac, 30)
    return ns, rs, out_frac, kept


def _int(v, frac):
    return int(round(v * 2.0 ** frac))


def _lit(i):
    return f"INT32_C({i})" if i >= 0 else f"-INT32_C({-i})"


def _cvt(expr, d):
    assert d <= 31, "format change by more than 31 bits would overflow the 64-bit alignment"
    return expr if d == 0 else f"rmc_fx_cvt({expr}, {d}, &sat)"


def node_statements(ns, rs, law="resolved"):
    """C statements, one per node (sin/cos of one angle share a single rmc_fx_sincos call)."""
    fr = [r.frac for r in rs]
    sincos = {}
    in_names = list(D.input_fields(law))
    sizes = [len(fld["intervals"]) for fld in D.input_fields(law).values()]
    for k, n in enumerate(ns):
        op, a = n.op, n.args
        v = lambda j: f"v{j}"  # noqa: E731
        fo = fr[k]
        if op == "output":
            continue
        if op == "input":
            field = n.input[0]
            src = in_names[field]
            e = f"x_{src}[{n.input[1]}]" if sizes[field] > 1 else f"x_{src}"
            yield f"const int32_t v{k} = {e};"
            continue
        if op == "const":
            yield f"const int32_t v{k} = {_lit(_int(n.value, fo))};"
            continue
        fa = [fr[j] for j in a]
        if op in ("add", "sub"):
            c = min(max(fa), min(fa) + 31)
            assert c - fa[0] <= 31 and c - fa[1] <= 31 and 0 <= c - fo <= 62
            e = f"rmc_fx_{op}({v(a[0])}, {c - fa[0]}, {v(a[1])}, {c - fa[1]}, {c - fo}u, &sat)"
        elif op == "mul":
            e = f"rmc_fx_mul({v(a[0])}, {v(a[1])}, {fa[0] + fa[1] - fo}u, &sat)"
        elif op == "sq":
            e = f"rmc_fx_mul({v(a[0])}, {v(a[0])}, {2 * fa[0] - fo}u, &sat)"
        elif op == "twice":
            e = _cvt(v(a[0]), fo - fa[0] + 1)
        elif op == "assign":
            e = _cvt(v(a[0]), fo - fa[0])
        elif op in ("neg", "fabs"):
            fn = "neg" if op == "neg" else "abs"
            e = f"rmc_fx_{fn}({_cvt(v(a[0]), fo - fa[0])}, &sat)"
        elif op == "div":
            e = f"rmc_fx_div({v(a[0])}, {v(a[1])}, {fo + fa[1] - fa[0]}, &sat)"
        elif op == "sqrt":
            e = f"rmc_fx_sqrt({v(a[0])}, {2 * fo - fa[0]}, &sat)"
        elif op in ("sin", "cos"):
            if a[0] not in sincos:
                sincos[a[0]] = k
                arg, f_arg = v(a[0]), fa[0]
                if f_arg > 31:
                    arg, f_arg = _cvt(arg, 31 - f_arg), 31
                yield f"int32_t s{k}, c{k};"
                yield f"rmc_fx_sincos(rmc_fx_bam({arg}, {f_arg}), &s{k}, &c{k});"
            j = sincos[a[0]]
            e = _cvt(f"{'s' if op == 'sin' else 'c'}{j}", fo - 30)
        elif op == "atan2":
            c = min(fa)
            e = _cvt(f"rmc_fx_atan2({_cvt(v(a[0]), c - fa[0])}, {_cvt(v(a[1]), c - fa[1])})", fo - 29)
        elif op in ("acos", "asin"):
            e = _cvt(f"rmc_fx_{op}({_cvt(v(a[0]), 30 - fa[0])}, &sat)", fo - 29)
        elif op == "wrap":
            fw = min(max(fa[0], 24), 28)  # rmc_fx_wrap takes 24..28 fraction bits (2 pi fits, few turns)
            e = f"rmc_fx_wrap({_cvt(v(a[0]), fw - fa[0])}, {fw}, {fo}, &sat)"
        elif op == "ceil":
            if fa[0] > 0:
                e = _cvt(f"rmc_fx_ceil_int({v(a[0])}, {fa[0]}u)", fo)
            else:
                e = _cvt(v(a[0]), fo - fa[0])
        elif op in ("fmin", "fmax"):
            e = f"rmc_fx_{op[1:]}({_cvt(v(a[0]), fo - fa[0])}, {_cvt(v(a[1]), fo - fa[1])})"
        elif op in ("lt", "le", "eq", "ne"):
            c = min(max(fa), min(fa) + 31)
            sym = {"lt": "<", "le": "<=", "eq": "==", "ne": "!="}[op]
            e = f"(int32_t)(rmc_fx_align({v(a[0])}, {c - fa[0]}) {sym} rmc_fx_align({v(a[1])}, {c - fa[1]}))"
        elif op == "not":
            e = f"(int32_t)({v(a[0])} == 0)"
        elif op in ("and", "or"):
            sym = "&&" if op == "and" else "||"
            e = f"(int32_t)({v(a[0])} != 0 {sym} {v(a[1])} != 0)"
        elif op == "if_else_zero":
            e = f"{v(a[0])} != 0 ? {_cvt(v(a[1]), fo - fa[1])} : 0"
        else:
            raise ValueError(f"fixed point: op {op!r} is not supported")
        yield f"const int32_t v{k} = {e};"
        if op not in ranges.BOOL_OPS and op != "if_else_zero" or "cvt" in e:
            yield f"RMC_FX_NODE({k}, v{k});"


def _field_bounds(name, law="resolved"):
    fld = D.input_fields(law)[name]
    f = fld["frac_bits"]
    return f, [(math.ceil(lo * 2 ** f), math.floor(hi * 2 ** f)) for lo, hi in fld["intervals"]]


def _state_names(law):
    return STATE_FIELDS + tuple(name for name, _ in history(law))


def header(robot=P.DEFAULT, law="resolved"):
    ns, rs, out_frac, _ = plan(robot, law=law)
    pre = prefix(law)
    up = pre.upper()
    g = f"{up}_H"
    what = "the resolved-motion step" + (" (difference feedforward)" if history(law) else "")
    L = [f"/* {pre}: {what} in integer-only fixed point (generated by rmc; do not edit).",
         " * Every field is int32_t scaled by 2^-FRAC_BITS (value = integer / 2^n). Inputs outside the declared",
         " * domain are clamped, RMC_STATUS_OUT_OF_DOMAIN is set and the safe command returned (docs/c-api.md). */",
         f"#ifndef {g}", f"#define {g}", "", "#include <stdint.h>", "", "#ifdef __cplusplus", 'extern "C" {',
         "#endif", "", "#ifndef RMC_STATUS_DEFINED",
         "#define RMC_STATUS_DEFINED"]
    L += [f"#define {n} 0x{v:02x}u" for n, v in STATUS]
    L += ["#endif", ""]
    for name in IN_FIELDS + _state_names(law):
        f, b = _field_bounds(name, law)
        L.append(f"#define {up}_{name.upper()}_FRAC_BITS {f}")
    for name, _ in OUT_FIELDS:
        L.append(f"#define {up}_{name.upper()}_FRAC_BITS {out_frac[name]}")
    for name, n in (("eta", 9), ("rho_d", 6), ("rho_dot_d", 6), ("rho_ddot_d", 6), ("branch", 3), ("xi", 9),
                    ("kappa", 10), ("eta_d", 9)) + tuple((h, n) for h, n in history(law) if n):
        L.append(f"#define {up}_{name.upper()}_LEN {n}")
    L += ["", "/* declared input domain (SI units; codegen/domain.py), as integer bounds per element */"]
    for name in IN_FIELDS + _state_names(law):
        fld = D.input_fields(law)[name]
        f = fld["frac_bits"]
        si = ", ".join(f"[{lo:.9g}, {hi:.9g}]" for lo, hi in fld["intervals"])
        L.append(f"/* {name}: {si} */")
        lo = ", ".join(str(math.ceil(lo_ * 2 ** f)) for lo_, _ in fld["intervals"])
        hi = ", ".join(str(math.floor(hi_ * 2 ** f)) for _, hi_ in fld["intervals"])
        L.append(f"#define {up}_{name.upper()}_MIN {{{lo}}}")
        L.append(f"#define {up}_{name.upper()}_MAX {{{hi}}}")
    state = [f"    {pre}_real psi_hold;", f"    {pre}_real q6_seed;", "    int8_t branch[3];", f"    {pre}_real k1;"]
    state += [f"    {pre}_real {name}{f'[{n}]' if n else ''};" for name, n in history(law)]
    L += ["", f"typedef int32_t {pre}_real;", "", "typedef struct {",
          f"    {pre}_real eta[9];", f"    {pre}_real rho_d[6];", f"    {pre}_real rho_dot_d[6];",
          f"    {pre}_real rho_ddot_d[6];", f"}} {pre}_input;", "", "typedef struct {"] + state + [
          f"}} {pre}_state;", "", "typedef struct {",
          f"    {pre}_real xi[9];", f"    {pre}_real kappa[10];", f"    {pre}_real eta_d[9];",
          f"}} {pre}_output;", "",
          f"void {pre}_init({pre}_state *s);",
          f"uint32_t {pre}_step(const {pre}_input *in, {pre}_state *s, {pre}_output *out);", "",
          "#ifdef RMC_FX_INSTRUMENT  /* host builds only: per-node saturation counts and peak magnitudes */",
          f"#define {up}_NODES {len(ns)}",
          f"uint32_t {pre}_node_saturations(uint32_t node);",
          f"int32_t {pre}_node_peak(uint32_t node);",
          f"void {pre}_instrument_reset(void);", "#endif", "", "#ifdef __cplusplus", "}", "#endif", "",
          "#endif", ""]
    return "\n".join(L)


def _reset_on_safe(law, indent):
    """Statements run before every safe-command return with a valid state (interface.Law.reset_on_safe)."""
    spec = interface.LAWS[law]
    fields = D.input_fields(law)
    return [f"{indent}s->{name} = {_lit(_int(v, fields[name]['frac_bits']))};"
            for name, v in sorted((spec.reset_on_safe or {}).items())]


def source(robot=P.DEFAULT, law="resolved"):
    ns, rs, out_frac, kept = plan(robot, law=law)
    pre = prefix(law)
    up = pre.upper()
    fields = D.input_fields(law)
    hist = history(law)
    f_k1 = fields["k1"]["frac_bits"]
    origin = "resolved_step_function()" if not hist else \
        f'resolved_step_function(feedforward="difference", rate={laws.DEFAULT_RATE:g})'
    L = [f"/* {pre}: generated by rmc from model.laws.{origin} ({len(ns)} nodes); do not edit.",
         " * Integer-only: int32 values with per-node binary points, 64-bit products, saturating arithmetic. */",
         f'#include "{pre}.h"', '#include "rmc_fx_runtime.h"', "",
         "#ifdef RMC_FX_INSTRUMENT",
         f"static uint32_t node_sat[{len(ns)}];", f"static int32_t node_peak[{len(ns)}];",
         "static uint32_t sat_seen;",
         "#define RMC_FX_NODE(k, v) do { node_sat[k] += sat - sat_seen; sat_seen = sat; "
         "if ((v) > node_peak[k]) node_peak[k] = (v); if (-(v) > node_peak[k]) node_peak[k] = -(v); } while (0)",
         f"uint32_t {pre}_node_saturations(uint32_t node) {{ return node < {len(ns)}u ? node_sat[node] : 0u; }}",
         f"int32_t {pre}_node_peak(uint32_t node) {{ return node < {len(ns)}u ? node_peak[node] : 0; }}",
         f"void {pre}_instrument_reset(void)",
         "{", "    uint32_t k;", f"    for (k = 0u; k < {len(ns)}u; ++k) {{ node_sat[k] = 0u; node_peak[k] = 0; }}",
         "}", "#else", "#define RMC_FX_NODE(k, v) ((void)0)", "#endif", ""]
    arrays = IN_FIELDS + tuple(name for name, n in hist if n)
    for name in arrays:
        f, b = _field_bounds(name, law)
        L.append(f"static const int32_t {name.upper()}_MIN[{len(b)}] = {up}_{name.upper()}_MIN;")
        L.append(f"static const int32_t {name.upper()}_MAX[{len(b)}] = {up}_{name.upper()}_MAX;")
    init_hist = "".join(f", .{name} = {{0}}" if n else f", .{name} = 0" for name, n in hist)
    L += ["",
          f"void {pre}_init({pre}_state *s)", "{",
          f"    static const {pre}_state initial = {{.psi_hold = 0, .q6_seed = 0, .branch = "
          f"{{{', '.join(str(b) for b in los.DEFAULT_BRANCH)}}}, .k1 = {_lit(_int(laws.DEFAULT_K1, f_k1))}"
          f"{init_hist}}};",
          "    if (!s) return;", "    *s = initial;", "}", ""]
    # the step
    reset, reset2 = _reset_on_safe(law, "        "), _reset_on_safe(law, "            ")
    names = list(fields)
    read = {names[n.input[0]] for n in ns if n.op == "input"}  # the difference feedforward never reads rho_ddot_d
    xs = ", ".join(f"x_{name}[{len(fields[name]['intervals'])}]" for name in IN_FIELDS if name in read)
    L += [f"uint32_t {pre}_step(const {pre}_input *in, {pre}_state *s, {pre}_output *out)", "{",
          "    uint32_t sat = 0u, ood = 0u, status;", f"    int32_t {xs};",
          "    int32_t x_branch[3], x_psi_hold, x_q6_seed, x_k1, flags, i;"]
    if hist:
        L.append("    int32_t " + ", ".join(f"x_{name}[{n}]" if n else f"x_{name}" for name, n in hist) + ";")
    L += ["    static const int32_t PSI_LIM[2] = {" + ", ".join(map(str, _state_lim("psi_hold"))) + "};",
          "    static const int32_t Q6_LIM[2] = {" + ", ".join(map(str, _state_lim("q6_seed"))) + "};",
          "    static const int32_t K1_LIM[2] = {" + ", ".join(map(str, _field_bounds("k1")[1][0])) + "};"]
    L += [f"    static const int32_t {name.upper()}_LIM[2] = {{" + ", ".join(map(str, _field_bounds(name, law)[1][0]))
          + "};" for name, n in hist if not n]
    if reset:
        L += ["    if (!in || !s || !out) {", "        if (s) {"] + reset2 + ["        }",
              "        return RMC_STATUS_BAD_STATE;", "    }"]
    else:
        L.append("    if (!in || !s || !out) return RMC_STATUS_BAD_STATE;")
    L += ["#ifdef RMC_FX_INSTRUMENT", "    sat_seen = 0u;", "#endif"]
    for name in IN_FIELDS:
        n = len(fields[name]["intervals"])
        dst = f"x_{name}[i] =" if name in read else "(void)"  # an input the step does not use is still checked
        L.append(f"    for (i = 0; i < {n}; ++i) {dst} rmc_fx_clamp(in->{name}[i], {name.upper()}_MIN[i], "
                 f"{name.upper()}_MAX[i], &ood);")
    L += ["    for (i = 0; i < 3; ++i) x_branch[i] = s->branch[i];",
          "    x_psi_hold = rmc_fx_clamp(s->psi_hold, PSI_LIM[0], PSI_LIM[1], &ood);",
          "    x_q6_seed = rmc_fx_clamp(s->q6_seed, Q6_LIM[0], Q6_LIM[1], &ood);",
          "    x_k1 = rmc_fx_clamp(s->k1, K1_LIM[0], K1_LIM[1], &ood);"]
    for name, n in hist:
        if n:
            L.append(f"    for (i = 0; i < {n}; ++i) x_{name}[i] = rmc_fx_clamp(s->{name}[i], {name.upper()}_MIN[i], "
                     f"{name.upper()}_MAX[i], &ood);")
        else:
            L.append(f"    x_{name} = rmc_fx_clamp(s->{name}, {name.upper()}_LIM[0], {name.upper()}_LIM[1], &ood);")
    L += ["    if (s->k1 <= 0 || (s->branch[0] != 1 && s->branch[0] != -1) || (s->branch[1] != 1 && s->branch[1] != -1)"
          " || (s->branch[2] != 1 && s->branch[2] != -1)) {",
          "        for (i = 0; i < 9; ++i) { out->xi[i] = 0; out->eta_d[i] = " + _eta_copy(law) + "; }",
          "        for (i = 0; i < 10; ++i) out->kappa[i] = 0;"] + reset + [
          "        return RMC_STATUS_BAD_STATE | (ood ? RMC_STATUS_OUT_OF_DOMAIN : 0u);", "    }",
          "    {"]
    body = list(node_statements(ns, rs, law))
    # psi_hold and q6_seed enter at STATE_FRAC; the graph's input nodes read them at their domain format
    L += ["        " + s for s in body]
    outs = {}
    for k, n in enumerate(ns):
        if n.op == "output":
            outs[n.output] = k
    L.append("        /* outputs */")
    for oi, (name, size) in enumerate(OUT_FIELDS):
        for j in range(size):
            src = ns[outs[(oi, j)]].args[0]
            L.append(f"        out->{name}[{j}] = {_cvt(f'v{src}', out_frac[name] - rs[src].frac)};")
    fl = ns[outs[(3, 0)]].args[0]
    L.append(f"        flags = (int32_t)rmc_fx_rshr64(v{fl}, {max(rs[fl].frac, 0)}u);")
    pn, qn = ns[outs[(4, 0)]].args[0], ns[outs[(5, 0)]].args[0]
    L += ["        status = (uint32_t)flags & 0x07u;",
          "        if (ood) status |= RMC_STATUS_OUT_OF_DOMAIN;",
          "        if (sat) status |= RMC_STATUS_SATURATED;",
          "        if (status & (RMC_STATUS_UNREACHABLE | RMC_STATUS_OUT_OF_DOMAIN)) {",
          "            for (i = 0; i < 9; ++i) { out->xi[i] = 0; out->eta_d[i] = " + _eta_copy(law) + "; }",
          "            for (i = 0; i < 10; ++i) out->kappa[i] = 0;"] + reset2 + [
          "            return status;", "        }",
          f"        s->psi_hold = {_cvt(f'v{pn}', STATE_FRAC - rs[pn].frac)};",
          f"        s->q6_seed = {_cvt(f'v{qn}', STATE_FRAC - rs[qn].frac)};"]
    for oi, (name, n) in enumerate(hist, start=6):  # outputs eta_d_next, d_next, ff_count_next
        f = fields[name]["frac_bits"]
        for j in range(max(n, 1)):
            src = ns[outs[(oi, j)]].args[0]
            # written after the status word: the interval bound proves the conversion cannot saturate
            assert max(abs(rs[src].lo), abs(rs[src].hi)) * 2.0 ** f < 2 ** 31 - 1, (name, j)
            L.append(f"        s->{name}{f'[{j}]' if n else ''} = {_cvt(f'v{src}', f - rs[src].frac)};")
    L += ["        return status;", "    }", "}", ""]
    return "\n".join(L)


def _state_lim(name):
    lo, hi = D.input_fields()[name]["intervals"][0]
    return math.ceil(lo * 2 ** STATE_FRAC), math.floor(hi * 2 ** STATE_FRAC)


def _eta_copy(law="resolved"):
    _, _, out_frac, _ = plan(law=law)
    return _cvt("x_eta[i]", out_frac["eta_d"] - D.input_fields()["eta"]["frac_bits"])


def cdef(instrument=False, law="resolved"):
    """The header's declarations for cffi (no preprocessor lines)."""
    pre = prefix(law)
    hist = "".join(f" {pre}_real {name}{f'[{n}]' if n else ''};" for name, n in history(law))
    L = [f"typedef int32_t {pre}_real;",
         f"typedef struct {{ {pre}_real eta[9]; {pre}_real rho_d[6]; {pre}_real rho_dot_d[6]; "
         f"{pre}_real rho_ddot_d[6]; }} {pre}_input;",
         f"typedef struct {{ {pre}_real psi_hold; {pre}_real q6_seed; int8_t branch[3]; {pre}_real k1;{hist} }}"
         f" {pre}_state;",
         f"typedef struct {{ {pre}_real xi[9]; {pre}_real kappa[10]; {pre}_real eta_d[9]; }} {pre}_output;",
         f"void {pre}_init({pre}_state *s);",
         f"uint32_t {pre}_step(const {pre}_input *in, {pre}_state *s, {pre}_output *out);"]
    if instrument:
        L += [f"uint32_t {pre}_node_saturations(uint32_t node);", f"int32_t {pre}_node_peak(uint32_t node);",
              f"void {pre}_instrument_reset(void);"]
    return "\n".join(L) + "\n"


def formats(law="resolved"):
    """Interface fraction bits of every field (what the header states)."""
    _, _, out_frac, _ = plan(law=law)
    fields = D.input_fields(law)
    fr = {name: fields[name]["frac_bits"] for name in IN_FIELDS + _state_names(law)}
    fr.update(out_frac)
    return fr


def generate(robot=P.DEFAULT, law="resolved"):
    """{filename: text} of the fixed-point controller of law."""
    pre = prefix(law)
    return {f"{pre}.h": header(robot, law), f"{pre}.c": source(robot, law)}
