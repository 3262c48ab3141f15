"""The error budget of a fixed-point step: which arithmetic every node gets (codegen/arith.py's Options) so that
every output stays within its budget, and the bound each output is then predicted to keep.

1. Rows: what is budgeted. The eta_d targets (BUDGETS "base", "heading", "joint"), xi (half of BUDGETS "xi":
   the other half is left for the state written back, next), the next state (an error e in stored element i
   reaches the next step's xi through that step's sensitivity to its state input i; each element gets the share
   of xi's other half that keeps it there), and the operands of every comparison (first-order analysis does
   not see a comparison flip: each operand keeps its error within COMPARE_GAP of the smallest distance between
   the compared values over the task samples, and never needs better than COMPARE_LSBS of its own format).
2. Sensitivities S[row, node]: |d row / d node| maximised over task samples (codegen/ranges.py's sampling,
   another seed), by reverse-mode differentiation of the graph in numpy, all rows at once.
3. Allocation: every node starts at its cheapest Option; while a row is over its target at some sample, the node
   whose next Option removes the most of that row's error there per cycle is upgraded. The target is the row's
   budget, or FLOOR_FACTOR times that sample's floor (every node at its most accurate Option) where the floor
   alone is over the budget (near a singularity, where no arithmetic meets the budget). Then every upgrade that
   the later ones made unneeded is taken back, the dearest first, where every row stays within its target.
4. Prediction per row: SENSITIVITY_MARGIN * sum_k S[row, k] d[k] + the output's own rounding, where d[k] are
   the Options' error bounds (proven for every input: formats and the runtime's stated accuracies) and S is
   sampled (hence the margin). The interface term is reported beside it: what the inputs' own quantization
   (half an LSB of each real input) adds when the step is compared with the reference at real-valued inputs.
"""
from dataclasses import dataclass
import math

import numpy as np

from rmc.model import contract

from . import arith, graph, ranges

BUDGETS = contract.ERROR_BUDGETS


def budgets_of(text):
    """{kind: value} from "kind=value,..." (kinds of BUDGETS; the others keep their defaults), or ValueError naming
    what is wrong."""
    out = dict(BUDGETS)
    for item in filter(None, (t.strip() for t in text.split(","))):
        kind, sep, value = item.partition("=")
        if not sep or kind not in BUDGETS:
            raise ValueError(f"{item!r}: expected KIND=VALUE with KIND one of {', '.join(BUDGETS)}")
        try:
            v = float(value)
        except ValueError:
            raise ValueError(f"{kind}: {value!r} is not a number") from None
        if not (v > 0 and math.isfinite(v)):
            raise ValueError(f"{kind}: the budget must be positive and finite, not {value}")
        out[kind] = v
    return out
SENSITIVITY_MARGIN = 2.0
FLOOR_FACTOR = 1.25
COMPARE_GAP = 0.25
COMPARE_LSBS = 2
N_SAMPLES = 2000
SEED = 23  # not the range analysis' seed
CHUNK = 500
COMPARE_OPS = ("lt", "le", "eq", "ne")


@dataclass(frozen=True)
class Row:
    node: int          # the node whose value is budgeted (an output node, or a comparison operand)
    kind: str          # "out", "next" or "compare"
    field: str         # the contract field (the comparison node's name for "compare")
    element: int
    budget: float      # the error it may carry (SI)


@dataclass(frozen=True)
class Budget:
    tiers: tuple        # chosen Option tier per node (None where the node has no choice)
    rows: tuple         # Row
    predicted: tuple    # per row: the predicted bound of the step's own arithmetic (of the whole step)
    budgeted: tuple     # per row: the part of predicted its budget holds (without the errors that telescope in a
                        # history difference, _history)
    interface: tuple    # per row: what the inputs' quantization adds against a real-valued reference
    floor: tuple        # per row: the budgeted part with every node at its most accurate Option
    met: bool           # every row's budgeted part within its budget
    cost: float         # ARMv6-M cycles of the chosen Options (the model of codegen/arith.py)
    samples: int        # task samples the sensitivities come from
    budgets: dict = None  # the kinds' budgets it was made for (BUDGETS with the caller's values)

    def summary(self):
        """Per output group (eta_d base, heading and joints; xi; each next-state field): the largest budget (None
        for a stored element with no sampled effect on the next step), budgeted part, predicted bound of the whole
        step, floor and interface term of its elements (SI), and whether every element's budgeted part meets its
        budget. What is proven and what sampled: see METHOD."""
        out = {}
        keys = ("budget", "budgeted", "predicted", "floor", "interface")
        for r, b, p, f, i in zip(self.rows, self.budgeted, self.predicted, self.floor, self.interface):
            if r.kind == "compare":
                continue
            name = group(r)
            g = out.setdefault(name, dict.fromkeys(keys, 0.0) | {"met": True})
            for key, v in zip(keys, (self.budgets["xi"] if name == "xi" else r.budget, b, p, f, i)):
                g[key] = max(g[key], v)  # xi's budget: the whole of it (its row holds half, the state the other)
            g["met"] = g["met"] and b <= r.budget
        for g in out.values():
            g["budget"] = g["budget"] if math.isfinite(g["budget"]) else None
        return out

    def field_bounds(self, interface=True):
        """field -> the largest predicted bound of its elements (outputs and next state), with the interface term
        (against a reference at real-valued inputs) or without (at the inputs the integers represent)."""
        out = {}
        for r, p, i in zip(self.rows, self.predicted, self.interface):
            if r.kind != "compare":
                out[r.field] = max(out.get(r.field, 0.0), p + (i if interface else 0.0))
        return out


