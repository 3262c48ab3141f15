"""Range analysis of the resolved step for fixed point: every node's interval, hence its binary point.

1. `fixed_nodes(f)` rewrites the SSA graph (codegen.graph) for integer arithmetic without changing its values:
   a division by a constant becomes a product with the reciprocal, a denominator shared by several
   divisions is inverted once (one division instead of several; the M0+ has no divider), and each angle wrap
   of the model, a - 2 pi ceil((a - pi) / 2 pi), becomes one "wrap" node (rmc_fx_wrap: whole turns of a
   rounded 2 pi taken off by comparison; no products).
2. `intervals(ns)` is interval arithmetic over the declared domain (codegen.domain), tightened by facts that
   hold for every input: function ranges (sin/cos in [-1, 1], atan2 in [-pi, pi], acos in [0, pi]), clamps,
   and le(a, b) + le(b, a) in [1, 2] (CasADi's derivative of fmin/fmax divides by it).
3. `sampled_bounds(ns)` evaluates the graph in numpy over many in-domain inputs inside the task margins
   (codegen/domain.py): the IK's derivative terms are unbounded at singularities and interval
   arithmetic's dependency problem inflates some others, so a node whose interval bound is infinite or more than
   2^CAP_BITS times its sampled bound takes the sampled bound with GUARD_SAMPLED extra bits ("unproven": it can
   still overflow outside the sampled set; then it saturates and the step reports RMC_STATUS_SATURATED).
   For resolved_fd the history enters the samples too (`consistent_history`, `history_mask`: the history margins
   of codegen/domain.py), and the intervals after a sampled node start from its saturation range (see `analyse`).
4. `formats(ns, ...)` gives each node its fraction bits f (value = int32 / 2^f): the largest f with
   bound * 2^guard < 2^31, capped where more bits cannot carry information (a sum has no more fraction bits than
   its finest operand, a product no more than its operands together).
"""
import dataclasses
from dataclasses import dataclass
import math

import numpy as np

from rmc.model import resolve as los
from rmc.model.contract import target_height
from rmc.model.ops import wrap_np

from . import domain as D
from .graph import Node, readers, wrapped

CAP_BITS = 8          # interval bound used if within 2^8 of the sampled bound
GUARD_PROVEN = 1      # one bit above an interval bound: rounding at the interval's edge
GUARD_SAMPLED = 3     # eight times the largest sampled magnitude
INTEGER_OPS = {"mul", "add", "sub", "neg", "twice", "assign", "if_else_zero"}
F_MAX, F_MIN = 62, -31
NOISE_MARGIN = 16     # sampled bounds are at least 16x the node's first-order rounding-noise estimate
RECIP_SPAN_BITS = 8   # share a reciprocal only for denominators within a factor 2^8
BOOL_OPS = {"lt", "le", "eq", "ne", "not", "and", "or"}


# ---------------------------------------------------------------- graph rewrite
def fixed_nodes(f, dom):
    """The SSA nodes of f (the Function of dom's law) rewritten for fixed point (same values): see the module
    docstring."""
    from . import graph
    src = graph.nodes(f)
    den_uses = {}
    iv = intervals(src, dom)
    for n in src:
        b = n.args[1] if n.op == "div" else None
        if b is not None and src[b].op != "const" and _narrow(iv[b]):
            den_uses[b] = den_uses.get(b, 0) + 1
    out, new, recip = [], {}, {}

    def emit(node):
        out.append(node)
        return len(out) - 1

    for k, n in enumerate(src):
        x = wrapped(src, k)
        if x is not None:  # one runtime call instead of two products, a ceil and two sums
            new[k] = emit(Node("wrap", args=(new[x],)))  # the chain's nodes die unless used elsewhere
            continue
        if n.op == "div":
            a, b = new[n.args[0]], n.args[1]
            if src[b].op == "const":
                c = emit(Node("const", value=1.0 / src[b].value))
                new[k] = emit(Node("mul", args=(a, c)))
                continue
            if den_uses.get(b, 0) > 1:
                if b not in recip:
                    one = emit(Node("const", value=1.0))
                    recip[b] = emit(Node("div", args=(one, new[b])))
                new[k] = emit(Node("mul", args=(a, recip[b])))
                continue
        new[k] = emit(Node(n.op, args=tuple(new[j] for j in n.args), value=n.value, input=n.input,
                           output=n.output))
    return _live(out)


