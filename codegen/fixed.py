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

from . import arith, budget, cheader, domain, ranges, runtime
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


def _outputs(p):
    """Statements copying the graph's outputs into out, the flags into `flags`, next state into `nx_<field>`."""
    f = p.law.function(p.robot)
    fracs = p.formats()
    v = _namer(p.nodes, [r.frac for r in p.ranges])
    lines = []
    for k, n in enumerate(p.nodes):
        if n.op != "output":
            continue
        src = n.args[0]
        target = p.law.bind_out[f.name_out(n.output[0])]
        if target[0] == "status":
            lines.append(f"flags = (int32_t)rmc_fx_rshr64({v(src)}, {max(p.ranges[src].frac, 0)}u);")
            continue
        name = target[1]
        value = arith.cvt_expr(v(src), fracs[name] - p.ranges[src].frac)
        if target[0] == "out":
            lines.append(f"out->{name}[{n.output[1]}] = {value};")
    return lines


def _write_next(p):
    """The next state, written straight into s after the status word (element by element: a copy loop would
    become a memcpy call); the interval bound proves each conversion cannot saturate."""
    f = p.law.function(p.robot)
    fracs = p.formats()
    v = _namer(p.nodes, [r.frac for r in p.ranges])
    lines = []
    for n in p.nodes:
        if n.op != "output":
            continue
        target = p.law.bind_out[f.name_out(n.output[0])]
        if target[0] != "next":
            continue
        src, name = n.args[0], target[1]
        assert max(abs(p.ranges[src].lo), abs(p.ranges[src].hi)) * 2.0 ** fracs[name] < 2 ** 31 - 1, name
        elem = f"s->{name}[{n.output[1]}]" if p.law.field(name).size else f"s->{name}"
        lines.append(f"        {elem} = {arith.cvt_expr(v(src), fracs[name] - p.ranges[src].frac)};")
    return lines


def _locals(p):
    used = _used(p)
    xs = ", ".join(f"x_{fl.name}[{fl.length}]" for fl in p.law.inputs + p.law.state
                   if fl.name in used or fl.kind == "sign")
    flags = "flags, " if ("status",) in p.law.bind_out.values() else ""
    return ["    uint32_t sat = 0u, ood = 0u, status;", f"    int32_t {xs};", f"    int32_t {flags}i;"]


def _step(p):
    pre = prefix(p.law, FX)
    law = p.law
    cmd, others = law.limited[0], law.limited[1:]
    safe = ["            " + s for s in _safe_command(p)] + _reset(p, "            ")
    L = [f"uint32_t {pre}_step(const {pre}_input *in, {pre}_state *s, {pre}_output *out)", "{"] + _locals(p)
    L.append("    if (!in || !s || !out) return RMC_STATUS_BAD_STATE;  /* writes nothing */")
    L += ["#ifdef RMC_FX_INSTRUMENT", "    sat_seen = 0u;", "#endif"]
    L += ["    " + s for s in _clamps(p)]
    L += [f"    if ({_bad_state(p)}) {{", "        {"] + ["    " + s for s in safe] + [
          "        }", "        return RMC_STATUS_BAD_STATE | (ood ? RMC_STATUS_OUT_OF_DOMAIN : 0u);", "    }", "    {"]
    L += ["        " + s for s in node_statements(p)]
    L.append("        /* outputs */")
    L += ["        " + s for s in _outputs(p)]
    has_flags = ("status",) in law.bind_out.values()
    L += [f"        status = {'(uint32_t)flags & 0x07u' if has_flags else '0u'};",
          "        if (sat) status |= RMC_STATUS_SATURATED;",
          "        if (ood) status = RMC_STATUS_OUT_OF_DOMAIN;  /* refused: the flags of the clamped inputs do not apply */",
          f"        if (status & 0x{contract.SAFE_BITS:03x}u) {{  /* the bits that call for the safe command */"]
    # the computed values are discarded: their saturation is no news (an unreachable target's 0/0 derivative)
    L += safe + ["            return status & ~RMC_STATUS_SATURATED;", "        }"]
    assert len(others) == 1, "rmc_fx_limit scales one array with the command"
    n, lim = law.field(cmd).length, f"{cmd.upper()}_LIMIT"
    L += [f"        for (i = 0; i < {n} && out->{cmd}[i] <= {lim}[i] && out->{cmd}[i] >= -{lim}[i]; ++i) {{",
          "        }",
          f"        if (i < {n} && rmc_fx_limit(out->{cmd}, {lim}, {n}u, out->{others[0]}, "
          f"{law.field(others[0]).length}u)) {{  /* over a limit: the rare path */",
          "            status |= RMC_STATUS_LIMITED;", "        }"]
    L += _write_next(p) + ["        return status;", "    }", "}", ""]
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
    L += _instrumentation(p) + _domain_arrays(p) + _init(p) + _step(p)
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
