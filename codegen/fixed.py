"""Fixed-point C of a law (its variant "fx"): walks the same SSA graph as every other variant (codegen/graph.py),
with the formats of codegen/ranges.py, calling the integer runtime in codegen/runtime/; the structs, checks, safe
command and command limit come from the law's contract (model/contract.py, codegen/cheader.py).

Every node becomes one int32 local at its own binary point; shifts are compile-time constants. Every input and
state element is clamped to its declared domain (RMC_STATUS_OUT_OF_DOMAIN and the safe command when it had to be).
See docs/fixed-point.md for how formats are chosen and docs/c-api.md for the interface.
"""
from dataclasses import dataclass
from functools import lru_cache
import math

from rmc.model import contract

from . import arith, budget, cheader, domain, ranges, runtime, table
from .cheader import prefix
from .variants import VARIANTS

FX = VARIANTS["fx"]
SAMPLES = 40000  # range-analysis samples (codegen/ranges.py)


def check_law(law):
    if "fx" not in law.variants:
        raise ValueError(f"the fixed-point variant exists for {', '.join(fixed_laws())}, not {law.name!r}")
    return law


def fixed_laws():
    return tuple(name for name, law in contract.LAWS.items() if "fx" in law.variants)


@dataclass(frozen=True)
class Plan:
    """Everything the generator and the reports need of one law on one robot."""
    law: object
    robot: object
    dom: object             # codegen.domain.Domain
    nodes: list
    ranges: list            # codegen.ranges.NodeRange per node
    out_frac: dict          # output field -> fraction bits
    kept: int               # task samples the sampled bounds come from
    budget: object = None   # codegen.budget.Budget: the error budget, predicted bounds
    chosen: tuple = ()      # codegen.arith.Option per node (None where there is no choice)

    def formats(self):
        """Interface fraction bits of every real field (what the header states)."""
        fr = {name: self.dom.frac(name) for name in self.dom.names}
        fr.update(self.out_frac)
        return {k: v for k, v in fr.items() if self.law.field(k).kind != "sign"}


@lru_cache(maxsize=None)
def plan(law_name, robot, budgets=(), n_samples=SAMPLES):
    """The Plan of a law on a robot; budgets: ((kind, value), ...) over codegen.budget.BUDGETS (the rest default)."""
    law = check_law(contract.law(law_name))
    f = law.function(robot)
    dom = domain.of(law_name, robot)
    ns = ranges.fixed_nodes(f, dom)
    rs, kept = ranges.analyse(ns, dom, n_samples)
    rs = ranges.at_consumers(ns, rs)
    out_frac = {}
    for k, n in enumerate(ns):
        if n.op == "output":
            target = law.bind_out[f.name_out(n.output[0])]
            if target[0] == "out":
                out_frac[target[1]] = min(out_frac.get(target[1], 62), rs[k].frac, 30)
    b, chosen = budget.plan_budget(law, robot, dom, ns, rs, out_frac, dict(budgets))
    return Plan(law, robot, dom, ns, rs, out_frac, kept, b, chosen)


def _namer(ns, fr):
    """v(j): the C name of node j's value (a constant's literal at its own format)."""
    def v(j):
        return arith.lit(arith.const_int(ns[j].value, fr[j])) if ns[j].op == "const" else f"v{j}"
    return v


def node_statements(p):
    """C statements, one per node (sin/cos of one angle share a single rmc_fx_sincos call)."""
    ns, rs, dom = p.nodes, p.ranges, p.dom
    g = arith.Graph(ns, rs)
    sincos = {}
    for k, n in enumerate(ns):
        op, a = n.op, n.args
        v = _namer(ns, g.fr)
        fo = g.fr[k]
        if op == "output":
            continue
        if op == "input":
            name = dom.names[n.input[0]]
            yield f"const int32_t v{k} = x_{name}[{n.input[1]}];"
            continue
        if op == "const":
            continue  # a literal where it is used (at the format its user needs)
        if op in ("sin", "cos"):
            if a[0] not in sincos:  # the angle's first sin/cos node holds the call's Option
                lines, sin, cos = p.chosen[k].emit(v, f"sc{k}")
                sincos[a[0]] = {"sin": sin, "cos": cos}
                yield from lines
            e = arith.cvt_expr(sincos[a[0]][op], fo - arith.UNIT_FRAC)
        else:
            e = p.chosen[k].emit(v)
        yield f"const int32_t v{k} = {e};"
        if op not in ranges.BOOL_OPS and op != "if_else_zero" or "cvt" in e:
            yield f"RMC_FX_NODE({k}, v{k});"


