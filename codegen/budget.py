"""The error budget of a fixed-point step: how much rounding error every node may make, and what the outputs
are then predicted to carry.

1. Sensitivities. The fixed-point graph (codegen/ranges.py) is rebuilt in CasADi with a perturbation added to
   every node's value; the Jacobian of the outputs with respect to the perturbations, at zero, gives how an error
   made at node k reaches output o. Its largest magnitude over the task samples (the same sampling as the range
   analysis, other seeds) is S[o, k].
2. Budgets per output element (BUDGETS: joint and heading targets, base targets, xi). The step's state written
   back is read by the next step: an error e in stored element i reaches the next step's xi through that step's
   sensitivity to its state input i, so the next state gets the budget that keeps this within half of xi's, and
   xi itself keeps the other half for this step's own errors.
3. Prediction. With each node's local error bound d[k] (proven: the rounding of its format and the stated
   accuracy of its kernel, codegen/fixed.py chooses them), output o is predicted to stay within
   SENSITIVITY_MARGIN * sum_k S[o, k] d[k] (first order). The d[k] are proven for every input; the S[o, k] are
   sampled (hence the margin, as sampled ranges get guard bits).
"""
from dataclasses import dataclass
import casadi as ca
import numpy as np

from rmc.model.ops import CasadiOps, wrap

from . import ranges

BUDGETS = {"base": 2e-5, "heading": 2e-5, "joint": 2e-5, "xi": 2e-4}  # m, rad, rad, m/s or rad/s
SENSITIVITY_MARGIN = 2.0
N_SAMPLES = 6000
SEED = 23  # not the range analysis' seed
CHUNK = 250

CA_OPS = {
    "assign": lambda a: a, "neg": lambda a: -a, "sq": lambda a: a * a, "twice": lambda a: 2 * a, "sqrt": ca.sqrt,
    "sin": ca.sin, "cos": ca.cos, "asin": ca.asin, "acos": ca.acos, "fabs": ca.fabs, "ceil": ca.ceil,
    "wrap": lambda a: wrap(CasadiOps, a), "not": lambda a: ca.logic_not(a), "add": lambda a, b: a + b,
    "sub": lambda a, b: a - b, "mul": lambda a, b: a * b, "div": lambda a, b: a / b, "atan2": ca.atan2,
    "fmin": ca.fmin, "fmax": ca.fmax, "lt": lambda a, b: a < b, "le": lambda a, b: a <= b,
    "eq": lambda a, b: a == b, "ne": lambda a, b: a != b, "and": ca.logic_and, "or": ca.logic_or,
    "if_else_zero": lambda c, a: ca.if_else(c, a, 0),
}


def output_nodes(ns):
    """Indices of the output nodes, in node order."""
    return [k for k, n in enumerate(ns) if n.op == "output"]


def _key(plan):
    return plan.law.name, plan.robot


_FUNCTIONS, _SENSITIVITIES = {}, {}


def _jacobian_function(plan):
    if _key(plan) not in _FUNCTIONS:
        _FUNCTIONS[_key(plan)] = _build_jacobian(plan)
    return _FUNCTIONS[_key(plan)]


def _build_jacobian(plan):
    """CasADi Function (inputs..., perturbations) -> d outputs / d perturbations."""
    ns, dom = plan.nodes, plan.dom
    syms = [ca.SX.sym(name, len(iv)) for name, iv in zip(dom.names, dom.intervals)]
    P = ca.SX.sym("p", len(ns))
    val = [None] * len(ns)
    for k, n in enumerate(ns):
        if n.op == "input":
            val[k] = syms[n.input[0]][n.input[1]] + P[k]
        elif n.op == "const":
            val[k] = ca.SX(n.value)
        elif n.op == "output":
            val[k] = val[n.args[0]]
        else:
            x = CA_OPS[n.op](*(val[j] for j in n.args))
            val[k] = x if n.op in ranges.BOOL_OPS else x + P[k]
    outs = ca.vertcat(*[val[k] for k in output_nodes(ns)])
    return ca.Function("sensitivity", syms + [P], [ca.densify(ca.jacobian(outs, P))])


