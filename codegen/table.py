"""The fixed-point step as a table, for size builds: the node statements of codegen/fixed.py, encoded as bytes and
run by a small interpreter generated beside them (the same runtime calls, in the same order, on the same values:
the same integers as the straight-line step).

The statements are read back from the generator's own C (a small grammar: calls, literals, ternaries,
comparisons), and every read is rendered again and compared with the text it came from, so nothing the C says is
lost. Each distinct call shape (a runtime function with its operands, shift parameters and an optional conversion
of its result) becomes an opcode of this law's interpreter; the interpreter's cases are written from those shapes.

An instruction is: opcode byte (low 6 bits the opcode, top 2 bits: operand 0 and 1 carry a conversion byte),
destination slot, operand bytes (each followed by its conversion byte where flagged), then the shape's parameter
bytes (signed). An operand byte below NREG names a slot of the register file (the clamped inputs first, then the
temporaries, reused once dead), at or above it a literal of the pool. A conversion byte c is rmc_fx_shl by c for
1 <= c < 64 and rmc_fx_cvt by c - CVT_ZERO for c >= 64. Selections (the ternaries) convert their chosen operand
only, as the C they come from does.
"""
from dataclasses import dataclass
import re

from . import runtime

CVT_ZERO = 96
PARAM_ZERO = 128   # a parameter byte holds the value plus this, where some parameter of the law is negative
MAX_OPCODES = 64


class Unencodable(ValueError):
    """A statement the table cannot hold (the straight-line step serves all builds then)."""


# ---------------------------------------------------------------------------------------------------------------
# reading the statements' C

_TOKEN = re.compile(r"\s*(?:(-?INT32_C\(\d+\))|(INT32_MIN)|(\(int32_t\))|(&&|\|\||!=|==|<=|>=|<|>|\?|:|,|\(|\)|&\w+)"
                    r"|(-?\d+u?)|(\w+(?:\[\d+\])?))")


def _tokens(text):
    out, pos = [], 0
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise Unencodable(f"cannot read {text[pos:]!r}")
        out.append((m.lastindex, m.group(m.lastindex)))  # (kind: the group that matched, text)
        pos = m.end()
    return out


@dataclass(frozen=True)
class E:
    """An expression: kind in lit, num, ref, addr, call, rel, logic, cast, paren, cond."""
    kind: str
    value: object = None
    args: tuple = ()

    def __str__(self):
        k, a = self.kind, self.args
        if k == "lit":
            return "INT32_MIN" if self.value == -2 ** 31 else (
                f"INT32_C({self.value})" if self.value >= 0 else f"-INT32_C({-self.value})")
        if k == "num":
            return f"{self.value[0]}{'u' if self.value[1] else ''}"
        if k in ("ref", "addr"):
            return self.value
        if k == "call":
            return f"{self.value}({', '.join(map(str, a))})"
        if k in ("rel", "logic"):
            return f"{a[0]} {self.value} {a[1]}"
        if k == "cast":
            return f"(int32_t)({a[0]})"
        if k == "paren":
            return f"({a[0]})"
        return f"{a[0]} ? {a[1]} : {a[2]}"


class _Reader:
    def __init__(self, text):
        self.t, self.i = _tokens(text), 0

    def peek(self):
        return self.t[self.i][1] if self.i < len(self.t) else None

    def take(self, want=None):
        if self.i >= len(self.t) or (want is not None and self.t[self.i][1] != want):
            raise Unencodable(f"expected {want!r} at token {self.i}")
        self.i += 1
        return self.t[self.i - 1]

    def cond(self):
        c = self.logic()
        if self.peek() != "?":
            return c
        self.take("?")
        x = self.cond()
        self.take(":")
        return E("cond", None, (c, x, self.cond()))

    def logic(self):
        e = self.rel()
        while self.peek() in ("&&", "||"):
            sym = self.take()[1]
            e = E("logic", sym, (e, self.rel()))
        return e

    def rel(self):
        e = self.primary()
        if self.peek() in ("<", "<=", ">", ">=", "==", "!="):
            sym = self.take()[1]
            e = E("rel", sym, (e, self.primary()))
        return e

    def primary(self):
        kind, tok = self.take()
        if kind == 3:
            self.take("(")
            e = self.cond()
            self.take(")")
            return E("cast", None, (e,))
        if tok == "(":
            e = self.cond()
            self.take(")")
            return E("paren", None, (e,))
        if kind == 1:
            return E("lit", int(tok.replace("INT32_C(", "").rstrip(")")))
        if kind == 2:
            return E("lit", -2 ** 31)
        if kind == 4 and tok.startswith("&"):
            return E("addr", tok)
        if kind == 5:
            return E("num", (int(tok.rstrip("u")), tok.endswith("u")))
        if kind == 6 and self.peek() == "(" and "[" not in tok:
            self.take("(")
            args = [self.cond()]
            while self.peek() == ",":
                self.take(",")
                args.append(self.cond())
            self.take(")")
            return E("call", tok, tuple(args))
        if kind == 6:
            return E("ref", tok)
        raise Unencodable(f"unexpected {tok!r}")


