"""Floating-point C (f64 double, f32 float) of a law, written from the SSA walk of its SX graph and the law's
contract (model/contract.py, codegen/cheader.py).

Each live node becomes one `const` local in evaluation order; constants are printed in place (exact: `%.17g`,
or `%.9g` + `f` of the float-rounded value). f64 evaluates the graph exactly as CasADi does, with libm. f32 calls
the inline kernels of codegen/runtime/rmc_f32_math.h instead (no libm but sqrtf): each angle wrap of the model
(a - 2 pi ceil((a - pi) / 2 pi)) becomes one rmc_f32_wrap, the sin and cos of one angle one rmc_f32_sincos; and it
multiplies by reciprocals (`variant_nodes`). Dead nodes (feeding only outputs the contract drops) are not emitted.
Around the graph the step checks its inputs (finite, branch signs, gains, the declared domain: each field's box
first), replaces a refused or failed result by the safe command and scales an over-limit command to the actuator
limits. Output is a pure function of the law, the variant and the robot: no timestamps, no dict-order or set-order
dependence.
"""
from rmc.model.contract import SAFE_BITS, STATUS

from . import cheader, graph, runtime
from .cheader import prefix

CHECK_BITS = STATUS["NONFINITE_INPUT"] | STATUS["BAD_STATE"] | STATUS["OUT_OF_DOMAIN"]  # what check() can return

UNARY_FN = {"sqrt", "sin", "cos", "tan", "asin", "acos", "atan", "fabs", "ceil", "floor", "exp", "log"}
BINARY_FN = {"atan2": "atan2", "fmin": "fmin", "fmax": "fmax", "hypot": "hypot", "copysign": "copysign",
             "pow": "pow", "constpow": "pow"}
INFIX = {"add": "+", "sub": "-", "mul": "*", "div": "/"}
COMPARE = {"lt": "<", "le": "<=", "eq": "==", "ne": "!=", "and": "&&", "or": "||"}


def kernels(v):
    """The kernels (rmc_<variant>_<name>) a variant's step calls in place of libm: none for f64."""
    return runtime.f32_kernels() if v.kernels else frozenset()


def isfinite(v):
    return f"rmc_{v.name}_isfinite" if "isfinite" in kernels(v) else "isfinite"


def expression(op, a, v):
    """C expression of one op; a: argument expressions, v: Variant."""
    one, zero, t = v.literal(1.0), v.literal(0.0), v.ctype
    if op in kernels(v):
        return f"rmc_{v.name}_{op}({', '.join(a)})"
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


def _destination(law, f, n):
    target = law.bind_out[f.name_out(n.output[0])]
    row = f.sparsity_out(n.output[0]).row()[n.output[1]]
    size = f.size1_out(n.output[0]) * f.size2_out(n.output[0])
    dest = {"out": lambda: f"out->{target[1]}", "next": lambda: f"r->next_{target[1]}",
            "status": lambda: "r->flags"}[target[0]]()
    return dest + (f"[{row}]" if size > 1 else "")


def _source(law, f, n, v):
    name = law.bind_in[f.name_in(n.input[0])]
    size = f.size1_in(n.input[0]) * f.size2_in(n.input[0])
    where = "in" if law.where(name) == "in" else "s"
    src = f"{where}->{name}" + (f"[{f.sparsity_in(n.input[0]).row()[n.input[1]]}]" if size > 1 else "")
    return f"({v.ctype}){src}" if law.field(name).kind == "sign" else src


