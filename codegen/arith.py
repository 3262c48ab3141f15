"""How each node of a fixed-point graph is computed: its arithmetic tier, the C expression, the cycles it costs
and the rounding error it makes, side by side (the generator emits the expression, the error budget of
codegen/budget.py adds up the errors and picks the tiers).

An Option of a node is one way to compute it: `cost` (ARMv6-M cycles, the measured micro-costs of the runtime's
inline functions inside a step), `errors` ({node: absolute error bound}: the node's own rounding, and the rounding
of each operand the node converts to another format, charged to that operand, whose sensitivity carries it) and
`emit(v)` (the C expression; v(j) names node j's local). Options of a node come cheapest first; where a tier is
not available (a shift not proven to fit, a product shift outside a kernel's range) it is not offered.

Every error bound here holds for every input: it follows from the formats and the runtime's stated accuracies,
not from samples. A left shift or an unchecked 32-bit sum is used only where the node's (or operand's) proven
interval, with FIT_HEADROOM for the errors accumulated upstream, fits the format; otherwise the checked form
(saturating, counted) or the 64-bit form is emitted.
"""
from dataclasses import dataclass, field
import math
from typing import Callable

from . import kernels
from .ranges import BOOL_OPS

INT32_MAX = 2 ** 31 - 1
FIT_HEADROOM = 1 + 2 ** -6   # a proven magnitude must fit with 1/64 to spare for upstream rounding error
MUL3_MAX_SHIFT = 4           # the 3-MULS top word shifted left by at most 4 (its error at most 32 LSB)
MUL3S_TARGET = 36            # operands shifted up toward this product shift (the top word's error 0.625 LSB there)

# ARMv6-M cycles inside a step at -O2 (measured on the emulator's timing model, see docs/fixed-point.md; mul64_fit
# estimated from the step: 26 products moved from rmc_fx_mul to rmc_fx_mul_fit took about 400 cycles fewer)
COST = {"add32": 5, "add32s": 9, "add64": 39, "mul3": 18, "mul64": 50, "mul64_fit": 34, "cvt": 3, "cmp32": 3, "cmp64": 20,
        "select": 4, "wrap": 30, "ceil": 10, "not": 2, "and": 4, "or": 4, "if_else_zero": 4}

ANGLE_FRAC, UNIT_FRAC = 29, 30  # the kernels' angle results are Q29, their unit arguments and sin/cos Q30
BAM_ERROR_TURNS = 2 ** -30    # rmc_fx_bam: 2^-30 turn + 2.4e-10 |angle|
BAM_ERROR_REL = 2.4e-10


@dataclass(frozen=True)
class Option:
    tier: str
    cost: float
    errors: dict = field(default_factory=dict)   # node -> absolute error bound charged to it
    emit: Callable = None                       # v -> C expression


def lsb(f):
    return 2.0 ** -f


def lit(i):
    return f"INT32_C({i})" if i >= 0 else f"-INT32_C({-i})"


def cvt_expr(expr, d):
    """expr (an int32 C expression) moved by d fraction bits: rmc_fx_cvt, saturating and counted."""
    assert d <= 31, "format change by more than 31 bits would overflow the 64-bit alignment"
    return expr if d == 0 else f"rmc_fx_cvt({expr}, {d}, &sat)"


def wrap_turns(m):
    """The most turns rmc_fx_wrap takes off or adds to an angle of magnitude at most m: a turn is taken off while
    a > pi, added while a <= -pi, so floor((m - pi) / 2 pi) + 1 from pi on (with 1e-6 to spare for the rounded
    pi and 2 pi), none below. Each turn is the rounded 2 pi, off by at most half an LSB."""
    return 0 if m < math.pi - 1e-6 else math.floor((m - math.pi) / (2 * math.pi) + 1e-6) + 1


def const_int(value, f):
    """round(value 2^f), clamped to +-INT32_MAX (a constant that does not fit is the nearest that does)."""
    return max(-INT32_MAX, min(INT32_MAX, int(round(value * 2.0 ** f))))