def read(text):
    """The expression tree of a C expression the generator wrote; it renders back to the same text."""
    r = _Reader(text)
    e = r.cond()
    if r.i != len(r.t):
        raise Unencodable(f"trailing text in {text!r}")
    if str(e) != " ".join(text.split()):
        raise Unencodable(f"read {text!r} as {str(e)!r}")
    return e


_DECL = re.compile(r"^const (int32_t|uint64_t) (\w+) = (.*);$")
_PAIR = re.compile(r"^int32_t (\w+)_s, (\w+)_c;$")
_CALL = re.compile(r"^(rmc_fx_\w+\(.*\));$")


def statements(lines):
    """[(name or None, expression tree)] of node statements (the instrumentation lines dropped)."""
    out = []
    for line in lines:
        if line.startswith("RMC_FX_NODE("):
            continue
        m = _DECL.match(line)
        if m:
            out.append((m.group(2), read(m.group(3))))
        elif _PAIR.match(line):
            continue  # the pair a pointer-form sin/cos call writes (named by its call's &name_s, &name_c)
        elif _CALL.match(line):
            out.append((None, read(_CALL.match(line).group(1))))
        else:
            raise Unencodable(f"cannot encode statement {line!r}")
    return out


# ---------------------------------------------------------------------------------------------------------------
# encoding

@dataclass
class Instr:
    shape: tuple            # the form: ("call", function, argument kinds, result converted, folded parameters),
                            # ("cmp", relation), ("logic", && or ||), ("sel", relation), ("selnz",), ("mov",),
                            # ("sincos", kernel, packed or pointers)
    dst: object             # value id written (a pair of ids for sin/cos)
    operands: list          # [(value id or ('lit', v), conversion code or 0)]
    params: list            # integers (a parameter byte each)


def _leaf(e):
    return e.kind in ("ref", "lit") or (e.kind == "num" and not e.value[1])


def _conversion(e):
    """(inner expression, conversion code) of a shl or cvt call, or (e, 0)."""
    if e.kind == "call" and e.value == "rmc_fx_shl" and e.args[1].kind == "num":
        n = e.args[1].value[0]
        if not 1 <= n < 64:
            raise Unencodable(f"shift {n}")
        return e.args[0], n
    if e.kind == "call" and e.value == "rmc_fx_cvt" and e.args[1].kind == "num" and str(e.args[2]) == "&sat":
        d = e.args[1].value[0]  # by 0 it is no identity: it saturates INT32_MIN
        return e.args[0], CVT_ZERO if d == 0 else conversion_code(d)
    return e, 0


def _strip(e):
    while e.kind == "paren":
        e = e.args[0]
    return e


