"""Floating-point C (f64 double, f32 float) of a control law, written from the SSA walk of its SX graph.

Each live node becomes one `const` local in evaluation order; constants are printed in place (exact: `%.17g`,
or `%.9g` + `f` of the float-rounded value), so the compiler sees the graph exactly as CasADi evaluates it.
Dead nodes (feeding only outputs the C contract drops) are not emitted. Output is a pure function of the graph
and the variant: no timestamps, no dict-order or set-order dependence.
"""
from dataclasses import dataclass
import math

import numpy as np

from . import graph
from .interface import LAWS, STATUS, STATUS_BITS, SAFE_BITS, canonical_variant


@dataclass(frozen=True)
class Variant:
    name: str
    ctype: str
    digits: int          # significant digits that round-trip the type
    suffix: str          # literal suffix
    fn: str              # libm suffix: "" for double, "f" for float
    cflags: tuple        # extra warnings the host build must pass with

    def literal(self, value):
        v = float(value)
        if self.ctype == "float" and np.isfinite(v):
            v = float(np.float32(v)) if abs(v) <= float(np.finfo(np.float32).max) else math.inf
        if not np.isfinite(v):
            raise ValueError(f"constant {value!r} is not finite in {self.ctype}")
        text = f"{v:.{self.digits}g}"
        if not any(ch in text for ch in ".en"):
            text += ".0"
        text += self.suffix
        return f"({text})" if text.startswith("-") else text


VARIANTS = {
    "f64": Variant("f64", "double", 17, "", "", ()),
    "f32": Variant("f32", "float", 9, "f", "f", ("-Wdouble-promotion",)),
}

BASE_CFLAGS = ("-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror")

UNARY_FN = {"sqrt", "sin", "cos", "tan", "asin", "acos", "atan", "fabs", "ceil", "floor", "exp", "log"}
BINARY_FN = {"atan2": "atan2", "fmin": "fmin", "fmax": "fmax", "hypot": "hypot", "copysign": "copysign",
             "pow": "pow", "constpow": "pow"}
INFIX = {"add": "+", "sub": "-", "mul": "*", "div": "/"}
COMPARE = {"lt": "<", "le": "<=", "eq": "==", "ne": "!=", "and": "&&", "or": "||"}


def expression(op, a, v):
    """C expression of one op; a: argument expressions, v: Variant."""
    one, zero, t = v.literal(1.0), v.literal(0.0), v.ctype
    if op in INFIX:
        return f"{a[0]} {INFIX[op]} {a[1]}"
    if op in COMPARE:
        return f"({t})({a[0]} {COMPARE[op]} {a[1]})"
    if op in UNARY_FN:
        return f"{op}{v.fn}({a[0]})"
    if op in BINARY_FN:
        return f"{BINARY_FN[op]}{v.fn}({a[0]}, {a[1]})"
    unary = {"assign": "{0}", "neg": "-{0}", "sq": "{0} * {0}", "twice": v.literal(2.0) + " * {0}",
             "inv": one + " / {0}", "not": f"({t})!" + "{0}"}
    if op in unary:
        return unary[op].format(a[0])
    if op == "sign":
        return f"({a[0]} > {zero} ? {one} : ({a[0]} < {zero} ? {v.literal(-1.0)} : {a[0]}))"
    if op == "if_else_zero":
        return f"({a[0]} ? {a[1]} : {zero})"
    raise NotImplementedError(f"no C form for CasADi op {op!r}")


def live_nodes(ns, keep_output):
    """Indices of nodes needed by the outputs keep_output(out_index) selects."""
    live = [False] * len(ns)
    for k in range(len(ns) - 1, -1, -1):
        n = ns[k]
        if n.op == "output":
            live[k] = keep_output(n.output[0])
        if live[k]:
            for j in n.args:
                live[j] = True
    return live