class Graph:
    """The nodes, their ranges and formats, and what can be proven about shifting them."""

    def __init__(self, nodes, ranges):
        self.ns, self.rs = nodes, ranges
        self.fr = [r.frac for r in ranges]
        self.grain = []
        for k, n in enumerate(nodes):
            self.grain.append(self._grain(k, n))

    def _grain(self, k, n):
        """The fewest fraction bits that hold node k's every value exactly (its format's, unless its values are
        coarser: integers, constants, a choice between such), so converting it to at least that many is exact."""
        if n.op in BOOL_OPS:
            return 0
        if n.op == "const":
            f = -31
            while f < self.fr[k] and not float(n.value * 2.0 ** f).is_integer():
                f += 1
            return f
        if n.op == "if_else_zero":
            return min(self.grain[n.args[1]], self.fr[k])
        if n.op in ("add", "sub", "neg", "assign", "fmin", "fmax"):
            g = max(self.grain[j] for j in n.args)
            return g if g <= self.fr[k] else self.fr[k]
        return self.fr[k]

    def magnitude(self, j):
        """A bound on |node j|'s fixed-point value: its interval (proven, or the saturation range it cannot leave)."""
        r = self.rs[j]
        return max(abs(r.lo), abs(r.hi))

    def fits(self, j, f):
        """Node j's value, with headroom for upstream error, is proven to fit at f fraction bits."""
        m = self.magnitude(j)
        return math.isfinite(m) and m * FIT_HEADROOM * 2.0 ** f <= INT32_MAX

    def convert(self, j, f, v):
        """(C expression of node j at f fraction bits, its rounding error). Constants become literals at f
        (never a saturating conversion of a rounded constant); left shifts unchecked where proven to fit."""
        n, fa = self.ns[j], self.fr[j]
        if n.op == "const":
            i = const_int(n.value, f)
            return lit(i), abs(n.value - i * lsb(f))
        d = f - fa
        if d == 0:
            return v(j), 0.0
        if d < 0:
            return cvt_expr(v(j), d), (lsb(f) / 2 if self.grain[j] > f else 0.0)
        if self.fits(j, f):
            return f"rmc_fx_shl({v(j)}, {d}u)", 0.0
        return cvt_expr(v(j), d), 0.0

    def shift_proven(self, j, f):
        """Converting node j to f needs no saturation check (a right shift, or a left shift proven to fit)."""
        if self.ns[j].op == "const":
            return abs(self.ns[j].value) * 2.0 ** f <= INT32_MAX + 0.5
        return f <= self.fr[j] or self.fits(j, f)


def _charge(errors, j, e):
    if e:
        errors[j] = errors.get(j, 0.0) + e


def _sum_options(g, k):
    n, a, fo = g.ns[k], g.ns[k].args, g.fr[k]
    fa = [g.fr[j] for j in a]
    opts = []
    if all(g.shift_proven(j, fo) for j in a):
        def emit32(v, checked=not g.fits(k, fo)):
            (x, _), (y, _) = g.convert(a[0], fo, v), g.convert(a[1], fo, v)
            return f"rmc_fx_{n.op}32s({x}, {y}, &sat)" if checked else f"rmc_fx_{n.op}32({x}, {y})"
        errors = {}
        for j in a:
            _charge(errors, j, g.convert(j, fo, lambda i: "")[1])
        opts.append(Option("add32s" if not g.fits(k, fo) else "add32", COST["add32s" if not g.fits(k, fo) else "add32"],
                           errors, emit32))
    c = min(max(fa), min(fa) + 31)
    if c - fo <= 62:
        def emit64(v):
            return f"rmc_fx_{n.op}({v(a[0])}, {c - fa[0]}, {v(a[1])}, {c - fa[1]}, {c - fo}u, &sat)"
        own = lsb(fo) / 2 if c > fo and max(g.grain[j] for j in a) > fo else 0.0
        errors = {k: own} if own else {}
        for j, f in zip(a, fa):
            if f > c:
                _charge(errors, j, lsb(c) / 2)
        opts.append(Option("add64", COST["add64"], errors, emit64))
    return opts