class Encoder:
    def __init__(self, inputs):
        self.names = dict(inputs)   # C name of a clamped input element -> value id
        self.code = []
        self.temps = 0

    def fresh(self):
        self.temps += 1
        return ("t", self.temps)

    def value(self, e):
        """Value id of a leaf (a literal: ('lit', v))."""
        if e.kind == "lit":
            return ("lit", e.value)
        if e.kind == "num":
            return ("lit", e.value[0])
        if e.value not in self.names:
            raise Unencodable(f"unknown value {e.value}")
        return self.names[e.value]

    def operand(self, e):
        """(value id, conversion) of an operand, computing an inner expression into a temporary first."""
        inner, c = _conversion(e)
        if _leaf(inner):
            return self.value(inner), c
        t = self.fresh()
        self.emit(t, inner)
        return t, c

    def emit(self, dst, e):
        e = _strip(e)
        inner, c = _conversion(e)
        if _leaf(inner):
            self.code.append(Instr(("mov",), dst, [self.operand(e)], []))
        elif c and inner.kind == "call":
            self.call(dst, inner, c)
        elif e.kind == "call":
            self.call(dst, e, 0)
        elif e.kind == "cast":
            self.compare(dst, _strip(e.args[0]))
        elif e.kind == "cond":
            self.select(dst, e)
        else:
            raise Unencodable(f"cannot encode {e}")

    def call(self, dst, e, result_conversion):
        if e.value not in runtime.int32_functions():
            raise Unencodable(f"{e.value} does not return int32_t")
        kinds, operands, params = "", [], []
        for a in e.args:
            if a.kind == "addr" and a.value == "&sat":
                kinds += "s"
            elif a.kind == "num":
                kinds += "u" if a.value[1] else "p"  # an unsigned parameter, or an int one
                params.append(a.value[0])
            else:
                kinds += "o"
                operands.append(self.operand(a))
        if len(operands) > 2:
            raise Unencodable(f"{e.value}: more than two operands")
        if result_conversion:
            params.append(result_conversion)
        self.code.append(Instr(("call", e.value, kinds, bool(result_conversion), None), dst, operands, params))

    def compare(self, dst, e):
        if e.kind == "rel":
            self.code.append(Instr(("cmp", e.value), dst, [self.operand(x) for x in e.args], []))
        elif e.kind == "logic" and all(_strip(x).kind == "rel" and _strip(x).value == "!=" and
                                       str(_strip(x).args[1]) == "0" for x in e.args):
            self.code.append(Instr(("logic", e.value), dst, [self.operand(_strip(x).args[0]) for x in e.args], []))
        elif e.kind == "num":
            self.code.append(Instr(("mov",), dst, [(("lit", e.value[0]), 0)], []))
        else:
            raise Unencodable(f"cannot encode comparison {e}")

    def select(self, dst, e):
        c, x, y = _strip(e.args[0]), e.args[1], e.args[2]
        if c.kind == "num":
            self.emit(dst, x if c.value[0] else y)
            return
        if c.kind == "rel" and all(_leaf(a) for a in c.args):
            a, b = (self.value(a) for a in c.args)
            sym = c.value
        else:
            t = self.fresh()
            self.compare(t, c)
            a, b, sym = t, ("lit", 0), "!="
        if sym == "!=" and b == ("lit", 0) and str(y) == "0":  # a flag's selection: x or zero
            self.code.append(Instr(("selnz",), dst, [self.operand(x), (a, 0)], []))
            return
        self.code.append(Instr(("sel", sym), dst, [self.operand(x), self.operand(y), (a, 0), (b, 0)], []))

    def sincos(self, name, e):
        """A sin/cos call (packed in a uint64_t, or through two pointers): two values, name_s/sin and name_c/cos."""
        pair = (("sc", name, "s"), ("sc", name, "c"))
        bam = e.args[0]
        if bam.kind != "call" or bam.value != "rmc_fx_bam" or bam.args[1].kind != "num":
            raise Unencodable(f"sin/cos of {bam}")
        form = "packed" if name is not None else "pointers"
        if form == "pointers":
            name = e.args[1].value[1:-2]
            pair = (("sc", name, "s"), ("sc", name, "c"))
            self.names[f"{name}_s"], self.names[f"{name}_c"] = pair
        self.code.append(Instr(("sincos", e.value, form), pair, [self.operand(bam.args[0])], [bam.args[1].value[0]]))
        return pair