def variant_nodes(f, v):
    """The SSA nodes of f as the variant evaluates them. With a wrap kernel each wrap of the model becomes one
    "wrap" node (the rest of its chain dies); with reciprocals a division by a constant becomes a product with its
    reciprocal and a denominator of several divisions is inverted once (a product instead of a division: 1 cycle
    instead of 14 on the M4F; at most an ulp more rounding)."""
    src = graph.nodes(f)
    wraps = "wrap" in kernels(v)
    den_uses = {}
    for n in src:
        if v.reciprocals and n.op == "div" and src[n.args[1]].op != "const":
            den_uses[n.args[1]] = den_uses.get(n.args[1], 0) + 1
    out, new, recip = [], {}, {}

    def emit(node):
        out.append(node)
        return len(out) - 1

    for k, n in enumerate(src):
        x = graph.wrapped(src, k) if wraps else None
        if x is not None:
            new[k] = emit(graph.Node("wrap", args=(new[x],)))
            continue
        if v.reciprocals and n.op == "div" and (src[n.args[1]].op == "const" or den_uses[n.args[1]] > 1):
            b = n.args[1]
            if b not in recip:
                recip[b] = emit(graph.Node("const", value=1.0 / src[b].value) if src[b].op == "const"
                                else graph.Node("inv", args=(new[b],)))
            new[k] = emit(graph.Node("mul", args=(new[n.args[0]], recip[b])))
            continue
        new[k] = emit(graph.Node(n.op, args=tuple(new[j] for j in n.args), value=n.value, input=n.input,
                                 output=n.output))
    return out


def step_body(law, v, f):
    """Lines of `static void compute(in, s, out, r)`'s body, and the emitted ops' histogram."""
    ns = variant_nodes(f, v)
    out_names = [f.name_out(i) for i in range(f.n_out())]
    live = live_nodes(ns, lambda i: out_names[i] in law.bind_out)
    sincos = "sincos" in kernels(v)
    names, lines, hist, pairs = {}, [f"{v.ctype} finite = {v.literal(0.0)};"], {}, set()
    written, summed = [], set()  # output elements; the nodes whose x - x the step sums (0 when all are finite)
    for k, n in enumerate(ns):
        if not live[k]:
            continue
        if n.op == "const":
            names[k] = v.literal(n.value)
            continue
        if n.op == "output":
            dest, src = _destination(law, f, n), n.args[0]
            lines.append(f"{dest} = {names[src]};")
            written.append(dest)
            if dest != "r->flags" and ns[src].op != "const" and src not in summed:
                summed.add(src)
                lines.append(f"finite += {names[src]} - {names[src]};")
            continue
        if n.op == "input":
            rhs = _source(law, f, n, v)
        elif sincos and n.op in ("sin", "cos"):  # one kernel call per angle, the first time either is needed
            x = n.args[0]
            if x not in pairs:
                pairs.add(x)
                lines.append(f"const rmc_{v.name}_pair sc{x} = rmc_{v.name}_sincos({names[x]});")
                hist["sincos"] = hist.get("sincos", 0) + 1
            rhs = f"sc{x}.{n.op[0]}"
        else:
            rhs = expression(n.op, [names[j] for j in n.args], v)
            hist[n.op] = hist.get(n.op, 0) + 1
        names[k] = f"v{k}"
        lines.append(f"const {v.ctype} v{k} = {rhs};")
    assert sorted(written) == sorted(_result_elements(law)), "every result element is written once"
    lines.append("r->finite = finite;")
    return lines, dict(sorted(hist.items()))


def _elements(fl, name):
    return [f"{name}[{k}]" for k in range(fl.size)] if fl.size else [name]


def _result_elements(law):
    """What compute() writes: every output and next-state element, and the flags when the law has them."""
    out = [e for fl in law.outputs for e in _elements(fl, f"out->{fl.name}")]
    out += [e for fl in law.next_state() for e in _elements(fl, f"r->next_{fl.name}")]
    return out + (["r->flags"] if ("status",) in law.bind_out.values() else [])


def _block(head, body):
    yield head
    yield "{"
    yield from (f"    {line}" if line else "" for line in body)
    yield "}"
    yield ""


def _pointer(law, fl):
    where = "in" if law.where(fl.name) == "in" else "s"
    return f"{where}->{fl.name}" if fl.size else f"&{where}->{fl.name}"


def domain_arrays(law, v):
    P = prefix(law, v).upper()
    for fl in cheader.domain_fields(law):
        name = fl.name.upper()
        yield f"static const {v.ctype} {name}_MIN[{fl.length}] = {P}_{name}_MIN;"
        yield f"static const {v.ctype} {name}_MAX[{fl.length}] = {P}_{name}_MAX;"
    name = law.limited[0].upper()
    yield f"static const {v.ctype} {name}_LIMIT[{law.field(law.limited[0]).length}] = {P}_{name}_LIMIT;"
    yield ""