def _bounds(fl, frac, lo, hi):
    return str(math.ceil(lo * 2 ** frac)), str(math.floor(hi * 2 ** frac))


def header_text(p):
    law, robot = p.law, p.robot
    P = prefix(law, FX).upper()
    fracs = p.formats()
    defines = [f"#define {P}_RUNTIME_VERSION {runtime.version_literal()}  /* rmc_fx_runtime.h must match */",
               "/* every real field is int32_t scaled by 2^-FRAC_BITS: value = integer / 2^FRAC_BITS */"]
    defines += [f"#define {P}_{name.upper()}_FRAC_BITS {f}" for name, f in fracs.items()]
    defines += ["/* declared domain (SI in the comments), as integers at each field's scaling */"]
    defines += list(cheader.domain_defines(law, FX, robot, lambda fl, lo, hi: _bounds(fl, fracs[fl.name], lo, hi)))
    kappa = law.limited[0]
    defines.append(cheader.limit_define(law, FX, robot, lambda x: str(math.floor(x * 2 ** fracs[kappa]))))
    pre = prefix(law, FX)
    instrument = ["", "#ifdef RMC_FX_INSTRUMENT  /* host builds only: per-node saturation counts and peak magnitudes */",
                  f"#define {P}_NODES {len(p.nodes)}", f"uint32_t {pre}_node_saturations(uint32_t node);",
                  f"int32_t {pre}_node_peak(uint32_t node);", f"void {pre}_instrument_reset(void);", "#endif"]
    what = "integer-only fixed point (int32 at stated binary points; no float, no libm)"
    return "\n".join(cheader.header(law, FX, robot, "int32_t", defines, instrument, what)) + "\n"


def _instrumentation(p):
    pre, n = prefix(p.law, FX), len(p.nodes)
    return ["#ifdef RMC_FX_INSTRUMENT",
            f"static uint32_t node_sat[{n}];", f"static int32_t node_peak[{n}];", "static uint32_t sat_seen;",
            "#define RMC_FX_NODE(k, v) do { node_sat[k] += sat - sat_seen; sat_seen = sat; "
            "if ((v) > node_peak[k]) node_peak[k] = (v); if (-(v) > node_peak[k]) node_peak[k] = -(v); } while (0)",
            f"uint32_t {pre}_node_saturations(uint32_t node) {{ return node < {n}u ? node_sat[node] : 0u; }}",
            f"int32_t {pre}_node_peak(uint32_t node) {{ return node < {n}u ? node_peak[node] : 0; }}",
            f"void {pre}_instrument_reset(void)",
            "{", "    uint32_t k;", f"    for (k = 0u; k < {n}u; ++k) {{ node_sat[k] = 0u; node_peak[k] = 0; }}",
            "}", "#else", "#define RMC_FX_NODE(k, v) ((void)0)", "#endif", ""]


def _domain_arrays(p):
    P = prefix(p.law, FX).upper()
    out = []
    for fl in cheader.domain_fields(p.law):
        name = fl.name.upper()
        out += [f"static const int32_t {name}_MIN[{fl.length}] = {P}_{name}_MIN;",
                f"static const int32_t {name}_MAX[{fl.length}] = {P}_{name}_MAX;"]
    name = p.law.limited[0].upper()
    out.append(f"static const int32_t {name}_LIMIT[{p.law.field(p.law.limited[0]).length}] = {P}_{name}_LIMIT;")
    return out + [""]


def _init(p):
    pre, fracs = prefix(p.law, FX), p.formats()
    body = ["    if (!s) return;"]
    for elem, value in cheader.initial_values(p.law):
        name = elem.split("[")[0]
        literal = int(value) if name not in fracs else arith.lit(arith.const_int(value, fracs[name]))
        body.append(f"    s->{elem} = {literal};")
    return [f"void {pre}_init({pre}_state *s)", "{"] + body + ["}", ""]


def _reset(p, indent):
    fracs = p.formats()
    return [f"{indent}s->{name} = {arith.lit(arith.const_int(v, fracs[name]))};"
            for name, v in sorted(p.law.reset_on_safe.items())]


def _safe_command(p):
    """Statements writing the safe command into out (copied fields converted from their input's format)."""
    fracs = p.formats()
    lines = []
    for elem, src in cheader.safe_elements(p.law):
        if src is None:
            lines.append(f"out->{elem} = 0;")
        else:
            field, out_field = src.split("[")[0], elem.split("[")[0]
            lines.append(f"out->{elem} = {arith.cvt_expr('x_' + src, fracs[out_field] - fracs[field])};")
    return lines