METHOD = (f"first order: predicted = {SENSITIVITY_MARGIN:g} x the largest over the task samples of "
          "sum(|d output / d node| x the node's error bound); the error bounds are proven for every input (formats, "
          "the runtime's stated accuracies), the sensitivities sampled (task samples of the range analysis, another "
          "seed); 'interface' is what the inputs' own quantization adds against a reference at real-valued inputs")


def group(row):
    """The name a row is reported under: eta_d's base, heading and joint elements apart, else the field."""
    if row.field == "eta_d":
        return "eta_d " + ("base" if row.element < 2 else "heading" if row.element == 2 else "joints")
    return row.field if row.kind == "out" else f"next {row.field}"


# ---------------------------------------------------------------- sensitivities
def _partials(op, x, y=None):
    """d op / d argument(s) at the sample values (arrays)."""
    one = np.ones_like(x)
    if op in ("assign", "wrap", "output"):
        return (one,)
    if op == "neg":
        return (-one,)
    if op == "twice":
        return (2 * one,)
    if op == "sq":
        return (2 * x,)
    if op == "sqrt":
        return (0.5 / np.sqrt(x),)
    if op == "sin":
        return (np.cos(x),)
    if op == "cos":
        return (-np.sin(x),)
    if op == "asin":
        return (1 / np.sqrt(1 - x * x),)
    if op == "acos":
        return (-1 / np.sqrt(1 - x * x),)
    if op == "fabs":
        return (np.sign(x),)
    if op == "add":
        return one, one
    if op == "sub":
        return one, -one
    if op == "mul":
        return y, x
    if op == "div":
        return 1 / y, -x / (y * y)
    if op == "atan2":
        r2 = x * x + y * y
        return y / r2, -x / r2
    if op == "fmin":
        return (x <= y).astype(float), (x > y).astype(float)
    if op == "fmax":
        return (x >= y).astype(float), (x < y).astype(float)
    if op == "if_else_zero":
        return np.zeros_like(x), (x != 0).astype(float)
    return tuple(np.zeros_like(x) for _ in ((x,) if y is None else (x, y)))  # ceil, comparisons, logic


def _backprop(ns, val, seeds, cut=frozenset()):
    """adj[k]: (rows, samples) array of d row / d node k; seeds: row -> node where that row is read; cut: edges
    (node, operand) the derivative does not follow."""
    m = len(val[0])
    adj = [None] * len(ns)
    for r, k in enumerate(seeds):
        if adj[k] is None:
            adj[k] = np.zeros((len(seeds), m))
        adj[k][r] += 1.0
    with np.errstate(all="ignore"):
        for k in range(len(ns) - 1, -1, -1):
            n = ns[k]
            if adj[k] is None or n.op in ("input", "const"):
                continue
            parts = _partials(n.op, *(val[j] for j in n.args))
            for j, d in zip(n.args, parts):
                if (k, j) in cut:
                    continue
                contrib = adj[k] * np.nan_to_num(d, nan=0.0, posinf=0.0, neginf=0.0)
                adj[j] = contrib if adj[j] is None else adj[j] + contrib
    return adj


def task_values(ns, dom, n_samples=N_SAMPLES, seed=SEED):
    """Every node's values at n_samples in-domain task samples (codegen/ranges.py's sampling): a list of arrays."""
    return ranges.task_samples(ns, dom, n_samples, seed, CHUNK)[1]