def mul3_error(s):
    """rmc_fx_mul3's bound in LSB of its result at shift s (the runtime header derives it)."""
    return 2.0 if s == 32 else 2.0 ** (33 - s) + 0.5


def _widest(g, j, s):
    """The most fraction bits node j's value is proven to fit at, while the product's shift s stays below
    MUL3S_TARGET (a constant stays at its own format, already the widest)."""
    f = g.fr[j]
    while g.ns[j].op != "const" and s < MUL3S_TARGET and g.fits(j, f + 1):
        f, s = f + 1, s + 1
    return f


def widened(g, k):
    """The operand formats of product k's mul3s tier: the first operand shifted up, then the second (a square's
    operand once)."""
    n = g.ns[k]
    a = (n.args[0], n.args[0]) if n.op == "sq" else n.args
    s = g.fr[a[0]] + g.fr[a[1]] - g.fr[k]
    f0 = _widest(g, a[0], s)
    return (f0, f0) if a[1] == a[0] else (f0, _widest(g, a[1], s + f0 - g.fr[a[0]]))


def _mul3_option(g, k, tier, a, f_in):
    """The 3-MULS product of a's nodes converted to f_in (left shifts proven to fit): at its shift s, or at 32 and
    shifted left where s falls short by at most MUL3_MAX_SHIFT and the result is proven to fit; None where neither
    holds. Each operand shifted costs a cycle."""
    fo = g.fr[k]
    s = f_in[0] + f_in[1] - fo
    cost = COST["mul3"] + len({j for j, f in zip(a, f_in) if f != g.fr[j]})

    def operands(v):
        return ", ".join(g.convert(j, f, v)[0] for j, f in zip(a, f_in))
    if s >= 32:
        return Option(tier, cost, {k: mul3_error(s) * lsb(fo)}, lambda v: f"rmc_fx_mul3({operands(v)}, {s}u)")
    d = 32 - s
    if d > MUL3_MAX_SHIFT or not g.fits(k, fo):
        return None
    return Option(tier, cost + 1, {k: mul3_error(32) * lsb(fo - d)},
                  lambda v: f"rmc_fx_shl(rmc_fx_mul3({operands(v)}, 32u), {d}u)")


def _product_options(g, k):
    n, fo = g.ns[k], g.fr[k]
    a = (n.args[0], n.args[0]) if n.op == "sq" else n.args
    flag = [j for j in a if g.ns[j].op in BOOL_OPS]
    if n.op == "mul" and flag:  # x * (0 or 1): a selection, exact but for x's conversion
        b = flag[0]
        x = a[1] if b == a[0] else a[0]
        errors = {}
        _charge(errors, x, g.convert(x, fo, str)[1])
        return [Option("select", COST["select"], errors, lambda v: f"{v(b)} != 0 ? {g.convert(x, fo, v)[0]} : 0")]
    s = g.fr[a[0]] + g.fr[a[1]] - fo
    opts = []
    plain = _mul3_option(g, k, "mul3", a, (g.fr[a[0]], g.fr[a[1]]))
    if plain is not None:
        opts.append(plain)
    f_up = widened(g, k)
    if f_up != (g.fr[a[0]], g.fr[a[1]]):
        shifted = _mul3_option(g, k, "mul3s", a, f_up)
        if shifted is not None and (plain is None or shifted.errors[k] < plain.errors[k]):
            opts.append(shifted)
    if 1 <= s <= 32 and g.fits(k, fo):
        opts.append(Option("mul64", COST["mul64_fit"], {k: lsb(fo) / 2},
                           lambda v: f"rmc_fx_mul_fit({v(a[0])}, {v(a[1])}, {s}u)"))
    else:
        opts.append(Option("mul64", COST["mul64"], {k: lsb(fo) / 2} if s > 0 else {},
                           lambda v: f"rmc_fx_mul({v(a[0])}, {v(a[1])}, {s}u, &sat)"))
    return opts


FLIPPED = {"<": ">", "<=": ">=", ">=": "<=", ">": "<", "==": "==", "!=": "!="}


def _int_literal(i):
    return "INT32_MIN" if i == -2 ** 31 else lit(i)