def _used(p):
    """Names of the fields the graph reads, and those the safe command copies."""
    return {p.dom.names[n.input[0]] for n in p.nodes if n.op == "input"} | {
        src for src in p.law.safe.values() if isinstance(src, str)}


def _clamps(p):
    """Copy every input and state element the step uses into locals, clamped to the declared domain; the others
    are checked all the same (flagging ood)."""
    lines, used = [], _used(p)
    for fl in p.law.inputs + p.law.state:
        where = "in" if p.law.where(fl.name) == "in" else "s"
        if fl.kind == "sign":
            lines.append(f"for (i = 0; i < {fl.length}; ++i) x_{fl.name}[i] = {where}->{fl.name}[i];")
            continue
        src = f"{where}->{fl.name}[i]" if fl.size else f"{where}->{fl.name}"
        dst = f"x_{fl.name}[i] =" if fl.name in used else "(void)"
        if fl.length > 1:
            lines.append("RMC_FX_UNROLLED")  # the bounds become constants; no loop overhead
        lines.append(f"for (i = 0; i < {fl.length}; ++i) {dst} rmc_fx_clamp({src}, "
                     f"{fl.name.upper()}_MIN[i], {fl.name.upper()}_MAX[i], &ood);")
    return lines


def _bad_state(p):
    """The C condition for RMC_STATUS_BAD_STATE: a sign not +-1, a gain not positive."""
    terms = []
    for fl in p.law.state:
        if fl.kind == "sign":
            terms += [f"(s->{fl.name}[{k}] != 1 && s->{fl.name}[{k}] != -1)" for k in range(fl.length)]
        elif fl.kind == "gain":
            terms.append(f"s->{fl.name} <= 0")
    return " || ".join(terms)


def _copies(p, kind):
    """[(field, index, source node, format change)] of the graph's outputs bound to kind ("out" or "next"), field
    by field in order of their first element, each field's elements by index."""
    f = p.law.function(p.robot)
    fracs = p.formats()
    by_field = {}
    for n in p.nodes:
        if n.op != "output":
            continue
        target = p.law.bind_out[f.name_out(n.output[0])]
        if target[0] == kind:
            src = n.args[0]
            by_field.setdefault(target[1], []).append((n.output[1], src, fracs[target[1]] - p.ranges[src].frac))
    return [(name, i, src, d) for name, elems in by_field.items() for i, src, d in sorted(elems)]


def _flags(p, v, small=False):
    """The statement putting the status output's flag bits into `flags`, if the law has one; small: rounded in 32
    bits (the same integer; fewer bytes, and 4 more M0+ cycles than the 64-bit rounding of speed builds)."""
    f = p.law.function(p.robot)
    for n in p.nodes:
        if n.op == "output" and p.law.bind_out[f.name_out(n.output[0])][0] == "status":
            src = n.args[0]
            frac = max(p.ranges[src].frac, 0)
            if small and frac <= 31:  # rounded as rmc_fx_rshr64 rounds (halves up)
                return [f"flags = {arith.cvt_expr(v(src), -frac)};"]
            return [f"flags = (int32_t)rmc_fx_rshr64({v(src)}, {frac}u);"]
    return []


def _element(p, where, name, i):
    return f"{where}->{name}[{i}]" if p.law.field(name).size else f"{where}->{name}"


def _outputs(p, v):
    """Statements copying the graph's outputs into out, the flags into `flags` (v(j): node j's value)."""
    return [f"{_element(p, 'out', name, i)} = {arith.cvt_expr(v(src), d)};"
            for name, i, src, d in _copies(p, "out")] + _flags(p, v)


def _next_proven(p):
    fracs = p.formats()
    for name, _, src, _ in _copies(p, "next"):
        assert max(abs(p.ranges[src].lo), abs(p.ranges[src].hi)) * 2.0 ** fracs[name] < 2 ** 31 - 1, name


def _write_next(p, v):
    """The next state, written straight into s after the status word (element by element: a copy loop would
    become a memcpy call); the interval bound proves each conversion cannot saturate."""
    _next_proven(p)
    return [f"        {_element(p, 's', name, i)} = {arith.cvt_expr(v(src), d)};" for name, i, src, d in _copies(p, "next")]