def sensitivities(ns, values, seeds, signed=False, cut=frozenset()):
    """A[row, node, sample] = |d row / d node| at each sample of values (float32; with its sign if signed),
    backpropagated CHUNK samples at a time, not along the cut edges."""
    m = len(values[0])
    A = np.zeros((len(seeds), len(ns), m), dtype=np.float32)
    for start in range(0, m, CHUNK):
        part = [v[start:start + CHUNK] for v in values]
        for k, a in enumerate(_backprop(ns, part, seeds, cut)):
            if a is not None:
                A[:, k, start:start + CHUNK] = np.nan_to_num(a if signed else np.abs(a), nan=0.0, posinf=0.0,
                                                              neginf=0.0)
    return A


# ---------------------------------------------------------------- rows
def _output_rows(law, f, ns, budgets):
    rows, nexts = [], []
    for k, n in enumerate(ns):
        if n.op != "output":
            continue
        target, elem = law.bind_out[f.name_out(n.output[0])], n.output[1]
        if target == ("out", "xi"):
            rows.append(Row(k, "out", "xi", elem, budgets["xi"] / 2))
        elif target == ("out", "eta_d"):
            kind = "base" if elem < 2 else "heading" if elem == 2 else "joint"
            rows.append(Row(k, "out", "eta_d", elem, budgets[kind]))
        elif target[0] == "next" and law.field(target[1]).kind not in ("sign", "count"):
            nexts.append(Row(k, "next", target[1], elem, math.inf))
    return rows, nexts


def _input_nodes(ns, dom):
    """(field, element) -> the input node that reads it."""
    return {(dom.names[n.input[0]], n.input[1]): k for k, n in enumerate(ns) if n.op == "input"}


def _history(ns, dom, nexts):
    """{(field, element): the difference nodes} of the stored history: a next-state element that stores node j
    and is read back by the next step only as the subtrahend of j - stored (a backward difference, resolved_fd's
    eta_d_prev). An error of j's arithmetic enters one step's difference with + and the next one's with -, so
    the feedforward built from the differences integrates it to at most a few times the error itself, which
    j's own row (eta_d) budgets: the step's xi and the stored difference are not charged with it, only with the
    difference's own rounding and the stored value's."""
    inputs, users = _input_nodes(ns, dom), graph.readers(ns)
    out = {}
    for r in nexts:
        src, read = ns[r.node].args[0], inputs.get((r.field, r.element))
        subs = users[read] if read is not None else []
        if subs and all(ns[k].op == "sub" and tuple(ns[k].args) == (src, read) for k in subs):
            out[(r.field, r.element)] = tuple(subs)
    return out


def history_cut(ns, dom, nexts):
    """(_history, the edges from each history difference to the node it differences)."""
    history = _history(ns, dom, nexts)
    src = {(r.field, r.element): ns[r.node].args[0] for r in nexts}
    return history, frozenset((k, src[key]) for key, subs in history.items() for k in subs)


def _next_budgets(ns, dom, values, rows, nexts, xi_budget, history=(), cut=frozenset()):
    """Each stored value's share of half of xi's budget, through the next step's sensitivity to it (not along
    the cut edges). Stored elements written from the same node (the held heading and eta_d's heading) carry the
    same error: their sensitivities add with their signs at each sample before the largest magnitude is taken;
    a history element carries only its storage rounding and is a group of its own."""
    xi = [r.node for r in rows if r.field == "xi"]
    G = sensitivities(ns, values, xi, signed=True, cut=cut)
    groups = {}
    for r in nexts:
        groups.setdefault((ns[r.node].args[0], (r.field, r.element) in history), []).append(r)
    inputs = _input_nodes(ns, dom)
    Gg = np.array([np.abs(sum(G[:, inputs[(r.field, r.element)], :] for r in g)).max(axis=1)
                   for g in groups.values()]).T  # (xi element, group)
    used = np.maximum((Gg > 0).sum(axis=1), 1)
    out = []
    for c, g in enumerate(groups.values()):
        with np.errstate(divide="ignore"):
            share = np.where(Gg[:, c] > 0, xi_budget / 2 / (used * Gg[:, c]), np.inf)
        out += [Row(r.node, r.kind, r.field, r.element, float(share.min())) for r in g]
    return sorted(out, key=lambda r: nexts.index(next(x for x in nexts if x.node == r.node)))