def _against_constant(x, sym, t):
    """C expression of (int32 x) sym t for a real t, exact for every int32 x: t rounded up or down to the
    integer that keeps the comparison (1 or 0 where t lies beyond the int32 range)."""
    lo, hi = -2 ** 31, INT32_MAX
    if sym in ("==", "!="):
        hit = t == math.floor(t) and lo <= t <= hi
        if not hit:
            return "1" if sym == "!=" else "0"
        return f"{x} {sym} {_int_literal(int(t))}"
    bound = math.floor(t) if sym in ("<=", ">") else math.ceil(t)
    always = {"<=": bound >= hi, "<": bound > hi, ">=": bound <= lo, ">": bound < lo}[sym]
    never = {"<=": bound < lo, "<": bound <= lo, ">=": bound > hi, ">": bound >= hi}[sym]
    if always or never:
        return "1" if always else "0"
    return f"{x} {sym} {_int_literal(bound)}"


def _exact_compare(g, a, b, sym, v):
    """(C expression comparing nodes a and b exactly, its tier): against a constant in 32 bits at the other
    operand's format (the constant's exact value rounded the way that keeps the comparison); in 32 bits at the
    finer format where both are proven to fit there; else aligned in 64 bits."""
    if (g.ns[a].op == "const") != (g.ns[b].op == "const"):
        x, c, sym = (a, b, sym) if g.ns[b].op == "const" else (b, a, FLIPPED[sym])
        return f"({_against_constant(v(x), sym, g.ns[c].value * 2.0 ** g.fr[x])})", "cmp32"
    fa, fb = g.fr[a], g.fr[b]
    c = max(fa, fb)
    if all(g.shift_proven(j, c) and g.convert(j, c, str)[1] == 0.0 for j in (a, b)):
        return f"{g.convert(a, c, v)[0]} {sym} {g.convert(b, c, v)[0]}", "cmp32"
    c = min(max(fa, fb), min(fa, fb) + 31)
    return f"rmc_fx_align({v(a)}, {c - fa}) {sym} rmc_fx_align({v(b)}, {c - fb})", "cmp64"


def _compare_options(g, k):
    n, a = g.ns[k], g.ns[k].args
    sym = {"lt": "<", "le": "<=", "eq": "==", "ne": "!="}[n.op]
    tier = _exact_compare(g, a[0], a[1], sym, str)[1]
    return [Option(tier, COST[tier], {}, lambda v: f"(int32_t)({_exact_compare(g, a[0], a[1], sym, v)[0]})")]


def _selected(g, k, j, v):
    """Operand j put at node k's format, where it is the one selected (fmin, fmax): then its value lies in the
    node's interval, so a left shift is unchecked where the node fits its format."""
    fo = g.fr[k]
    if g.ns[j].op == "const" or fo <= g.fr[j] or not g.fits(k, fo):
        return g.convert(j, fo, v)[0]
    return f"rmc_fx_shl({v(j)}, {fo - g.fr[j]}u)"


def _minmax_options(g, k):
    """fmin(a, b) = a if a <= b else b (fmax: >=), the comparison exact, then only the selected operand converted
    (the other may not fit the result's format: a clamp's wide argument)."""
    n, (a, b), fo = g.ns[k], g.ns[k].args, g.fr[k]
    sym = "<=" if n.op == "fmin" else ">="
    tier = _exact_compare(g, a, b, sym, str)[1]
    errors = {}
    for j in (a, b):
        _charge(errors, j, g.convert(j, fo, str)[1])

    def emit(v):
        return f"({_exact_compare(g, a, b, sym, v)[0]}) ? {_selected(g, k, a, v)} : {_selected(g, k, b, v)}"
    return [Option(n.op, COST[tier] + 2, errors, emit)]


def _kernel_out(g, k, call, f_kernel):
    """A kernel's result (at f_kernel bits) put at the node's format: expression and rounding error."""
    fo = g.fr[k]
    return cvt_expr(call, fo - f_kernel), (lsb(fo) / 2 if fo < f_kernel else 0.0)