def encode(stmts, inputs):
    """Instructions of statements [(name, tree)]; inputs: {C name of an input element: value id}."""
    enc = Encoder(inputs)
    for name, e in stmts:
        if e.kind == "call" and e.value.startswith("rmc_fx_sincos"):
            enc.sincos(name, e)
            continue
        inner, c = _conversion(e)  # (e, 0) where e is no conversion
        if inner.kind == "call" and inner.value in ("rmc_fx_sin_of", "rmc_fx_cos_of"):
            which = "s" if inner.value == "rmc_fx_sin_of" else "c"
            src = ("sc", inner.args[0].value, which)
            if c == 0:
                enc.names[name] = src  # the kernel's own value: no instruction
                continue
            enc.names[name] = ("v", name)
            enc.code.append(Instr(("mov",), ("v", name), [(src, c)], []))
            continue
        inner = _strip(e)
        if _leaf(inner) and inner.kind == "ref":
            enc.names[name] = enc.value(inner)  # an input element, or another node's value
            continue
        enc.names[name] = ("v", name)
        enc.emit(("v", name), e)
    return enc.code, enc.names


# ---------------------------------------------------------------------------------------------------------------
# slots, bytes

ACC = 255            # the operand byte naming the previous instruction's result
COMMUTATIVE = {"rmc_fx_add32", "rmc_fx_add32s", "rmc_fx_mul3", "rmc_fx_mul_fit", "rmc_fx_mul"}


def _ids(dst):
    return dst if isinstance(dst, tuple) and len(dst) == 2 and isinstance(dst[0], tuple) else (dst,)


def _commutative(shape):
    return shape[0] == "call" and shape[1] in COMMUTATIVE and shape[2].startswith("oo")


def schedule(code):
    """The instructions in an order that puts each one right after the producer of one of its operands where it
    can (depth first, the larger operand subtree first, a value read once and as operand 0 last): the result
    then comes through the accumulator. Any order of the dependencies computes the same integers: the
    instructions are pure but for the saturation count, a sum."""
    producer = {}
    for k, ins in enumerate(code):
        for v in _ids(ins.dst):
            producer[v] = k
    readers = {}
    for k, ins in enumerate(code):
        for v, _ in ins.operands:
            readers[v] = readers.get(v, 0) + 1
    deps = [list(dict.fromkeys(producer[v] for v, _ in ins.operands if v in producer)) for ins in code]
    size = []
    for k in range(len(code)):
        size.append(1 + sum(size[d] for d in deps[k]))
    done, order = set(), []

    def last_preference(k, d):
        v = _ids(code[d].dst)
        single = len(v) == 1 and readers.get(v[0], 0) == 1
        first = code[k].operands[0][0] in v
        return (single, first or _commutative(code[k].shape), -size[d])

    def visit(k):
        stack = [(k, False)]
        while stack:
            j, expanded = stack.pop()
            if j in done:
                continue
            if expanded:
                done.add(j)
                order.append(j)
                continue
            kids = sorted((d for d in deps[j] if d not in done), key=lambda d: last_preference(j, d))
            stack.append((j, True))
            stack += [(d, False) for d in reversed(kids)]
    read = {d for ds in deps for d in ds}
    for k in [k for k in range(len(code)) if k not in read] + list(range(len(code))):
        visit(k)
    return [code[k] for k in order]


def chain(code, live_out):
    """Per instruction: (operands with the previous result's reads as ACC, whether operand 0 is implicit, whether
    the result is stored). A result read only by the next instruction lives in the accumulator alone."""
    readers = {}
    for k, ins in enumerate(code):
        for v, _ in ins.operands:
            readers.setdefault(v, set()).add(k)
    out = []
    for k, ins in enumerate(code):
        prev = _ids(code[k - 1].dst) if k else ()
        chained = len(prev) == 1 and prev[0] in {v for v, _ in ins.operands}
        ops = list(ins.operands)
        if chained and ops[0][0] != prev[0] and _commutative(ins.shape) and ops[1][0] == prev[0]:
            ops[0], ops[1] = ops[1], ops[0]
        ops = [(ACC if chained and v == prev[0] else v, c) for v, c in ops]
        ids = _ids(ins.dst)
        store = len(ids) > 1 or ids[0] in live_out or bool(readers.get(ids[0], set()) - {k + 1})
        out.append((ops, chained and ops[0][0] == ACC, store))
    return out