def sensitivities(plan, n_samples=N_SAMPLES, seed=SEED):
    """S[o, k]: the largest |d output o / d node k| over in-domain task samples (outputs in node order)."""
    key = _key(plan) + (n_samples, seed)
    if key not in _SENSITIVITIES:
        _SENSITIVITIES[key] = _sample_sensitivities(plan, n_samples, seed)
    return _SENSITIVITIES[key]


def _sample_sensitivities(plan, n_samples, seed):
    f = _jacobian_function(plan)
    ns, dom = plan.nodes, plan.dom
    rng = np.random.RandomState(seed)
    best = np.zeros((len(output_nodes(ns)), len(ns)))
    kept = 0
    while kept < n_samples:
        inputs = ranges.consistent_history(ns, ranges.sample_inputs(CHUNK * 4, rng, dom), rng, dom)
        mask = ranges.task_mask(ns, ranges.evaluate_np(ns, inputs), inputs, dom)
        idx = np.nonzero(mask)[0][:min(CHUNK, n_samples - kept)]
        if not len(idx):
            continue
        fm = f.map(len(idx))
        J = np.asarray(fm(*[x[idx].T for x in inputs], np.zeros((len(ns), len(idx)))))
        J = np.abs(J.reshape(best.shape[0], len(idx), len(ns)))  # map stacks columns: (o, sample*k)
        best = np.maximum(best, np.nan_to_num(J.max(axis=1), nan=0.0, posinf=0.0))
        kept += len(idx)
    return best


@dataclass(frozen=True)
class OutputBudget:
    node: int          # the output node
    field: str         # the contract field it writes (or the state field of a next-state output)
    element: int
    kind: str          # "out" or "next"
    budget: float      # the error it may carry (SI)


def output_budgets(plan, S):
    """OutputBudget per output node with a budget (flags and kappa, derived from xi by the allocation, have none)."""
    law, f = plan.law, plan.law.function(plan.robot)
    outs = output_nodes(plan.nodes)
    rows = {k: i for i, k in enumerate(outs)}
    xi_rows = [rows[k] for k in outs if law.bind_out[f.name_out(plan.nodes[k].output[0])] == ("out", "xi")]
    state_input = {name: [k for k, n in enumerate(plan.nodes) if n.op == "input"
                          and plan.dom.names[n.input[0]] == name] for name in plan.dom.names}
    budgets = []
    nexts = []
    for k in outs:
        target = law.bind_out[f.name_out(plan.nodes[k].output[0])]
        elem = plan.nodes[k].output[1]
        if target == ("out", "xi"):
            budgets.append(OutputBudget(k, "xi", elem, "out", BUDGETS["xi"] / 2))
        elif target == ("out", "eta_d"):
            kind = "base" if elem < 2 else "heading" if elem == 2 else "joint"
            budgets.append(OutputBudget(k, "eta_d", elem, "out", BUDGETS[kind]))
        elif target[0] == "next":
            nexts.append((k, target[1], elem))
    # the next step's xi reads the stored state: G[j, i] = its sensitivity to state element i
    g = []
    for k, name, elem in nexts:
        node = next(n for n in state_input.get(name, []) if plan.nodes[n].input[1] == elem)
        g.append(S[xi_rows, node])
    if nexts:
        G = np.array(g).T  # (xi element, next-state element)
        used = np.maximum((G > 0).sum(axis=1), 1)
        for i, (k, name, elem) in enumerate(nexts):
            with np.errstate(divide="ignore"):
                share = np.where(G[:, i] > 0, BUDGETS["xi"] / 2 / (used * G[:, i]), np.inf)
            if np.isfinite(share.min()):
                budgets.append(OutputBudget(k, name, elem, "next", float(share.min())))
    return budgets


def predicted(S, plan, budgets, local):
    """Per OutputBudget: the predicted bound SENSITIVITY_MARGIN * sum_k S[o, k] local[k]."""
    rows = {k: i for i, k in enumerate(output_nodes(plan.nodes))}
    return [SENSITIVITY_MARGIN * float(S[rows[b.node]] @ local) for b in budgets]