def _tiers(g, k, family, own_error, emit_of, charges=None):
    """Options of node k over the kernels of a family (codegen/kernels.py), cheapest first, a dearer one kept only
    where it is more accurate; own_error(kernel): the node's error with it, emit_of(kernel): its expression."""
    out = []
    for kern in kernels.family(family):
        e = own_error(kern)
        if e is None or (out and e >= out[-1].errors[k]):
            continue
        errors = {k: e}
        for j, x in (charges or {}).items():
            _charge(errors, j, x)
        out.append(Option(kern.name, kern.cost(), errors, emit_of(kern)))
    return out


def _kernel_options(g, k):
    n, a, fo = g.ns[k], g.ns[k].args, g.fr[k]
    fa = [g.fr[j] for j in a]
    if n.op == "atan2":
        # one scale for both: the finer operand's where the coarser one is proven to fit there (exact), else
        # the coarser's (the finer one rounds; an operand rounded by e moves the angle by e / r, its sensitivity
        # carries the 1 / r)
        c = max(fa) if all(g.shift_proven(j, max(fa)) for j in a) else min(fa)
        charges = {j: g.convert(j, c, str)[1] for j in a}

        def emit_of(kern):
            return lambda v: _kernel_out(
                g, k, f"{kern.name}({g.convert(a[0], c, v)[0]}, {g.convert(a[1], c, v)[0]})", ANGLE_FRAC)[0]
        return _tiers(g, k, "atan2", lambda kern: kern.bound.absolute + _kernel_out(g, k, "", ANGLE_FRAC)[1],
                      emit_of, charges)
    charges = {a[0]: g.convert(a[0], UNIT_FRAC, str)[1]}

    def emit_of(kern):
        return lambda v: _kernel_out(g, k, f"{kern.name}({g.convert(a[0], UNIT_FRAC, v)[0]}, &sat)", ANGLE_FRAC)[0]
    return _tiers(g, k, n.op, lambda kern: kern.bound.absolute + _kernel_out(g, k, "", ANGLE_FRAC)[1], emit_of,
                  charges)


def _relative(g, k, kern):
    """A sqrt or division kernel's error bound at node k (its result is at the node's format)."""
    return kern.bound.absolute * lsb(g.fr[k]) + kern.bound.relative * g.magnitude(k)


def _root_options(g, k):
    a, fo = g.ns[k].args[0], g.fr[k]
    s = 2 * fo - g.fr[a]

    def own(kern):
        lo, hi = kernels.shifts(kern)
        return _relative(g, k, kern) if lo <= s <= hi else None
    return _tiers(g, k, "sqrt", own, lambda kern: lambda v: f"{kern.name}({v(a)}, {s}, &sat)")


def _quotient_options(g, k):
    (a, b), fo = g.ns[k].args, g.fr[k]
    s = fo + g.fr[b] - g.fr[a]

    def own(kern):
        lo, hi = kernels.shifts(kern)
        return _relative(g, k, kern) if lo <= s <= hi else None
    return _tiers(g, k, "div", own, lambda kern: lambda v: f"{kern.name}({v(a)}, {v(b)}, {s}, &sat)")


def _unary(g, k, name):
    """assign, twice, neg, fabs: the operand converted to the node's format (twice: 2 a at f is a at f + 1), then
    name (none for assign and twice)."""
    n, fo = g.ns[k], g.fr[k]
    j = n.args[0]
    f_to = fo + 1 if n.op == "twice" else fo
    e = g.convert(j, f_to, str)[1]

    def emit(v):
        x = g.convert(j, f_to, v)[0]
        return x if name is None else f"rmc_fx_{name}({x}, &sat)"
    return [Option("cvt", COST["cvt"], {j: e} if e else {}, emit)]