def _table_item(p, j):
    """What the table step reads node j as: its C name, or a constant's integer (a literal of the pool)."""
    n = p.nodes[j]
    return arith.const_int(n.value, p.ranges[j].frac) if n.op == "const" else f"v{j}"


def _copy_table(p, t):
    """The operand byte and conversion code of every output element, then of every next-state element: the table
    step copies them out in loops (copy_out)."""
    out = []
    for kind in ("out", "next"):
        for _, _, src, d in _copies(p, kind):
            out += [t.operand(_table_item(p, src)), table.conversion_code(d)]
    return out


def _copy_loops(p, kind, indent, at=0):
    """Loops (one per field) copying the table step's results of kind out through copy_out, from copy index at."""
    where = "out" if kind == "out" else "s"
    lines, fields = [], {}
    for name, i, _, _ in _copies(p, kind):
        fields.setdefault(name, []).append(i)
    for name, idx in fields.items():
        if not p.law.field(name).size:
            lines.append(f"{indent}{_element(p, where, name, 0)} = copy_out(r, {at}u, &sat);")
        elif idx == list(range(len(idx))):
            lines.append(f"{indent}for (i = 0; i < {len(idx)}; ++i) {where}->{name}[i] = copy_out(r, {at}u + (unsigned)i, &sat);")
        else:
            lines += [f"{indent}{_element(p, where, name, j)} = copy_out(r, {at + k}u, &sat);" for k, j in enumerate(idx)]
        at += len(idx)
    return lines


def _local_arrays(p):
    """(name, length, first slot) of the clamped copies of the inputs and state the step keeps (x_<field>); the
    table step's register file holds them from slot 0, in this order."""
    used = _used(p)
    out, at = [], 0
    for fl in p.law.inputs + p.law.state:
        if fl.name in used or fl.kind == "sign":
            out.append((f"x_{fl.name}", fl.length, at))
            at += fl.length
    return out


def _locals(p, t):
    """The step's locals; with a table t, the clamped copies are the first slots of its register file."""
    arrays = ["    int32_t " + ", ".join(f"{name}[{n}]" for name, n, _ in _local_arrays(p)) + ";"]
    if t is not None:
        views = ", ".join(f"*const {name} = r + {at}" for name, _, at in _local_arrays(p))
        arrays = _alternatives([f"    int32_t r[{t.nreg}];", f"    int32_t {views};"], arrays)
    flags = "flags, " if ("status",) in p.law.bind_out.values() else ""
    return ["    uint32_t sat = 0u, ood = 0u, status;"] + arrays + [f"    int32_t {flags}i;"]


def _alternatives(table_lines, straight_lines):
    return ["#if RMC_FX_TABLE_STEP"] + table_lines + ["#else"] + straight_lines + ["#endif"]


def _live_out(p):
    """What the outputs and the next state read: C names of node values, constants' integers."""
    return [_table_item(p, n.args[0]) for n in p.nodes if n.op == "output"]


def step_table(p):
    """(the node statements as a codegen.table.Table, None) or, where they cannot be encoded, (None, the reason):
    straight-line C serves every build then."""
    inputs = {f"{name}[{i}]": at + i for name, n, at in _local_arrays(p) for i in range(n)}
    try:
        return table.build(list(node_statements(p)), inputs, _live_out(p)), None
    except table.Unencodable as e:
        return None, str(e)


def _copier(p, t):
    """copy_out(r, k): the table step's k-th copied value (the outputs, then the next state), converted."""
    pairs = _copy_table(p, t)
    return [f"static const uint8_t COPY_FROM[{len(pairs)}] = {{"] + table.hex_rows(pairs) + ["};",
            "RMC_FX_SHARED int32_t copy_out(const int32_t *r, unsigned k, uint32_t *sat)",
            "{", "    return table_conv(table_value(r, COPY_FROM[2u * k]), COPY_FROM[2u * k + 1u], sat);", "}", ""]


def _table_namer(p, t):
    """v(j) of the table step: node j's register-file slot (a constant's literal, as in the straight step)."""
    straight = _namer(p.nodes, [r.frac for r in p.ranges])
    return lambda j: straight(j) if p.nodes[j].op == "const" else f"r[{t.operand(f'v{j}')}]"