def budget_sensitivities(ns, values, rows, history, cut, scale, law):
    """(A, B): A[row, node, sample] the whole step's sensitivities (the predicted bounds); B the budgeted ones:
    the outputs' and next state's not along the cut edges, a history element's none (its upstream errors
    telescope; history and cut: history_cut), the comparison operands' as A. The limited command's rows
    (law.limited) are scaled by the limiter's factor at each sample (limiter_scale)."""
    seeds = [r.node for r in rows]
    A = sensitivities(ns, values, seeds)
    B = sensitivities(ns, values, seeds, cut=cut) if cut else A.copy()
    for i, r in enumerate(rows):
        if r.kind == "compare":
            B[i] = A[i]
        elif r.kind == "next" and (r.field, r.element) in history:
            B[i] = 0.0
        elif (r.kind, r.field) == ("out", law.limited[1]):
            A[i] *= scale
            B[i] *= scale
    return A, B


def _compare_rows(g, values):
    rows = []
    for k, n in enumerate(g.ns):
        if n.op not in COMPARE_OPS:
            continue
        a, b = n.args
        gap = float(np.min(np.abs(values[a] - values[b]), initial=math.inf))
        for j in n.args:
            if g.ns[j].op in ("const", "input"):
                continue
            budget = max(COMPARE_LSBS * arith.lsb(g.fr[j]), COMPARE_GAP * gap)
            rows.append(Row(j, "compare", f"v{k}", n.args.index(j), budget))
    return rows


# ---------------------------------------------------------------- allocation
def _choices(g):
    """Per node: its Options (an empty list where there is nothing to choose or charge)."""
    first = {nodes[0]: nodes for nodes in arith.sincos_groups(g).values()}  # one call per angle: its first node
    out = []
    for k, n in enumerate(g.ns):
        if n.op in ("sin", "cos"):
            out.append(arith.sincos_options(g, first[k]) if k in first else [])
        elif n.op in ("input", "const", "output"):
            out.append([])
        else:
            out.append(arith.options(g, k))
    return out


def _own_rounding(g, rows, field_frac):
    """Per row: the rounding of an output or stored state element written at its interface format coarser than its
    node's (field_frac: field -> fraction bits)."""
    out = []
    for r in rows:
        src = g.ns[r.node].args[0] if g.ns[r.node].op == "output" else r.node
        f = field_frac.get(r.field) if r.kind != "compare" else None
        out.append(arith.lsb(f) / 2 if f is not None and f < g.fr[src] else 0.0)
    return np.array(out)


def _effect(A, errors):
    """Per row and sample: SENSITIVITY_MARGIN * sum over charged nodes of A[row, node, sample] * error."""
    out = np.zeros((A.shape[0], A.shape[2]))
    for j, e in errors.items():
        out += A[:, j, :].astype(np.float64) * e  # in double: the allocation's running sums stay the fresh ones
    return SENSITIVITY_MARGIN * out


def _per_sample(A, base, options):
    """Per row and sample: base + the effect of every Option's errors (None: a node without a choice)."""
    out = base + np.zeros((A.shape[0], A.shape[2]))
    for o in options:
        if o is not None:
            out += _effect(A, o.errors)
    return out


def _delta(a, b):
    return {j: b.errors.get(j, 0.0) - a.errors.get(j, 0.0) for j in set(a.errors) | set(b.errors)}


def allocate(g, rows, A, field_frac):
    """(Options per node, the picked index per node, predicted and floor per row and sample): module docstring
    step 3.
    A row's prediction is its largest per-sample bound (errors of every sign aligned at each sample); its floor the
    same with every node at its most accurate Option. At each sample the arithmetic must keep the row within its
    budget, or within FLOOR_FACTOR times that sample's floor where the floor alone is over the budget (near a
    singularity the kernels' and formats' own errors are amplified past any budget: there the tiers may add a
    quarter more, elsewhere the budget holds)."""
    opts = _choices(g)
    pick = [0] * len(opts)
    base = _own_rounding(g, rows, field_frac)[:, None]
    floor = _per_sample(A, base, (os[-1] for os in opts if os))
    target = np.maximum(np.array([r.budget for r in rows])[:, None], FLOOR_FACTOR * floor)
    P = _per_sample(A, base, (os[0] for os in opts if os))
    stuck = np.zeros(P.shape, dtype=bool)
    while True:
        ratio = np.where(stuck, 0.0, P / target)
        r, s = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        if ratio[r, s] <= 1.0:
            break
        best, gain = None, 0.0
        for k, os in enumerate(opts):
            if pick[k] + 1 < len(os):
                d = _delta(os[pick[k]], os[pick[k] + 1])
                dcost = max(os[pick[k] + 1].cost - os[pick[k]].cost, 1.0)
                save = -sum(float(A[r, j, s]) * e for j, e in d.items()) / dcost
                if save > gain:
                    best, gain = k, save
        if best is None:
            stuck[r, s] = True  # every node that reaches this row here is at its most accurate already
            continue
        P += _effect(A, _delta(opts[best][pick[best]], opts[best][pick[best] + 1]))
        pick[best] += 1
    _undo_spare(opts, pick, A, P, np.where(stuck, np.maximum(P, target), target))  # stuck: no worse
    return opts, pick, _per_sample(A, base, (os[i] for os, i in zip(opts, pick) if os)), floor  # summed afresh