def options(g, k):
    """The Options of node k (not input, const, output, sin/cos: see sincos_options), cheapest first."""
    n = g.ns[k]
    op, a, fo = n.op, n.args, g.fr[k]
    if op in ("add", "sub"):
        return _sum_options(g, k)
    if op in ("mul", "sq"):
        return _product_options(g, k)
    if op in ("lt", "le", "eq", "ne"):
        return _compare_options(g, k)
    if op in ("atan2", "acos", "asin"):
        return _kernel_options(g, k)
    if op in ("assign", "twice"):
        return _unary(g, k, None)
    if op in ("neg", "fabs"):
        return _unary(g, k, "neg" if op == "neg" else "abs")
    if op == "div":
        return _quotient_options(g, k)
    if op == "sqrt":
        return _root_options(g, k)
    if op == "wrap":
        fw = min(max(g.fr[a[0]], 24), 28)  # rmc_fx_wrap takes 24..28 fraction bits (2 pi fits, few turns)
        x_err = g.convert(a[0], fw, str)[1]
        own = wrap_turns(g.magnitude(a[0])) * lsb(fw) / 2 + (lsb(fo) / 2 if fo < fw else 0.0)
        errors = {k: own}
        _charge(errors, a[0], x_err)
        return [Option("wrap", COST["wrap"], errors,
                       lambda v: f"rmc_fx_wrap({g.convert(a[0], fw, v)[0]}, {fw}, {fo}, &sat)")]
    if op == "ceil":
        fa = g.fr[a[0]]
        if fa > 0:
            return [Option("ceil", COST["ceil"], {}, lambda v: cvt_expr(f"rmc_fx_ceil_int({v(a[0])}, {fa}u)", fo))]
        return [Option("ceil", COST["cvt"], {}, lambda v: g.convert(a[0], fo, v)[0])]
    if op in ("fmin", "fmax"):
        return _minmax_options(g, k)
    if op == "not":
        return [Option(op, COST[op], {}, lambda v: f"(int32_t)({v(a[0])} == 0)")]
    if op in ("and", "or"):
        sym = "&&" if op == "and" else "||"
        return [Option(op, COST[op], {}, lambda v: f"(int32_t)({v(a[0])} != 0 {sym} {v(a[1])} != 0)")]
    if op == "if_else_zero":
        e = g.convert(a[1], fo, str)[1]
        return [Option(op, COST[op], {a[1]: e} if e else {},
                       lambda v: f"{v(a[0])} != 0 ? {g.convert(a[1], fo, v)[0]} : 0")]
    raise ValueError(f"fixed point: op {op!r} is not supported")


def angle_argument(g, j):
    """(C expression of angle node j at <= 31 fraction bits, its format) for rmc_fx_bam."""
    f = min(g.fr[j], 31)
    return (lambda v: g.convert(j, f, v)[0]), f


def sincos_groups(g):
    """{angle node: [its sin and cos nodes]}: one kernel call per angle."""
    out = {}
    for k, n in enumerate(g.ns):
        if n.op in ("sin", "cos"):
            out.setdefault(n.args[0], []).append(k)
    return out


def sincos_options(g, nodes):
    """The Options of one angle's sin/cos call (its nodes: the angle's sin and cos nodes), cheapest first; each
    charges the kernel's error to every node it feeds. emit(v, name) gives the call's statements."""
    j = g.ns[nodes[0]].args[0]
    arg, f = angle_argument(g, j)
    bam = 2 * math.pi * BAM_ERROR_TURNS + BAM_ERROR_REL * g.magnitude(j) + g.convert(j, f, str)[1]
    out = []
    for kern in kernels.family("sincos"):
        errors = {k: kern.bound.absolute + bam + (lsb(g.fr[k]) / 2 if g.fr[k] < UNIT_FRAC else 0.0) for k in nodes}
        if out and errors[nodes[0]] >= out[-1].errors[nodes[0]]:
            continue

        def emit(v, name, kern=kern):
            call = f"{kern.name}(rmc_fx_bam({arg(v)}, {f}))"
            if kern.returns == "uint64_t":
                return [f"const uint64_t {name} = {call};"], f"rmc_fx_sin_of({name})", f"rmc_fx_cos_of({name})"
            call = call[:-1] + f", &{name}_s, &{name}_c)"
            return [f"int32_t {name}_s, {name}_c;", f"{call};"], f"{name}_s", f"{name}_c"
        out.append(Option(kern.name, kern.cost(), errors, emit))
    return out