def result_struct(law, v):
    yield "struct result {  /* what one step computes beside its outputs, kept until they are checked */"
    yield from (f"    {cheader.decl(fl, v.ctype, 'next_')}" for fl in law.next_state())
    if ("status",) in law.bind_out.values():
        yield f"    {v.ctype} flags;"
    yield f"    {v.ctype} finite;  /* the sum of x - x over the values above: 0, or NaN when one is not finite */"
    yield "};"
    yield ""


def helpers(v):
    t = v.ctype
    yield from _block(f"static int all_finite(const {t} *x, int n)", [
        "int k;", "for (k = 0; k < n; k++) {", f"    if (!{isfinite(v)}(x[k])) {{", "        return 0;", "    }",
        "}", "return 1;"])
    yield "/* lo[k] <= x[k] <= hi[k] for every k (x finite) */"
    yield from _block(f"static int within(const {t} *x, const {t} *lo, const {t} *hi, int n)", [
        "int k;", "for (k = 0; k < n; k++) {", "    if (!(x[k] >= lo[k] && x[k] <= hi[k])) {", "        return 0;",
        "    }", "}", "return 1;"])


def init_function(law, v):
    p = prefix(law, v)
    body = ["if (s == 0) {", "    return;", "}",
            "/* element by element: an initialiser with arrays of zeros becomes a memset call (arm-none-eabi-gcc) */"]
    for elem, value in cheader.initial_values(law):
        field = elem.split("[")[0]
        body.append(f"s->{elem} = {int(value) if law.field(field).kind == 'sign' else v.literal(value)};")
    yield from _block(f"void {p}_init({p}_state *s)", body)


def _box(law, fl, v, robot):
    """Lines of a C condition: every element of fl inside its declared domain, so finite (the bounds are), and
    positive for a gain; |x| <= max where the domain is symmetric."""
    where, name = "in" if law.where(fl.name) == "in" else "s", fl.name.upper()
    conds = []
    for k, (lo, hi) in enumerate(fl.intervals(robot)):
        x = f"{where}->{fl.name}" + (f"[{k}]" if fl.size else "")
        lo, hi = v.inward(lo, hi)
        cond = (f"fabs{v.fn}({x}) <= {name}_MAX[{k}]" if lo == -hi
                else f"{x} >= {name}_MIN[{k}] && {x} <= {name}_MAX[{k}]")
        conds.append(cond + (f" && {x} > {v.literal(0.0)}" if fl.kind == "gain" and lo <= 0 else ""))
    head = "if (!("
    return [(head if k == 0 else " " * len(head)) + c + (" &&" if k < len(conds) - 1 else ")) {")
            for k, c in enumerate(conds)]


def _check_field(law, fl, v, robot):
    """Sign fields element by element; any other field's box, and only when it fails the test that tells a
    non-finite value (NONFINITE_INPUT, or BAD_STATE for a gain) from one out of the domain."""
    if fl.kind == "sign":
        n = fl.length
        return [f"for (k = 0; k < {n}; k++) {{", f"    if (s->{fl.name}[k] != 1 && s->{fl.name}[k] != -1) {{",
                "        status |= RMC_STATUS_BAD_STATE;", "    }", "}"]
    ptr, n, name = _pointer(law, fl), fl.length, fl.name.upper()
    domain = [f"if (!within({ptr}, {name}_MIN, {name}_MAX, {n})) {{", "    status |= RMC_STATUS_OUT_OF_DOMAIN;", "}"]
    if fl.kind == "gain":  # not finite or not positive: a bad state; and checked against its domain when finite
        which = [f"if (!all_finite({ptr}, {n})) {{", "    status |= RMC_STATUS_BAD_STATE;", "} else {",
                 f"    if (!({ptr[1:]} > {v.literal(0.0)})) {{", "        status |= RMC_STATUS_BAD_STATE;", "    }"] + [
                     "    " + line for line in domain] + ["}"]
    else:
        which = [f"if (!all_finite({ptr}, {n})) {{", "    status |= RMC_STATUS_NONFINITE_INPUT;", "} else {"] + [
            "    " + line for line in domain] + ["}"]
    return _box(law, fl, v, robot) + ["    " + line for line in which] + ["}"]