def _step(p, t):
    pre = prefix(p.law, FX)
    law = p.law
    straight = _namer(p.nodes, [r.frac for r in p.ranges])
    cmd, others = law.limited[0], law.limited[1:]
    L = [f"uint32_t {pre}_step(const {pre}_input *in, {pre}_state *s, {pre}_output *out)", "{"] + _locals(p, t)
    L.append("    if (!in || !s || !out) return RMC_STATUS_BAD_STATE;  /* writes nothing */")
    L += ["#ifdef RMC_FX_INSTRUMENT", "    sat_seen = 0u;", "#endif"]
    L += ["    " + s for s in _clamps(p)]
    L += [f"    if ({_bad_state(p)}) {{", "        status = RMC_STATUS_BAD_STATE | (ood ? RMC_STATUS_OUT_OF_DOMAIN : 0u);",
          "        goto safe;", "    }", "    {"]
    nodes = ["        " + s for s in node_statements(p)] + ["        /* outputs */"] + [
        "        " + s for s in _outputs(p, straight)]
    if t is not None:
        nodes = _alternatives(["        sat += run_nodes(r);", "        /* outputs */"] + _copy_loops(p, "out", "        ") + [
            "        " + s for s in _flags(p, _table_namer(p, t), small=True)], nodes)
    L += nodes
    has_flags = ("status",) in law.bind_out.values()
    L += [f"        status = {'(uint32_t)flags & 0x07u' if has_flags else '0u'};",
          "        if (sat) status |= RMC_STATUS_SATURATED;",
          "        if (ood) status = RMC_STATUS_OUT_OF_DOMAIN;  /* refused: the flags of the clamped inputs do not apply */",
          f"        if (status & 0x{contract.SAFE_BITS:03x}u) {{  /* the bits that call for the safe command */",
          # the computed values are discarded: their saturation is no news (an unreachable target's 0/0 derivative)
          "            status &= ~RMC_STATUS_SATURATED;", "            goto safe;", "        }"]
    assert len(others) == 1, "rmc_fx_limit scales one array with the command"
    n, lim = law.field(cmd).length, f"{cmd.upper()}_LIMIT"
    limit = f"rmc_fx_limit(out->{cmd}, {lim}, {n}u, out->{others[0]}, {law.field(others[0]).length}u)"
    within = [f"        for (i = 0; i < {n} && out->{cmd}[i] <= {lim}[i] && out->{cmd}[i] >= -{lim}[i]; ++i) {{",
              "        }", f"        if (i < {n} && {limit}) {{  /* over a limit: the rare path */"]
    if t is not None:  # rmc_fx_limit checks the limits itself
        within = _alternatives([f"        if ({limit}) {{"], within)
    L += within + ["            status |= RMC_STATUS_LIMITED;", "        }"]
    writes = _write_next(p, straight)  # and proves the next state's conversions cannot saturate, for both steps
    if t is not None:
        writes = _alternatives(_copy_loops(p, "next", "        ", len(_copies(p, "out"))), writes)
    L += writes + ["        return status;", "    }", "safe:  /* the safe command, and the state it resets */"]
    L += ["    " + s for s in _safe_command(p)] + _reset(p, "    ") + ["    return status;", "}", ""]
    return L


def source_text(p):
    pre = prefix(p.law, FX)
    P = pre.upper()
    L = [f"/* {pre}.c: {p.law.title}, integer-only fixed point; robot {p.robot.name} ({len(p.nodes)} nodes).",
         "   Generated by rmc codegen. Do not edit. Saturating int32 arithmetic at per-node binary points. */",
         f'#include "{pre}.h"', '#include "rmc_fx_runtime.h"', "",
         f"#if RMC_FX_RUNTIME_VERSION != {P}_RUNTIME_VERSION",
         f'#error "rmc_fx_runtime.h is not the runtime {pre}.c was generated with (regenerate both with rmc codegen)"',
         "#endif", ""]
    t, why = step_table(p)
    run = [f"/* size builds run the straight-line step too: the table cannot hold it ({why}) */", ""] if t is None else \
        _alternatives(table.interpreter(t) + _copier(p, t), [])
    L += _instrumentation(p) + _domain_arrays(p) + run + _init(p) + _step(p, t)
    return "\n".join(L)


def runtime_files(p):
    """The runtime sources the step needs (codegen/runtime.py picks them by the functions it calls)."""
    return runtime.files_for(source_text(p))


def generate(law, robot, budgets=()):
    """{file name: text} of law's fixed-point controller (its .c and .h; the runtime is runtime_files)."""
    return generate_plan(plan(law.name, robot, budgets))


def generate_plan(p):
    """{file name: text} of the .c and .h of a Plan."""
    pre = prefix(p.law, FX)
    return {f"{pre}.h": header_text(p), f"{pre}.c": source_text(p)}