def _undo_spare(opts, pick, A, P, target):
    """Step back every node whose last step up the others have made unneeded (a greedy step early on can be): the
    dearest first, each only where every row stays within its target at every sample (pick is updated)."""
    order = sorted((k for k in range(len(opts)) if pick[k] > 0),
                   key=lambda k: opts[k][pick[k] - 1].cost - opts[k][pick[k]].cost)
    for k in order:
        while pick[k] > 0:
            trial = P + _effect(A, _delta(opts[k][pick[k]], opts[k][pick[k] - 1]))
            if not np.all(trial <= target * (1 + 1e-9)):
                break
            P, pick[k] = trial, pick[k] - 1


def limiter_scale(law, robot, f, ns, values):
    """Per sample 1 / m, m = max(1, max_i |kappa_i| / limit_i): the step sends its command scaled by 1 / m (the
    limiter, model/laws.py limit_command), so an error of the unlimited command reaches the output divided by m
    (to first order; host/budgetcheck.py bounds the limiter's own share)."""
    limits = np.asarray(robot.actuator_limits, dtype=float)
    m = np.ones(len(values[0]))
    for k, n in enumerate(ns):
        if n.op == "output" and law.bind_out[f.name_out(n.output[0])] == ("out", law.limited[0]):
            m = np.maximum(m, np.abs(values[k]) / limits[n.output[1]])
    return (1.0 / m).astype(np.float32)


def predict(g, rows, A, chosen, field_frac):
    """Per row: the largest per-sample bound of the chosen Options (errors of every sign aligned at each sample)."""
    return _per_sample(A, _own_rounding(g, rows, field_frac)[:, None], chosen).max(axis=1)


def interface_term(g, dom, law, A):
    """Per row: SENSITIVITY_MARGIN * the largest per-sample sum over real inputs of A * half an LSB of the input's
    format."""
    q = {k: arith.lsb(g.fr[k]) / 2 for k, n in enumerate(g.ns)
         if n.op == "input" and law.field(dom.names[n.input[0]]).kind not in ("sign", "count")}
    return _effect(A, q).max(axis=1)


def plan_budget(law, robot, dom, nodes, node_ranges, out_frac, budgets=None, n_samples=N_SAMPLES, seed=SEED):
    """The Budget of one law's fixed-point graph (and the chosen Option per node, for the generator); budgets:
    {kind: value} over BUDGETS (default BUDGETS)."""
    budgets = dict(BUDGETS, **(budgets or {}))
    g = arith.Graph(nodes, node_ranges)
    f = law.function(robot)
    rows, nexts = _output_rows(law, f, nodes, budgets)
    values = task_values(nodes, dom, n_samples, seed)
    history, cut = history_cut(nodes, dom, nexts)
    nexts = _next_budgets(nodes, dom, values, rows, nexts, budgets["xi"], history, cut)
    rows = rows + nexts + _compare_rows(g, values)
    A, B = budget_sensitivities(nodes, values, rows, history, cut, limiter_scale(law, robot, f, nodes, values), law)
    field_frac = dict(out_frac, **{r.field: dom.frac(r.field) for r in nexts})  # the state as stored
    opts, pick, P, F = allocate(g, rows, B, field_frac)
    chosen = tuple(os[p] if os else None for os, p in zip(opts, pick))
    whole = predict(g, rows, A, chosen, field_frac)
    cost = sum(o.cost for o in chosen if o is not None)
    budgeted = P.max(axis=1)
    budget = Budget(tuple(o.tier if o else None for o in chosen), tuple(rows), tuple(float(x) for x in whole),
                    tuple(float(x) for x in budgeted), tuple(float(x) for x in interface_term(g, dom, law, A)),
                    tuple(float(x) for x in F.max(axis=1)), bool(np.all(budgeted <= np.array([r.budget for r in rows]))),
                    float(cost), A.shape[2], budgets)
    return budget, chosen