def check_function(law, v, robot):
    """Inputs and state: finite (else NONFINITE_INPUT), signs and gains (else BAD_STATE), in the declared domain
    (else OUT_OF_DOMAIN)."""
    p = prefix(law, v)
    body = ["uint32_t status = 0u;"] + (["int k;"] if any(f.kind == "sign" for f in law.state) else [])
    for fl in law.inputs + law.state:
        body += _check_field(law, fl, v, robot)
    body.append("return status;")
    yield from _block(f"static uint32_t check(const {p}_input *in, const {p}_state *s)", body)


def compute_function(law, v, f):
    """The graph: the outputs into out (a refused step overwrites them with the safe command), the rest into r."""
    p = prefix(law, v)
    body, hist = step_body(law, v, f)
    if not any("s->" in line for line in body):
        body = ["(void)s;"] + body
    yield from _block(f"static void compute(const {p}_input *in, const {p}_state *s, {p}_output *out, "
                      "struct result *r)", body)


def result_status_function(law, v):
    zero = v.literal(0.0)
    body = ["uint32_t status = 0u;"]
    if ("status",) in law.bind_out.values():
        body += [f"if (!(r->flags >= {zero} && r->flags < {v.literal(8.0)})) {{  /* bits 0x01-0x04, integral */",
                 "    return RMC_STATUS_NONFINITE_RESULT;", "}", "status = (uint32_t)r->flags;",
                 "if (status & RMC_STATUS_UNREACHABLE) {", "    return status;  /* the safe command replaces the result */",
                 "}"]
    body += [f"if (!(r->finite == {zero})) {{", "    status |= RMC_STATUS_NONFINITE_RESULT;", "}", "return status;"]
    yield "/* the law's flags; NONFINITE_RESULT when a command that would be used overflowed */"
    yield from _block("static uint32_t result_status(const struct result *r)", body)


def safe_function(law, v):
    """Zero rates; copied elements (eta_d = eta) with their non-finite values as 0. Written out element by
    element: a zeroing loop would become a memset call."""
    p = prefix(law, v)
    zero = v.literal(0.0)
    body = [f"out->{elem} = {isfinite(v)}(in->{src}) ? in->{src} : {zero};" if src else f"out->{elem} = {zero};"
            for elem, src in cheader.safe_elements(law)]
    if not any("in->" in line for line in body):
        body = ["(void)in;"] + body
    yield "/* the safe command: " + ", ".join(
        f"{k} = {'measured ' + s if isinstance(s, str) else 0}" for k, s in law.safe.items()) + " */"
    yield from _block(f"static void safe_command(const {p}_input *in, {p}_output *out)", body)


def limit_function(law, v):
    """Scale the command as a whole so every |kappa_i| is within its limit (then clip the last rounding)."""
    cmd, others = law.limited[0], law.limited[1:]
    n = law.field(cmd).length
    name, one = cmd.upper(), v.literal(1.0)
    over = [f"fabs{v.fn}(out->{cmd}[{k}]) > {name}_LIMIT[{k}]" for k in range(n)]
    body = [f"{v.ctype} ratio = {v.literal(0.0)}, scale;", "int k;",
            "if (!(" + " ||\n      ".join(over) + ")) {", "    return 0u;  /* within the limits: no ratio above 1 */",
            "}", f"for (k = 0; k < {n}; k++) {{",
            f"    const {v.ctype} q = fabs{v.fn}(out->{cmd}[k]) / {name}_LIMIT[k];",
            "    ratio = q > ratio ? q : ratio;", "}", f"if (!(ratio > {one})) {{", "    return 0u;", "}",
            f"scale = {one} / ratio;"]
    for other in others:
        body += [f"for (k = 0; k < {law.field(other).length}; k++) {{", f"    out->{other}[k] *= scale;", "}"]
    body += [f"for (k = 0; k < {n}; k++) {{", f"    const {v.ctype} x = out->{cmd}[k] * scale;",
             f"    out->{cmd}[k] = x > {name}_LIMIT[k] ? {name}_LIMIT[k] : (x < -{name}_LIMIT[k] ? -{name}_LIMIT[k] : x);",
             "}", "return RMC_STATUS_LIMITED;"]
    yield "/* RMC_STATUS_LIMITED when the command was over an actuator limit (scaled as a whole, direction kept) */"
    yield from _block(f"static uint32_t limit_command({prefix(law, v)}_output *out)", body)