def allocate(code, chained, fixed, live_out):
    """{value id: slot}: fixed ids (the inputs) keep theirs; each stored result takes the lowest free slot (a
    pair: two adjacent) at its instruction, freed after its last read from the register file (live_out: read
    after the table)."""
    last = {}
    for k, (ops, _, _) in enumerate(chained):
        for v, _ in ops:
            last[v] = k
    last.update({v: len(code) for v in live_out})
    slot = dict(fixed)
    free, top = [], max(fixed.values(), default=-1) + 1
    for k, ins in enumerate(code):
        ops, _, store = chained[k]
        free += sorted({slot[v] for v, _ in ops if last.get(v) == k and v in slot and v not in fixed})
        free.sort()
        if not store:
            continue
        ids = _ids(ins.dst)
        if len(ids) == 1:
            s = free.pop(0) if free else top
            top = max(top, s + 1)
            slot[ids[0]] = s
        else:
            pair = next((s for s in free if s + 1 in free), None)
            if pair is None:
                pair, top = top, top + 2
            else:
                free.remove(pair)
                free.remove(pair + 1)
            slot[ids[0]], slot[ids[1]] = pair, pair + 1
        for v in ids:  # written, and never read from the register file
            if v not in last:
                free.append(slot[v])
    return slot, top


@dataclass
class Table:
    opcodes: list       # opcode -> (shape, conversion mask)
    pool: list          # literal values
    nreg: int
    code: bytes
    count: int          # instructions
    slot: dict          # value id -> slot
    param_zero: int     # a parameter byte holds the value plus this
    forms: list = None  # each instruction's shape, in order
    names: dict = None  # C name -> value id

    def calls(self):
        """{runtime function: the instructions calling it}."""
        out = {}
        for shape in self.forms:
            if shape[0] == "call":
                out[shape[1]] = out.get(shape[1], 0) + 1
        return out

    def operand(self, item):
        """The operand byte of a C name's value, or of an integer (a literal of the pool)."""
        if isinstance(item, int):
            return self.nreg + self.pool.index(item)
        return self.slot[self.names[item]] if item in self.names else self.slot[("in", item)]


def conversion_code(d):
    """The conversion byte of rmc_fx_cvt by d, for d != 0; 0 for none (the generator writes no rmc_fx_cvt by 0)."""
    if d == 0:
        return 0
    if not 64 <= CVT_ZERO + d <= 127:
        raise Unencodable(f"format change {d}")
    return CVT_ZERO + d


def _byte(x, zero):
    if not 0 <= x + zero <= 255:
        raise Unencodable(f"parameter {x} is out of a byte's range")
    return x + zero


def _mask(ins, ops):
    return tuple(bool(c) for _, c in ops)


def fold(code):
    """A call's parameters that FOLD_MIN or more instructions share made part of a form of its own (the
    interpreter's case holds them as constants; the instructions carry none)."""
    counts = {}
    for ins in code:
        if ins.shape[0] == "call" and ins.params:
            key = (ins.shape, tuple(ins.params))
            counts[key] = counts.get(key, 0) + 1
    folded = {key for key, n in counts.items() if n >= FOLD_MIN}
    out = []
    for ins in code:
        if (ins.shape, tuple(ins.params)) in folded:
            ins = Instr(ins.shape[:4] + (tuple(ins.params),), ins.dst, ins.operands, [])
        out.append(ins)
    return out


def assemble(code, fixed, live_out):
    literals = {v for v in live_out if isinstance(v, tuple) and v[0] == "lit"}
    live_out = [v for v in live_out if v not in literals]
    code = fold(code)
    chained = chain(code, set(live_out))
    slot, nreg = allocate(code, chained, fixed, live_out)
    opcodes = sorted({(ins.shape, _mask(ins, ops)) for ins, (ops, _, _) in zip(code, chained)}, key=repr)
    if len(opcodes) > MAX_OPCODES:
        raise Unencodable(f"{len(opcodes)} instruction forms")
    pool = sorted({v[1] for ops, _, _ in chained for v, _ in ops if isinstance(v, tuple) and v[0] == "lit"} |
                  {v[1] for v in literals})
    if nreg + len(pool) > ACC:
        raise Unencodable(f"{nreg} slots and {len(pool)} literals")
    index = {o: i for i, o in enumerate(opcodes)}
    zero = PARAM_ZERO if any(p < 0 for ins in code for p in ins.params) else 0
    out = bytearray()
    for ins, (ops, implicit, store) in zip(code, chained):
        out.append(index[(ins.shape, _mask(ins, ops))] | implicit << 6 | store << 7)
        if store:
            out.append(slot[_ids(ins.dst)[0]])
        for i, (v, c) in enumerate(ops):
            if not (i == 0 and implicit):
                out.append(ACC if v == ACC else nreg + pool.index(v[1]) if v[0] == "lit" else slot[v])
            if c:
                out.append(c)
        out += bytes(_byte(p, zero) for p in ins.params)
    return Table(opcodes, pool, nreg, bytes(out), len(code), slot, zero, [ins.shape for ins in code])