def step_body(law, v):
    """Lines of `static void compute(in, s, r)`'s body, and the emitted ops' histogram."""
    f = law.function()
    ns = graph.nodes(f)
    in_names = [f.name_in(i) for i in range(f.n_in())]
    out_names = [f.name_out(i) for i in range(f.n_out())]
    live = live_nodes(ns, lambda i: out_names[i] in law.bind_out)
    names, lines, hist = {}, [], {}
    for k, n in enumerate(ns):
        if not live[k]:
            continue
        if n.op == "const":
            names[k] = v.literal(n.value)
            continue
        if n.op == "output":
            target = law.bind_out[out_names[n.output[0]]]
            row = f.sparsity_out(n.output[0]).row()[n.output[1]]
            dest = {"out": lambda: f"r->{target[1]}", "next": lambda: f"r->next_{target[1]}",
                    "flags": lambda: "r->flags"}[target[0]]()
            size = f.size1_out(n.output[0]) * f.size2_out(n.output[0])
            lines.append(f"{dest}{f'[{row}]' if size > 1 else ''} = {names[n.args[0]]};")
            continue
        if n.op == "input":
            where, field = law.bind_in[in_names[n.input[0]]]
            size = f.size1_in(n.input[0]) * f.size2_in(n.input[0])
            src = f"{where}->{field}" + (f"[{f.sparsity_in(n.input[0]).row()[n.input[1]]}]" if size > 1 else "")
            rhs = f"({v.ctype}){src}" if field in law.signs else src
        else:
            rhs = expression(n.op, [names[j] for j in n.args], v)
            hist[n.op] = hist.get(n.op, 0) + 1
        names[k] = f"v{k}"
        lines.append(f"const {v.ctype} v{k} = {rhs};")
    return lines, dict(sorted(hist.items()))


def prefix(law, v):
    return f"rmc_{law.ctrl(v.name)}"


def c_decl(field, real, name_prefix=""):
    t = real if field.ctype == "real" else field.ctype
    dim = f"[{field.size}]" if field.size else ""
    return f"{t} {name_prefix}{field.name}{dim};"


def struct(fields, name, real, comment):
    yield f"typedef struct {{  /* {comment} */"
    for fl in fields:
        yield f"    {c_decl(fl, real):<40}/* {fl.comment} */" if fl.comment else f"    {c_decl(fl, real)}"
    yield f"}} {name};"


def header(law, v, real=None):
    """The public header rmc_<law>_<variant>.h."""
    p = prefix(law, v)
    P = p.upper()
    real = real or v.ctype
    yield f"/* {p}.h: generated by rmc codegen from model.laws ({law.name} law, {v.ctype}). Do not edit. */"
    yield f"#ifndef {P}_H"
    yield f"#define {P}_H"
    yield ""
    yield "#include <stdint.h>"
    yield ""
    yield "#ifndef RMC_STATUS_DEFINED  /* status word bits, the same in every generated controller */"
    yield "#define RMC_STATUS_DEFINED"
    for name, bit, meaning in STATUS_BITS:
        yield f"#define RMC_STATUS_{name:<17}0x{bit:02x}u  /* {meaning} */"
    yield "#endif"
    yield ""
    yield "/* array lengths */"
    for fl in law.inputs + law.state + law.outputs:
        if fl.size:
            yield f"#define {P}_{fl.name.upper()}_LEN {fl.size}"
    yield ""
    yield "#ifdef __cplusplus"
    yield 'extern "C" {'
    yield "#endif"
    yield ""
    yield f"typedef {real} {p}_real;"
    yield ""
    yield from struct(law.inputs, f"{p}_input", f"{p}_real", "one control step's inputs (SPEC order)")
    yield ""
    state_comment = "persistent state, advanced by each successful step"
    if law.reset_on_safe:
        state_comment += "; a safe command sets " + ", ".join(
            f"{name} = {value:g}" for name, value in sorted(law.reset_on_safe.items()))
    yield from struct(law.state, f"{p}_state", f"{p}_real", state_comment)
    yield ""
    yield from struct(law.outputs, f"{p}_output", f"{p}_real", "the command and telemetry")
    yield ""
    yield "/* default gains and branch, heading and seed 0 */"
    yield f"void {p}_init({p}_state *s);"
    yield "/* One step. Returns the status word; on any bit in RMC_STATUS_UNREACHABLE | NONFINITE_INPUT | BAD_STATE |"
    if law.reset_on_safe:
        yield "   NONFINITE_RESULT the output is the safe command (zero rates) and the state is kept but for the"
        yield "   fields the state struct's comment names. A null pointer returns RMC_STATUS_BAD_STATE and writes nothing. */"
    else:
        yield "   NONFINITE_RESULT the output is the safe command (zero rates) and the state is kept. A null pointer"
        yield "   returns RMC_STATUS_BAD_STATE and writes nothing. */"
    yield f"uint32_t {p}_step(const {p}_input *in, {p}_state *s, {p}_output *out);"
    yield ""
    yield "#ifdef __cplusplus"
    yield "}"
    yield "#endif"
    yield ""
    yield f"#endif /* {P}_H */"