def refuse_function(law, v):
    p = prefix(law, v)
    body = ["safe_command(in, out);"]
    body += [f"s->{name} = {v.literal(value)};  /* reset on every safe command */"
             for name, value in sorted(law.reset_on_safe.items())]
    if not law.reset_on_safe:
        body.append("(void)s;")
    body.append("return status;")
    yield "/* the safe command for status, the state kept but for the law's reset */"
    yield from _block(f"static uint32_t refuse(const {p}_input *in, {p}_state *s, {p}_output *out, uint32_t status)",
                      body)


def step_function(law, v):
    p = prefix(law, v)
    assert not CHECK_BITS & ~SAFE_BITS, "check() refuses with safe-command bits only"
    body = ["struct result r;", "uint32_t status;", "if (in == 0 || s == 0 || out == 0) {",
            "    return RMC_STATUS_BAD_STATE;", "}", "status = check(in, s);", "if (status != 0u) {",
            "    return refuse(in, s, out, status);", "}", "compute(in, s, out, &r);", "status = result_status(&r);",
            f"if (status & 0x{SAFE_BITS:03x}u) {{  /* the bits that call for the safe command */",
            "    return refuse(in, s, out, status);", "}", "status |= limit_command(out);"]
    body += [f"s->{e} = r.next_{e};" for fl in law.next_state() for e in _elements(fl, fl.name)]
    body.append("return status;")
    yield from _block(f"uint32_t {p}_step(const {p}_input *in, {p}_state *s, {p}_output *out)", body)


def header_text(law, v, robot):
    bounds = lambda fl, lo, hi: tuple(v.literal(x) for x in v.inward(lo, hi))  # noqa: E731
    defines = list(cheader.domain_defines(law, v, robot, bounds))
    defines.append(cheader.limit_define(law, v, robot, lambda x: v.literal(v.inward(-x, x)[1])))  # never above
    return "\n".join(cheader.header(law, v, robot, v.ctype, defines)) + "\n"


def source_text(law, v, robot):
    p = prefix(law, v)
    f = law.function(robot)
    _, hist = step_body(law, v, f)
    lines = [f"/* {p}.c: {law.title}, {v.ctype}; robot {robot.name}. Generated by rmc codegen. Do not edit. */",
             f"/* {sum(hist.values())} operations: " + ", ".join(f"{k} {n}" for k, n in hist.items()) + " */",
             f'#include "{p}.h"', "", "#include <math.h>", ""]
    if v.kernels:
        lines += [f'#include "{runtime.F32_HEADER}"',
                  f"#if {runtime.F32_VERSION_MACRO} != {runtime.version_literal()}",
                  f'#error "{runtime.F32_HEADER} is not the one {p}.c was generated with (regenerate both with rmc '
                  'codegen)"', "#endif", ""]
    for part in (domain_arrays(law, v), result_struct(law, v), helpers(v), init_function(law, v),
                 check_function(law, v, robot), compute_function(law, v, f), result_status_function(law, v),
                 safe_function(law, v), refuse_function(law, v), limit_function(law, v), step_function(law, v)):
        lines += list(part)
    return "\n".join(lines).rstrip("\n") + "\n"


def op_counts(law, v, robot):
    """Histogram of the arithmetic the generated step performs (after dead-node removal)."""
    return step_body(law, v, law.function(robot))[1]


def generate(law, v, robot):
    """{file name: text} of one controller: its .c and public .h (f32: and the stamped kernel header)."""
    p = prefix(law, v)
    files = {f"{p}.h": header_text(law, v, robot), f"{p}.c": source_text(law, v, robot)}
    if v.kernels:
        files.update(runtime.f32_files())
    return files