# ---------------------------------------------------------------------------------------------------------------
# the interpreter's C

LAZY = ("sel", "selnz")   # the forms whose conversions apply to the chosen operand only
FOLD_MIN = 12             # a call's most common parameters, in at least this many instructions, get a form


def _case(shape):
    """The C of one form: acc from a[] (converted operands; a selection's chosen ones raw, with their codes
    c[]); ins is the instruction, pc at its parameters."""
    form = shape[0]
    if form == "mov":
        return ["acc = a[0];"]
    if form == "cmp":
        return [f"acc = (int32_t)(a[0] {shape[1]} a[1]);"]
    if form == "logic":
        return [f"acc = (int32_t)(a[0] != 0 {shape[1]} a[1] != 0);"]
    if form == "sel":
        return [f"acc = a[2] {shape[1]} a[3] ? table_conv(a[0], c[0], &sat) : table_conv(a[1], c[1], &sat);"]
    if form == "selnz":
        return ["acc = a[1] != 0 ? table_conv(a[0], c[0], &sat) : 0;"]
    if form == "sincos":
        bam = "rmc_fx_bam(a[0], table_param(pc[0]))"
        if shape[2] == "packed":
            return ["{", f"    const uint64_t sc = {shape[1]}({bam});", "    acc = rmc_fx_sin_of(sc);",
                    "    r[ins[1] + 1u] = rmc_fx_cos_of(sc);", "}"]
        return [f"{shape[1]}({bam}, &acc, &r[ins[1] + 1u]);"]
    _, name, kinds, res, fixed = shape

    def param(p, unsigned=False):
        if fixed is not None:
            return f"{fixed[p]}{'u' if unsigned else ''}"
        return f"(unsigned)table_param(pc[{p}])" if unsigned else f"table_param(pc[{p}])"
    args, o, p = [], 0, 0
    for kind in kinds:
        if kind == "o":
            args.append(f"a[{o}]")
            o += 1
        elif kind in "pu":
            args.append(param(p, kind == "u"))
            p += 1
        else:
            args.append("&sat")
    body = [f"acc = {name}({', '.join(args)});"]
    if res:
        body.append(f"acc = table_conv(acc, {param(p, True)}, &sat);")
    return body


def _nparams(shape):
    if shape[0] == "sincos":
        return 1
    if shape[0] == "call" and shape[4] is None:
        return sum(kind in "pu" for kind in shape[2]) + (1 if shape[3] else 0)
    return 0


def _arity(shape):
    if shape[0] == "call":
        return shape[2].count("o")
    return {"mov": 1, "sincos": 1, "sel": 4}.get(shape[0], 2)


def _info(opcode):
    """The opcode's decoding byte: operand count (bits 0-2), conversion flags of operands 0 and 1 (bits 3-4; a
    selection's chosen operands come first), lazy (bit 5), parameter bytes (bits 6-7)."""
    shape, mask = opcode
    lazy = shape[0] in LAZY
    assert not any(mask[2:]), "only operands 0 and 1 are converted"
    bits = sum(1 << (3 + i) for i, m in enumerate(mask) if m)
    assert _nparams(shape) < 4
    return _arity(shape) | bits | lazy << 5 | _nparams(shape) << 6


def hex_rows(data, per_row=16):
    return ["    " + ", ".join(f"0x{b:02x}" for b in data[i:i + per_row]) + "," for i in range(0, len(data), per_row)]