def _init_value(field, law, v, gains):
    """A scalar or sign-array state field's initialiser: the branch signs, the default gain or the law's default."""
    if field.name in law.signs:
        return "{" + ", ".join(str(int(b)) for b in law.sign_defaults[field.name]) + "}"
    return v.literal(gains.get(field.name, law.defaults.get(field.name)))


def initial_values(law, v, gains):
    """(state element, initial value) pairs, element by element."""
    for fl in law.state:
        if fl.name in law.signs:
            yield from ((f"{fl.name}[{k}]", str(int(b))) for k, b in enumerate(law.sign_defaults[fl.name]))
        else:
            value = v.literal(gains.get(fl.name, law.defaults.get(fl.name)))
            yield from ((f"{fl.name}[{k}]", value) for k in range(fl.size)) if fl.size else [(fl.name, value)]


def source(law, v):
    """The implementation rmc_<law>_<variant>.c: everything but init and step is static."""
    p = prefix(law, v)
    t = v.ctype
    body, hist = step_body(law, v)
    nexts = [fl for fl in law.state if ("next", fl.name) in law.bind_out.values()]
    has_flags = ("flags",) in law.bind_out.values()
    has_eta_d = any(fl.name == "eta_d" for fl in law.outputs)
    zero = v.literal(0.0)
    gains = {g.field: g.default for g in law.gains}
    scalars = {fl.name for fl in law.state if not fl.size and fl.ctype == "real"}
    assert set(law.reset_on_safe or {}) <= scalars, "reset_on_safe names scalar real state fields"

    yield f"/* {p}.c: generated by rmc codegen from model.laws ({law.name} law, {t}). Do not edit. */"
    yield f"/* {sum(hist.values())} operations: " + ", ".join(f"{k} {n}" for k, n in hist.items()) + " */"
    yield f'#include "{p}.h"'
    yield ""
    yield "#include <math.h>"
    yield ""
    yield "struct result {  /* everything one step computes, before it is checked */"
    for fl in law.outputs:
        yield f"    {c_decl(fl, t)}"
    for fl in nexts:
        yield f"    {c_decl(fl, t, 'next_')}"
    if has_flags:
        yield f"    {t} flags;"
    yield "};"
    yield ""
    yield f"static int all_finite(const {t} *x, int n)"
    yield "{"
    yield "    int k;"
    yield "    for (k = 0; k < n; k++) {"
    yield "        if (!isfinite(x[k])) {"
    yield "            return 0;"
    yield "        }"
    yield "    }"
    yield "    return 1;"
    yield "}"
    yield ""
    yield f"void {p}_init({p}_state *s)"
    yield "{"
    yield "    if (s != 0) {"
    if any(fl.size and fl.ctype == "real" for fl in law.state):
        yield "        /* written out: an initialiser with arrays of zeros becomes a memset call (arm-none-eabi-gcc -O2) */"
        yield from (f"        s->{target} = {value};" for target, value in initial_values(law, v, gains))
    else:
        inits = [f".{fl.name} = {_init_value(fl, law, v, gains)}" for fl in law.state]
        yield f"        const {p}_state initial = {{" + ", ".join(inits) + "};"
        yield "        *s = initial;"
    yield "    }"
    yield "}"
    yield ""
    yield f"static uint32_t check(const {p}_input *in, const {p}_state *s)"
    yield "{"
    yield "    uint32_t status = 0u;"
    if law.signs:
        yield "    int k;"
    for fl in law.inputs:
        yield f"    if (!all_finite(in->{fl.name}, {fl.size or 1})) {{"
        yield "        status |= RMC_STATUS_NONFINITE_INPUT;"
        yield "    }"
    for fl in law.state:
        if fl.name in law.signs:
            yield f"    for (k = 0; k < {fl.size}; k++) {{"
            yield f"        if (s->{fl.name}[k] != 1 && s->{fl.name}[k] != -1) {{"
            yield "            status |= RMC_STATUS_BAD_STATE;"
            yield "        }"
            yield "    }"
        elif fl.name in gains:
            yield f"    if (!(isfinite(s->{fl.name}) && s->{fl.name} > {zero})) {{"
            yield "        status |= RMC_STATUS_BAD_STATE;"
            yield "    }"
        else:
            finite = f"all_finite(s->{fl.name}, {fl.size})" if fl.size else f"isfinite(s->{fl.name})"
            yield f"    if (!{finite}) {{"
            yield "        status |= RMC_STATUS_NONFINITE_INPUT;"
            yield "    }"
    yield "    return status;"
    yield "}"
    yield ""
    yield f"static void compute(const {p}_input *in, const {p}_state *s, struct result *r)"
    yield "{"
    if not any("s->" in line for line in body):
        yield "    (void)s;"
    for line in body:
        yield f"    {line}"
    yield "}"
    yield ""
    yield "/* the law's flags; NONFINITE_RESULT when a command that would be used overflowed */"
    yield "static uint32_t result_status(const struct result *r)"
    yield "{"
    yield "    uint32_t status = 0u;"
    if has_flags:
        yield f"    if (!(r->flags >= {zero} && r->flags < {v.literal(8.0)})) {{  /* bits 0x01-0x04, integral */"
        yield "        return RMC_STATUS_NONFINITE_RESULT;"
        yield "    }"
        yield "    status = (uint32_t)r->flags;"
        yield "    if (status & RMC_STATUS_UNREACHABLE) {"
        yield "        return status;  /* the safe command replaces the result */"
        yield "    }"
    checks = [f"all_finite(r->{fl.name}, {fl.size or 1})" for fl in law.outputs]
    checks += [f"all_finite(r->next_{fl.name}, {fl.size})" if fl.size else f"isfinite(r->next_{fl.name})"
               for fl in nexts]
    yield "    if (!(" + (" &&\n          ".join(checks)) + ")) {"
    yield "        status |= RMC_STATUS_NONFINITE_RESULT;"
    yield "    }"
    yield "    return status;"
    yield "}"
    yield ""
    yield "/* zero rates; eta_d shows the measured configuration (its non-finite elements as 0) */"
    yield f"static void safe_command(const {p}_input *in, {p}_output *out)"
    yield "{"
    if has_eta_d:
        yield "    int k;"
        yield "    for (k = 0; k < RMC_%s_ETA_D_LEN; k++) {" % p[4:].upper()
        yield f"        out->eta_d[k] = isfinite(in->eta[k]) ? in->eta[k] : {zero};"
        yield "    }"
    else:
        yield "    (void)in;"
    for fl in law.outputs:
        if fl.name != "eta_d":  # written out: a zeroing loop would become a memset call
            for k in range(fl.size):
                yield f"    out->{fl.name}[{k}] = {zero};"
    yield "}"
    yield ""
    yield f"uint32_t {p}_step(const {p}_input *in, {p}_state *s, {p}_output *out)"
    yield "{"
    yield "    struct result r;"
    yield "    uint32_t status;"
    yield "    int k;"
    yield "    if (in == 0 || s == 0 || out == 0) {"
    yield "        return RMC_STATUS_BAD_STATE;"
    yield "    }"
    yield "    status = check(in, s);"
    yield "    if (status == 0u) {"
    yield "        compute(in, s, &r);"
    yield "        status = result_status(&r);"
    yield "    }"
    yield f"    if (status & 0x{SAFE_BITS:02x}u) {{  /* UNREACHABLE | NONFINITE_INPUT | BAD_STATE | NONFINITE_RESULT */"
    yield "        safe_command(in, out);"
    for name, value in sorted((law.reset_on_safe or {}).items()):
        yield f"        s->{name} = {v.literal(value)};  /* reset on every safe command (the state struct's comment) */"
    yield "        return status;"
    yield "    }"
    for fl in law.outputs:
        yield f"    for (k = 0; k < {fl.size}; k++) {{"
        yield f"        out->{fl.name}[k] = r.{fl.name}[k];"
        yield "    }"
    for fl in nexts:
        if fl.size:
            yield f"    for (k = 0; k < {fl.size}; k++) {{"
            yield f"        s->{fl.name}[k] = r.next_{fl.name}[k];"
            yield "    }"
        else:
            yield f"    s->{fl.name} = r.next_{fl.name};"
    yield "    return status;"
    yield "}"


def op_counts(law_name, variant):
    """Histogram of the arithmetic the generated step performs (after dead-node removal)."""
    return step_body(LAWS[law_name], VARIANTS[canonical_variant(variant)])[1]


def generate(law_name, variant):
    """{file name: text} of one controller: its .c and public .h."""
    law, v = LAWS[law_name], VARIANTS[canonical_variant(variant)]
    p = prefix(law, v)
    return {f"{p}.h": "\n".join(header(law, v)) + "\n", f"{p}.c": "\n".join(source(law, v)) + "\n"}


assert SAFE_BITS == STATUS["UNREACHABLE"] | STATUS["NONFINITE_INPUT"] | STATUS["BAD_STATE"] | STATUS["NONFINITE_RESULT"]
