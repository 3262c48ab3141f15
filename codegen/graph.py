"""The CasADi SX algorithm as a list of SSA nodes: what every C generator (double, float, fixed) walks.

CasADi reuses work-vector slots; here each instruction becomes its own node and its arguments name the nodes
that produced them, so a generator can give each node its own C local (and, for fixed point, its own format).
"""
from dataclasses import dataclass
import math

import casadi as ca

OP_NAMES = {getattr(ca, n): n[3:].lower() for n in dir(ca) if n.startswith("OP_")}


@dataclass(frozen=True)
class Node:
    op: str                 # casadi op name without OP_, lower case: "add", "sin", "if_else_zero", ...
    args: tuple = ()        # indices of the nodes this one reads
    value: float = None     # for "const"
    input: tuple = None     # for "input": (input index, nonzero index)
    output: tuple = None    # for "output": (output index, nonzero index)


def nodes(f):
    """SSA node list of an SX Function, in evaluation order."""
    if not f.is_a("SXFunction"):
        raise TypeError(f"{f.name()} is not an SX Function")
    slot = {}  # work slot -> node index that last wrote it
    out = []
    for k in range(f.n_instructions()):
        op = OP_NAMES[f.instruction_id(k)]
        o, i = f.instruction_output(k), f.instruction_input(k)
        if op == "input":
            node = Node(op, input=(i[0], i[1]))
        elif op == "output":
            node = Node(op, args=(slot[i[0]],), output=(o[0], o[1]))
        elif op == "const":
            node = Node(op, value=float(f.instruction_constant(k)))
        else:
            node = Node(op, args=tuple(slot[j] for j in i if j >= 0))
        if op != "output":
            slot[o[0]] = len(out)
        out.append(node)
    return out


def readers(ns):
    """Per node: the nodes that read it, in order (a node reading it twice is listed twice)."""
    out = [[] for _ in ns]
    for k, n in enumerate(ns):
        for j in n.args:
            out[j].append(k)
    return out


def _is_const(ns, j, value):
    return ns[j].op == "const" and abs(ns[j].value - value) <= 1e-15 * abs(value)


def wrapped(ns, k):
    """x if node k is the model's wrap of x, x - 2 pi ceil((x - pi) / (2 pi)) (model/ops.py), else None."""
    n = ns[k]
    if n.op != "sub":
        return None
    x, p = n.args
    if ns[p].op != "mul":
        return None
    c2, c = ns[p].args if _is_const(ns, ns[p].args[0], 2 * math.pi) else ns[p].args[::-1]
    if not _is_const(ns, c2, 2 * math.pi) or ns[c].op != "ceil":
        return None
    m = ns[ns[c].args[0]]  # (x - pi) / (2 pi), or times its reciprocal
    if m.op == "div" and _is_const(ns, m.args[1], 2 * math.pi):
        d = m.args[0]
    elif m.op == "mul" and (_is_const(ns, m.args[0], 0.5 / math.pi) or _is_const(ns, m.args[1], 0.5 / math.pi)):
        d = m.args[1] if _is_const(ns, m.args[0], 0.5 / math.pi) else m.args[0]
    else:
        return None
    if ns[d].op != "sub":
        return None
    if ns[d].args[0] != x or not _is_const(ns, ns[d].args[1], math.pi):
        return None
    return x


def op_histogram(ns):
    """Count of each op, for cost reports."""
    h = {}
    for n in ns:
        h[n.op] = h.get(n.op, 0) + 1
    return dict(sorted(h.items()))


# numeric meaning of each op, used to check the walk against CasADi and by range analysis as a reference
SCALAR_OPS = {
    "assign": lambda a: a, "neg": lambda a: -a, "sq": lambda a: a * a, "twice": lambda a: 2 * a,
    "inv": lambda a: 1 / a, "sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "tan": math.tan,
    "asin": math.asin, "acos": math.acos, "atan": math.atan, "fabs": abs, "ceil": math.ceil, "floor": math.floor,
    "not": lambda a: float(not a), "sign": lambda a: float((a > 0) - (a < 0)), "exp": math.exp, "log": math.log,
    "add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b, "div": lambda a, b: a / b,
    "wrap": lambda a: a - 2 * math.pi * math.ceil((a - math.pi) / (2 * math.pi)),  # codegen.ranges' fused wrap
    "atan2": math.atan2, "fmin": min, "fmax": max, "lt": lambda a, b: float(a < b), "le": lambda a, b: float(a <= b),
    "eq": lambda a, b: float(a == b), "ne": lambda a, b: float(a != b), "and": lambda a, b: float(bool(a and b)),
    "or": lambda a, b: float(bool(a or b)), "if_else_zero": lambda c, a: a if c else 0.0,
    "copysign": math.copysign, "hypot": math.hypot, "pow": math.pow, "constpow": math.pow,
}


def evaluate(ns, inputs, n_outputs_shape):
    """Evaluate the node list in Python floats. inputs: list of flat sequences; returns list of lists."""
    val = [0.0] * len(ns)
    outs = [[0.0] * n for n in n_outputs_shape]
    for k, n in enumerate(ns):
        if n.op == "input":
            val[k] = float(inputs[n.input[0]][n.input[1]])
        elif n.op == "const":
            val[k] = n.value
        elif n.op == "output":
            outs[n.output[0]][n.output[1]] = val[n.args[0]]
        else:
            val[k] = float(SCALAR_OPS[n.op](*(val[j] for j in n.args)))
    return outs