def _tables(t):
    lines = [f"/* the {t.count} node instructions of the step as bytes (size builds; codegen/table.py): form, "
             "implicit-operand and store bits; destination if stored; operands, each with its conversion where "
             "flagged; parameters */",
             f"static const uint8_t NODE_CODE[{len(t.code)}] = {{"] + hex_rows(t.code) + ["};"]
    lines += [f"static const uint8_t NODE_FORM[{len(t.opcodes)}] = {{"] + hex_rows([_info(o) for o in t.opcodes]) + [
        "};"]
    lines += [f"static const int32_t NODE_POOL[{max(len(t.pool), 1)}] = {{"] + [
        "    " + ", ".join(_literal(v) for v in t.pool[i:i + 6]) + "," for i in range(0, len(t.pool), 6)] + ["};"]
    return lines


def _helpers(t):
    param = "(int)b" if t.param_zero == 0 else f"(int)b - {t.param_zero}"
    return ["", f"static int table_param(uint8_t b) {{ return {param}; }}", "",
            "/* operand byte b: a slot of the register file, or a literal of the pool */",
            "RMC_FX_SHARED int32_t table_value(const int32_t *r, unsigned b)",
            f"{{ return b < {t.nreg}u ? r[b] : NODE_POOL[b - {t.nreg}u]; }}", "",
            f"/* conversion code c: none (0), rmc_fx_shl by c (c < 64), rmc_fx_cvt by c - {CVT_ZERO} */",
            "RMC_FX_SHARED int32_t table_conv(int32_t x, unsigned c, uint32_t *sat)", "{",
            "    if (c == 0u) return x;",
            f"    return c < 64u ? rmc_fx_shl(x, c) : rmc_fx_cvt(x, (int)c - {CVT_ZERO}, sat);", "}", ""]


def _decoder(t):
    return ["static uint32_t run_nodes(int32_t *r)", "{",
            "    const uint8_t *pc = NODE_CODE;", "    uint32_t sat = 0u;", "    int32_t acc = 0;",
            "    while (pc < NODE_CODE + sizeof NODE_CODE) {",
            "        const uint8_t *const ins = pc;",
            "        const unsigned form = NODE_FORM[ins[0] & 63u];",
            "        int32_t a[4];", "        unsigned c[2] = {0u, 0u}, i;",
            "        pc += 1u + (ins[0] >> 7);", "        for (i = 0u; i < (form & 7u); ++i) {",
            f"            const unsigned b = i == 0u && (ins[0] & 64u) ? {ACC}u : *pc++;",
            f"            a[i] = b == {ACC}u ? acc : table_value(r, b);",
            "            if (i < 2u && (form >> (3u + i) & 1u)) {", "                c[i] = *pc++;",
            "                if (!(form & 32u)) a[i] = table_conv(a[i], c[i], &sat);", "            }", "        }",
            "        switch (ins[0] & 63u) {"]


def interpreter(t):
    """The static function running table t on the register file r; returns its saturation count."""
    lines = _tables(t) + _helpers(t) + _decoder(t)
    for op, (shape, mask) in enumerate(t.opcodes):
        lines.append(f"        case {op}u:  /* {_describe(shape)}{' (converted operands)' if any(mask) else ''} */")
        lines += ["            " + s for s in _case(shape)] + ["            break;"]
    lines += ["        default:", "            break;", "        }",
              "        pc += form >> 6;", "        if (ins[0] >> 7) r[ins[1]] = acc;", "    }",
              "    return sat;", "}", ""]
    return lines


def _literal(v):
    return str(E("lit", v))


def _describe(shape):
    if shape[0] == "call":
        return shape[1] + (" then converted" if shape[3] else "") + (
            f" at {', '.join(map(str, shape[4]))}" if shape[4] else "")
    return " ".join(str(s) for s in shape)


def build(lines, inputs, live_out):
    """The Table of node statements (C lines of codegen/fixed.py); Unencodable, naming what, where one cannot hold
    them. inputs: {C name of an input element: slot}; live_out: what is read after the table (the C names of
    values, integers of literals)."""
    code, names = encode(statements(lines), {name: ("in", name) for name in inputs})
    fixed = {("in", name): s for name, s in inputs.items()}
    t = assemble(schedule(code), fixed, [("lit", n) if isinstance(n, int) else names.get(n, ("in", n)) for n in live_out])
    t.names = names
    return t