def _narrow(b):
    """A denominator worth inverting once: its interval excludes 0 and spans at most RECIP_SPAN_BITS octaves, so the
    reciprocal's format keeps its relative precision (1/b over a wide range would lose the bits a division keeps)."""
    lo, hi = min(abs(b[0]), abs(b[1])), max(abs(b[0]), abs(b[1]))
    return (b[0] > 0 or b[1] < 0) and math.isfinite(hi) and hi <= lo * 2 ** RECIP_SPAN_BITS


def _live(ns):
    """Drop nodes no output depends on (inputs are kept: they name the interface), renumbering the rest."""
    live = [n.op in ("output", "input") for n in ns]
    for k in range(len(ns) - 1, -1, -1):
        if live[k]:
            for j in ns[k].args:
                live[j] = True
    index, out = {}, []
    for k, n in enumerate(ns):
        if live[k]:
            index[k] = len(out)
            out.append(Node(n.op, args=tuple(index[j] for j in n.args), value=n.value, input=n.input,
                            output=n.output))
    return out


# ---------------------------------------------------------------- interval arithmetic
def _mul(a, b):
    def p(x, y):
        return 0.0 if x == 0 or y == 0 else x * y
    v = [p(a[0], b[0]), p(a[0], b[1]), p(a[1], b[0]), p(a[1], b[1])]
    return (min(v), max(v))


def _trig(lo, hi, fn, phase):
    """Range of sin (phase 0) or cos (phase pi/2, cos x = sin(x + pi/2)) over [lo, hi]."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo >= 2 * math.pi:
        return (-1.0, 1.0)
    vals = [fn(lo), fn(hi)]
    k = math.ceil((lo + phase - math.pi / 2) / math.pi)
    while k * math.pi + math.pi / 2 - phase <= hi:
        vals.append(1.0 if k % 2 == 0 else -1.0)
        k += 1
    return (min(vals), max(vals))


INF = (-math.inf, math.inf)


def input_interval(n, dom):
    return dom.intervals[n.input[0]][n.input[1]]


def intervals(ns, dom):
    iv = []
    for n in ns:
        iv.append(node_interval(n, ns, iv, dom))
    return iv


def node_interval(n, ns, iv, dom):
    """Interval of node n from those of its arguments (iv: the intervals of the nodes before it)."""
    a = iv[n.args[0]] if n.args else None
    b = iv[n.args[1]] if len(n.args) > 1 else None
    op = n.op
    if op == "input":
        r = input_interval(n, dom)
    elif op == "const":
        r = (n.value, n.value)
    elif op in ("output", "assign"):
        r = a
    elif op == "add":
        x, y = ns[n.args[0]], ns[n.args[1]]
        if x.op == y.op == "le" and x.args == y.args[::-1]:
            r = (1.0, 2.0)  # a <= b or b <= a: a total order
        elif _complementary(ns, x, y):
            u, v = iv[x.args[1]], iv[y.args[1]]
            r = (min(u[0], v[0]), max(u[1], v[1]))  # if_else(c, u, v): one of the two
        else:
            r = (a[0] + b[0], a[1] + b[1])
    elif op == "sub":
        r = (a[0] - b[1], a[1] - b[0])
    elif op == "neg":
        r = (-a[1], -a[0])
    elif op == "twice":
        r = (2 * a[0], 2 * a[1])
    elif op == "mul":
        r = _mul(a, b) if n.args[0] != n.args[1] else _sq(a)
    elif op == "sq":
        r = _sq(a)
    elif op == "div":
        if b[0] <= 0 <= b[1]:
            r = (0.0, 0.0) if a == (0.0, 0.0) else INF
        else:
            r = _mul(a, (1 / b[1], 1 / b[0]))
    elif op == "sqrt":
        r = (math.sqrt(max(a[0], 0.0)), math.sqrt(max(a[1], 0.0)))
    elif op == "sin":
        r = _trig(a[0], a[1], math.sin, 0.0)
    elif op == "cos":
        r = _trig(a[0], a[1], math.cos, math.pi / 2)
    elif op == "atan2":
        y, x = a, b
        if x[0] > 0 and all(map(math.isfinite, y + x)):
            c = [math.atan2(yy, xx) for yy in y for xx in x]
            r = (min(c), max(c))
        else:
            r = (-math.pi, math.pi)
    elif op == "acos":
        lo, hi = max(min(a[0], 1.0), -1.0), max(min(a[1], 1.0), -1.0)
        r = (math.acos(hi), math.acos(lo))
    elif op == "asin":
        lo, hi = max(min(a[0], 1.0), -1.0), max(min(a[1], 1.0), -1.0)
        r = (math.asin(lo), math.asin(hi))
    elif op == "fabs":
        r = (0.0 if a[0] <= 0 <= a[1] else min(abs(a[0]), abs(a[1])), max(abs(a[0]), abs(a[1])))
    elif op == "fmin":
        r = (min(a[0], b[0]), min(a[1], b[1]))
    elif op == "fmax":
        r = (max(a[0], b[0]), max(a[1], b[1]))
    elif op == "wrap":
        r = (-math.pi, math.pi)  # (-pi, pi], the whole turns taken off
    elif op == "ceil":
        r = (math.ceil(a[0]) if math.isfinite(a[0]) else a[0], math.ceil(a[1]) if math.isfinite(a[1]) else a[1])
    elif op in ("lt", "le"):
        if (a[1] < b[0]) if op == "lt" else (a[1] <= b[0]):
            r = (1.0, 1.0)
        elif (a[0] >= b[1]) if op == "lt" else (a[0] > b[1]):
            r = (0.0, 0.0)
        else:
            r = (0.0, 1.0)
    elif op in ("eq", "ne", "and", "or"):
        r = (0.0, 1.0)
    elif op == "not":
        r = (1.0 - a[1], 1.0 - a[0]) if a[0] >= 0 and a[1] <= 1 else (0.0, 1.0)
    elif op == "if_else_zero":
        c, x = a, b
        if c[0] > 0 or c[1] < 0:
            r = x
        elif c == (0.0, 0.0):
            r = (0.0, 0.0)
        else:
            r = (min(x[0], 0.0), max(x[1], 0.0))
    else:
        raise ValueError(f"fixed point: op {op!r} is not supported")
    return (float(r[0]), float(r[1]))


def _complementary(ns, x, y):
    """x, y are if_else_zero(c, .) and if_else_zero(not c, .) (either way round): exactly one is not zero."""
    if not x.op == y.op == "if_else_zero":
        return False
    cx, cy = x.args[0], y.args[0]
    return (ns[cy].op == "not" and ns[cy].args[0] == cx) or (ns[cx].op == "not" and ns[cx].args[0] == cy)


def _sq(a):
    lo = 0.0 if a[0] <= 0 <= a[1] else min(a[0] * a[0], a[1] * a[1])
    return (lo, max(a[0] * a[0], a[1] * a[1]))


# ---------------------------------------------------------------- sampling
NP_OPS = {
    "assign": lambda a: a, "neg": np.negative, "sq": np.square, "twice": lambda a: 2 * a, "sqrt": np.sqrt,
    "sin": np.sin, "cos": np.cos, "asin": np.arcsin, "acos": np.arccos, "fabs": np.abs, "ceil": np.ceil, "wrap": wrap_np,
    "not": lambda a: (a == 0).astype(float), "add": np.add, "sub": np.subtract, "mul": np.multiply,
    "div": np.divide, "atan2": np.arctan2, "fmin": np.fmin, "fmax": np.fmax,
    "lt": lambda a, b: (a < b).astype(float), "le": lambda a, b: (a <= b).astype(float),
    "eq": lambda a, b: (a == b).astype(float), "ne": lambda a, b: (a != b).astype(float),
    "and": lambda a, b: ((a != 0) & (b != 0)).astype(float), "or": lambda a, b: ((a != 0) | (b != 0)).astype(float),
    "if_else_zero": lambda c, a: np.where(c != 0, a, 0.0),
}


def evaluate_np(ns, inputs):
    """All node values for a batch: inputs is a list (one per Function input) of (n, size) arrays."""
    m = len(inputs[0])
    val = [None] * len(ns)
    with np.errstate(all="ignore"):
        for k, n in enumerate(ns):
            if n.op == "input":
                val[k] = np.asarray(inputs[n.input[0]][:, n.input[1]], dtype=float)
            elif n.op == "const":
                val[k] = np.full(m, n.value)
            elif n.op == "output":
                val[k] = val[n.args[0]]
            else:
                val[k] = NP_OPS[n.op](*(val[j] for j in n.args))
    return val


def task_heights(robot):
    """Target heights of the sampled tool-down task poses: from a quarter of the arm's reach below the mount to
    half of it above (within the declared target heights)."""
    lo, hi = target_height(robot)
    return max(lo, robot.mount_z - 0.25 * robot.reach), min(hi, robot.mount_z + 0.5 * robot.reach)


def sample_inputs(m, rng, dom):
    """m in-domain inputs: uniform in the box, tool-down task poses, near-zero planar speed, box corners; the
    history of resolved_fd uniform in its box too (ff_count 0, 1 or 2; see consistent_history).
    rng: anything with uniform(low, high, size) (numpy RandomState or Generator)."""
    out = []
    kind = np.floor(rng.uniform(0, 4, m)).astype(int)  # 0 box, 1 task, 2 slow, 3 corners
    heights = task_heights(dom.robot)
    for name, iv in zip(dom.names, dom.intervals):
        lo = np.array([b[0] for b in iv])
        hi = np.array([b[1] for b in iv])
        x = rng.uniform(lo, hi, (m, len(lo)))
        corner = np.where(rng.uniform(0, 1, (m, len(lo))) < 0.5, lo, hi)
        x = np.where((kind == 3)[:, None], corner, x)
        if name == "branch":
            x = np.where(x >= 0, 1.0, -1.0)
        if name == "ff_count":
            x = np.rint(x)
        if name == "rho_d":
            task = kind == 1
            x[task, 2] = rng.uniform(*heights, task.sum())
            x[task, 3] = np.pi + rng.uniform(-0.5, 0.5, task.sum())
            x[task, 4] = rng.uniform(-0.5, 0.5, task.sum())
        if name == "rho_dot_d":
            slow = kind == 2
            ang = rng.uniform(-np.pi, np.pi, slow.sum())
            sp = rng.uniform(0, 2e-3, slow.sum()) * (rng.uniform(0, 1, slow.sum()) < 0.9)
            x[slow, 0], x[slow, 1] = sp * np.cos(ang), sp * np.sin(ang)
        out.append(x)
    _slow_turns(out, dom, kind == 2, rng)
    return out


def _slow_turns(inputs, dom, slow, rng):
    """Half the slow samples get a planar acceleration scaled to a heading rate inside the task margin (uniform
    up to HEADING_RATE_MAX): moving just above the hold speed is a task input too, and random accelerations would
    put nearly every slow sample outside the margin."""
    if "rho_ddot_d" not in dom.names:
        return
    rd, rdd = inputs[dom.names.index("rho_dot_d")], inputs[dom.names.index("rho_ddot_d")]
    sp2 = rd[:, 0] ** 2 + rd[:, 1] ** 2
    with np.errstate(all="ignore"):
        rate = np.abs(rd[:, 0] * rdd[:, 1] - rd[:, 1] * rdd[:, 0]) / sp2
    pick = slow & (rng.uniform(0, 1, len(slow)) < 0.5) & (rate > 0) & np.isfinite(rate)
    scale = np.where(pick, rng.uniform(0, 1, len(slow)) * D.HEADING_RATE_MAX / np.where(pick, rate, 1.0), 1.0)
    rdd[:, :2] *= np.minimum(scale, 1.0)[:, None]


def task_samples(ns, dom, n, seed, chunk):
    """(inputs, node values) at n in-domain task samples: sample_inputs with consistent histories, drawn chunk at
    a time from RandomState(seed) and kept where task_mask holds; each a list of arrays."""
    rng = np.random.RandomState(seed)
    inputs, values, count = [], [], 0
    while count < n:
        x = consistent_history(ns, sample_inputs(chunk, rng, dom), rng, dom)
        val = evaluate_np(ns, tracking(ns, x, evaluate_np(ns, x), rng, dom))
        mask = task_mask(ns, val, x, dom)
        mask &= np.cumsum(mask) <= n - count
        if mask.any():
            inputs.append([v[mask] for v in x])
            values.append([v[mask] for v in val])
            count += int(mask.sum())
    return ([np.concatenate([b[i] for b in inputs]) for i in range(len(dom.names))],
            [np.concatenate([b[k] for b in values]) for k in range(len(ns))])


TRACK_POS, TRACK_ANGLE = 0.05, 0.05  # m, rad: the tracking error of a tracking sample's measured configuration


def tracking(ns, inputs, val, rng, dom):
    """In about half the samples the measured configuration eta is eta_d plus a tracking error uniform within
    TRACK_POS (base) and TRACK_ANGLE (heading, joints), inside eta's box: a running task, where the command is
    mostly below the actuator limits (with eta anywhere in its box it nearly always saturates them). eta_d does not
    depend on eta, so val (the values at inputs) gives it. In place; returns inputs."""
    eta_d = dom.output_index(("out", "eta_d"))
    outs = {n.output: val[k] for k, n in enumerate(ns) if n.op == "output"}
    i_eta = dom.names.index("eta")
    eta, box = inputs[i_eta], dom.intervals[i_eta]
    pick = rng.uniform(0, 1, len(eta)) < 0.5
    for i, (lo, hi) in enumerate(box):
        lim = TRACK_POS if i < 2 else TRACK_ANGLE
        eta[pick, i] = np.clip(outs[(eta_d, i)][pick] + rng.uniform(-lim, lim, int(pick.sum())), lo, hi)
    return inputs


def task_mask(ns, val, inputs, dom):
    """In-domain samples inside the task margins: reachable, away from wrist/elbow singularity, bounded heading rate
    and (resolved_fd) a history inside the history margins where it is used."""
    outs = {n.output: val[k] for k, n in enumerate(ns) if n.op == "output"}
    flags = outs[(dom.output_index(("status",)), 0)]
    eta_d = dom.output_index(("out", "eta_d"))
    q3, q5 = outs[(eta_d, 5)], outs[(eta_d, 7)]  # SPEC order: x, y, psi, q1..q6
    rd, rdd = inputs[dom.names.index("rho_dot_d")], inputs[dom.names.index("rho_ddot_d")]
    sp2 = rd[:, 0] ** 2 + rd[:, 1] ** 2
    with np.errstate(all="ignore"):
        rate = np.abs(rd[:, 0] * rdd[:, 1] - rd[:, 1] * rdd[:, 0]) / sp2
    held = sp2 < (0.99 * los.HEADING_SPEED_EPS) ** 2  # a rounding may flip the hold test just below the threshold
    return ((np.asarray(flags).astype(int) & 1) == 0) & (np.abs(np.sin(q3)) >= D.SINGULAR_MARGIN) & \
        (np.abs(np.sin(q5)) >= D.SINGULAR_MARGIN) & (held | (rate <= D.HEADING_RATE_MAX)) & \
        history_mask(ns, val, inputs, dom)


def consistent_history(ns, inputs, rng, dom):
    """For a law with history: in about half the samples eta_d_prev = eta_d - D with a step D inside the history
    margins (codegen.domain), independently in about half d_prev = such a step; the rest keep the random history
    of sample_inputs (in place; returns inputs)."""
    if not dom.has_history:
        return inputs
    m = len(inputs[0])
    val = evaluate_np(ns, inputs)
    out = dom.output_index(("out", "eta_d"))
    eta_d = np.stack([val[k] for k, n in enumerate(ns) if n.op == "output" and n.output[0] == out], axis=1)
    step = np.array(dom.history_step())
    for name, new in (("eta_d_prev", eta_d - rng.uniform(-step, step, (m, 9))),
                      ("d_prev", rng.uniform(-step, step, (m, 9)))):
        pick = (rng.uniform(0, 1, m) < 0.5)[:, None]
        lo = np.array([b[0] for b in dom.field_intervals(name)])
        hi = np.array([b[1] for b in dom.field_intervals(name)])
        i = dom.names.index(name)
        inputs[i] = np.where(pick & np.isfinite(new), np.clip(new, lo, hi), inputs[i])
    return inputs


def history_mask(ns, val, inputs, dom):
    """Samples whose history is one a tracking run writes, where the step uses it: with ff_count >= 1 the wrapped
    eta_d - eta_d_prev, with ff_count = 2 also d_prev, within the history margins (codegen/domain.py)."""
    names = list(dom.names)
    if not dom.has_history:
        return np.ones(len(inputs[0]), dtype=bool)
    step = np.array(dom.history_step()) * (1 + 1e-9)
    count = inputs[names.index("ff_count")][:, 0]
    out = dom.output_index(("next", "d_prev"))
    d = np.stack([val[k] for k, n in enumerate(ns) if n.op == "output" and n.output[0] == out], axis=1)
    fresh = np.all(np.abs(d) <= step, axis=1)
    last = np.all(np.abs(inputs[names.index("d_prev")]) <= step, axis=1)
    return (count < 0.5) | (fresh & ((count < 1.5) | last))


def sampled_bounds(ns, dom, n_samples=40000, seed=5, chunk=5000):
    """(Per node: largest |value| over the task samples, whether some task sample gave a non-finite value; the
    number of task samples; per node the |values| at the first chunk's task samples, for the noise estimate)."""
    rng = np.random.RandomState(seed)  # the legacy generator's stream is fixed across numpy versions
    best = np.zeros(len(ns))
    nonfinite = np.zeros(len(ns), dtype=bool)
    kept, first = 0, None
    for start in range(0, n_samples, chunk):
        inputs = consistent_history(ns, sample_inputs(min(chunk, n_samples - start), rng, dom), rng, dom)
        val = evaluate_np(ns, inputs)
        mask = task_mask(ns, val, inputs, dom)
        kept += int(mask.sum())
        if first is None:
            first = [np.nan_to_num(np.abs(v[mask]), nan=0.0, posinf=0.0) for v in val]
        for k, v in enumerate(val):
            v = v[mask]
            if v.size:
                nonfinite[k] |= not np.all(np.isfinite(v))
                best[k] = max(best[k], float(np.max(np.abs(v[np.isfinite(v)]), initial=0.0)))
    return best, nonfinite, kept, first


# ---------------------------------------------------------------- formats
@dataclass(frozen=True)
class NodeRange:
    lo: float
    hi: float
    sampled: float   # largest |value| over the task samples
    bound: float     # the magnitude the format must hold (before guard bits)
    proven: bool     # bound from interval arithmetic (holds on the whole declared domain)
    frac: int        # fraction bits
    noise: float = 0.0  # first-order rounding-noise estimate (absolute; see _noise), filled in by analyse


def frac_for(bound, guard):
    if bound <= 0:
        return F_MAX
    return max(F_MIN, min(F_MAX, math.floor(math.log2((2 ** 31 - 1) / (bound * 2 ** guard)))))


def analyse(ns, dom, n_samples=40000, seed=5):
    """NodeRange per node. The intervals after a node with a sampled bound start from that node's saturation range
    +-INT32_MAX 2^-f instead of its interval (the fixed-point value cannot leave it), so what follows a saturating
    feedforward term keeps a format for the task's values."""
    iv = []
    sampled, nonfinite, kept, mags = sampled_bounds(ns, dom, n_samples, seed)
    integer = [n.op in BOOL_OPS or (n.op == "const" and float(n.value).is_integer()) or
               (n.op == "input" and dom.fracs[n.input[0]] == 0) for n in ns]  # values are integers
    res, eps = [], []
    for k, n in enumerate(ns):
        if res:
            eps.append(_noise(ns[k - 1], res, eps, mags, exact=integer[k - 1]))
        if n.op in INTEGER_OPS and all(integer[j] for j in n.args):
            integer[k] = True  # integer operands, exact operations: an integer, computed exactly
        iv.append(node_interval(n, ns, iv, dom))
        lo, hi = iv[k]
        ia = max(abs(lo), abs(hi))
        s = sampled[k]
        if n.op in BOOL_OPS:
            res.append(NodeRange(lo, hi, s, 1.0, True, 0))
            continue
        if n.op == "input":
            res.append(NodeRange(lo, hi, s, ia, True, dom.fracs[n.input[0]]))
            continue
        if n.op == "const":
            v = abs(n.value)
            res.append(NodeRange(lo, hi, s, v, True, frac_for(v, 0)))
            continue
        if n.op == "output":
            res.append(res[n.args[0]])
            continue
        # a value that is exactly 0 (or tiny) in the reference may be a cancellation of rounded operands: its
        # fixed-point value is their rounding noise, so the sampled bound is floored by that noise
        floor = NOISE_MARGIN * float(np.max(_noise(n, res, eps, mags, own=False, exact=integer[k]), initial=0.0))
        proven = math.isfinite(ia) and ia <= 2 ** CAP_BITS * max(s, floor, 1e-9)
        bound = ia if proven else max(s, floor, 1e-9)
        f = frac_for(bound, GUARD_PROVEN if proven else GUARD_SAMPLED)
        fa = [res[j].frac for j in n.args]
        if n.op in ("add", "sub", "fmin", "fmax"):
            f = min(f, max(fa), min(fa) + 31)
        elif n.op == "div":
            f = max(min(f, fa[0] - fa[1] + 62), fa[0] - fa[1] - 31)  # dividend shift s = f + fb - fa in [-31, 62]
        elif n.op == "sqrt":
            f = min(f, (fa[0] + 32) // 2)  # radicand shift 2 f - fa <= 32
        elif n.op == "mul":
            f = min(f, fa[0] + fa[1])
        elif n.op == "sq":
            f = min(f, 2 * fa[0])
        elif n.op in ("neg", "fabs", "assign", "twice"):
            f = min(f, fa[0])
        elif n.op == "if_else_zero":
            f = min(f, fa[1])
        elif n.op == "wrap":
            f = min(f, 29)  # pi at 2^-29 fits an int32
        elif n.op == "ceil":
            f = min(f, 29)  # an integer: a rounding of its argument may still give +-1 (or +-2) when the exact is 0
        f_iv = frac_for(ia, GUARD_PROVEN) if math.isfinite(ia) else None
        if not proven and f_iv is not None and (f_iv >= f or (integer[k] and f_iv >= 0)):
            # the interval costs no bit here (the format is capped by the operands), or the node's values are
            # integers (flags): take the interval
            proven, bound, f = True, ia, min(f, frac_for(ia, GUARD_PROVEN))
        if not proven:
            top = (2 ** 31 - 1) * 2.0 ** -f
            iv[k] = lo, hi = max(lo, -top), min(hi, top)
        res.append(NodeRange(lo, hi, s, bound, proven, f))
    eps.append(_noise(ns[-1], res, eps, mags, exact=integer[-1]))
    res = [NodeRange(r.lo, r.hi, r.sampled, r.bound, r.proven, r.frac, float(np.max(e, initial=0.0)))
           for r, e in zip(res, eps)]
    return res, kept


ROUNDED_OPS = ("mul", "sq", "sin", "cos", "atan2", "acos", "asin", "sqrt", "div")  # results rounded to their format


def at_consumers(ns, res):
    """The ranges with every proven rounded result read only by sums and differences at coarser formats put at the
    finest of those formats: one rounding where there were two (the result's and its conversion in the sum), and no
    conversion to write. Its interval fits the coarser format all the more; its consumers' formats are unchanged
    (a sum's is at most its operands' finest). A sampled node keeps its format: the intervals after it start from
    its saturation range there (analyse)."""
    out = list(res)
    for k, (n, rs) in enumerate(zip(ns, readers(ns))):
        if n.op in ROUNDED_OPS and res[k].proven and rs and all(
                ns[c].op in ("add", "sub") and res[c].frac < res[k].frac for c in rs):
            f = max(res[c].frac for c in rs)
            if n.op == "div":  # the dividend shift f + f_b - f_a stays at least -31 (analyse's cap)
                f = max(f, res[n.args[0]].frac - res[n.args[1]].frac - 31)
            out[k] = dataclasses.replace(res[k], frac=min(f, res[k].frac))
    return out


def _noise(n, res, eps, mags, own=True, exact=False):
    """First-order estimate of a node's absolute rounding noise at each noise sample (mags[j]: node j's |values|
    there): what a cancellation (a - b with a == b in exact arithmetic) leaves in fixed point, carried through
    sums and products at each sample's own magnitudes (maxima over different samples would compound along
    product chains). A floor for sampled bounds, not an error bound. exact: the node is an integer computed
    exactly from integers (flags)."""
    if exact:
        return 0.0
    k = len(eps)
    lsb = 2.0 ** -res[k].frac if own and k < len(res) else 0.0
    if n.op in BOOL_OPS or (n.op == "input" and res[k].frac <= 0 if k < len(res) else False):
        return 0.0  # exact: 0/1 and integer inputs (branch signs)
    if n.op in ("input", "const"):
        return lsb / 2
    e = [eps[j] for j in n.args]
    R = [mags[j] for j in n.args]
    if n.op in ("add", "sub", "fmin", "fmax"):
        return e[0] + e[1] + lsb / 2
    if n.op == "mul":
        return R[0] * e[1] + R[1] * e[0] + e[0] * e[1] + lsb / 2
    if n.op == "sq":
        return 2 * R[0] * e[0] + e[0] ** 2 + lsb / 2
    if n.op == "twice":
        return 2 * e[0] + lsb / 2
    if n.op in ("neg", "fabs", "assign", "output"):
        return e[0] + lsb / 2
    if n.op == "if_else_zero":
        return e[1] + lsb / 2
    if n.op in ("sin", "cos"):
        return e[0] + lsb + 4e-9  # Lipschitz 1, runtime accuracy
    if n.op == "wrap":
        return e[0] + lsb  # Lipschitz 1 away from the cut, turns of a rounded 2 pi
    return lsb  # div, sqrt, atan2, acos, ceil: results rounded afresh (their operands' noise is not propagated)
