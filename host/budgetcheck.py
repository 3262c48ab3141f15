"""The fixed-point step's error against its predicted bounds (codegen/budget.py) on fresh in-domain samples.

The samples are drawn as the range analysis and the budget draw theirs (codegen/ranges.py: in-domain, inside the
task margins) from a seed neither used. The C step (host build) runs at each sample's inputs as integers; the
reference is the law's CasADi Function in double at the values those integers represent, so the comparison is
with the prediction of the step's own arithmetic (without the interface term). Compared per budget row: eta_d and
xi elements, and the next state the step writes back (angles modulo 2 pi). A sample where the C's status word
differs from the reference's flags (a comparison that fell the other way) is counted apart, with how far it was
from the threshold that decided it, and not compared.
"""
from dataclasses import dataclass
import math

import numpy as np

from rmc.codegen import budget, controller, fixed, ranges
from rmc.model import contract, kinematics
from rmc.model.ops import wrap_np

from . import ccontroller

FRESH_SEED = 20261216
LIMIT_LSBS = 4  # rmc_fx_limit's rounding of the scaled command
ANGLE_FIELDS = ("eta_d", "eta_d_prev", "d_prev", "psi_hold", "q6_seed")


@dataclass(frozen=True)
class RowCheck:
    field: str
    element: int
    kind: str
    predicted: float    # the row's predicted bound (unlimited commands)
    worst: float        # the largest error over the compared samples
    worst_ratio: float  # the largest error / the sample's bound (the predicted one, or the limited one)

    @property
    def within(self):
        return self.worst_ratio <= 1.0


def _represented(codec, dom, inputs):
    """The inputs as the C's integers (kept inside the declared domain: a sample on its edge may round past the
    header's integer bound), and the values those integers represent."""
    ints = []
    for name, iv, x in zip(dom.names, dom.intervals, inputs):
        i = codec.encode(name, x.ravel()).reshape(x.shape)
        if name in codec.frac:
            scale = 2.0 ** codec.frac[name]
            lo = np.array([math.ceil(b[0] * scale) for b in iv])
            hi = np.array([math.floor(b[1] * scale) for b in iv])
            i = np.clip(i, lo, hi).astype(i.dtype)
        ints.append(i)
    return ints, [codec.decode(name, i.ravel()).reshape(i.shape) for name, i in zip(dom.names, ints)]


def _reference(p, values):
    f = p.law.function(p.robot).map(len(values[0]))
    return [np.asarray(o).T for o in f(*[v.T for v in values])]


def _c_outputs(p, c, ints, m):
    """Per sample: {target: array} of the C's outputs and next state (SI), and its status word."""
    law, dom = p.law, p.dom
    got, status = [], np.zeros(m, dtype=np.int64)
    for i in range(m):
        for name, x in zip(dom.names, ints):
            if law.where(name) == "state":
                c.set_raw_state(name, x[i])
        given = {name: x[i] for name, x in zip(dom.names, ints)}
        outputs, status[i] = c.call_raw(*[given[fl.name] for fl in law.inputs])
        row = {("out", fl.name): c.codec.decode(fl.name, o) for fl, o in zip(law.outputs, outputs)}
        row.update({("next", fl.name): np.atleast_1d(c.get_state(fl.name)) for fl in law.state})
        got.append(row)
    return got, status


def _limited_bound(p, ref, xi_bound, use):
    """Per sample: the bound on the limited xi's elements (a factor of the row's own bound, and an absolute part)
    and the reference's limit ratio m, see check."""
    law, dom = p.law, p.dom
    limits = np.asarray(p.robot.actuator_limits, dtype=float)
    kappa = ref[dom.output_index(("out", law.limited[0]))]
    xi = ref[dom.output_index(("out", law.limited[1]))]
    gain = np.abs(np.asarray(kinematics.allocation_matrix(p.robot)))
    m = np.maximum(np.max(np.abs(kappa) / limits, axis=1), 1.0)
    delta = np.max((gain @ xi_bound) / limits)  # the largest error of |kappa_i| / limit_i
    xi_lim = np.abs(xi) / m[:, None]
    lsbs = LIMIT_LSBS * 2.0 ** -p.formats()[law.limited[1]]
    if delta >= 1.0:  # no bound: the predicted kappa error reaches the limits themselves
        scale, extra = np.where(m > 1.0, np.inf, 1.0), np.zeros_like(xi)
    else:
        scale = np.where(m > 1.0, 1.0 / (1.0 - delta), 1.0)
        extra = np.where((m > 1.0)[:, None], xi_lim * delta / (1.0 - delta) + lsbs, 0.0)
    return scale[use], extra[use], m[use]


def check(law_name, robot, n=10000, seed=FRESH_SEED):
    """(RowCheck per budget row of kind out/next, samples compared, (status mismatches, unexplained ones)).

    A limited command: the C scales its xi by 1 / m_c, the reference by 1 / m (m = max_i |kappa_i| / limit_i >= 1,
    m_c within delta of m, delta the largest kappa error over the limits, kappa's bound ||A|| times xi's). Then
    |xi_c - xi| <= (e + |xi_limited| delta) / (1 - delta) for an unlimited error e, plus LIMIT_LSBS of the limiter's
    own rounding: the bound each limited sample is held to."""
    p = fixed.plan(law_name, robot)
    c = ccontroller.CController(controller.generate(law_name, "fx", robot))
    inputs = ranges.task_samples(p.nodes, p.dom, n, seed, chunk=2000)[0]
    ints, values = _represented(c.codec, p.dom, inputs)
    ref = _reference(p, values)
    got, status = _c_outputs(p, c, ints, len(values[0]))
    flags = ref[p.dom.output_index(("status",))][:, 0].astype(np.int64)
    same = ((status & 0x07) == (flags & 0x07)) & (status & contract.SAFE_BITS == 0)
    rows = [(r, pred) for r, pred in zip(p.budget.rows, p.budget.predicted) if r.kind != "compare"]
    cmd_field = p.law.limited[1]
    xi_bound = np.array([pred for r, pred in rows if (r.kind, r.field) == ("out", cmd_field)])
    scale, extra, m = _limited_bound(p, ref, xi_bound, same)
    checks = []
    for r, pred in rows:
        n_out = p.nodes[r.node].output
        want = ref[n_out[0]][same, n_out[1]]
        have = np.array([g[(r.kind, r.field)][r.element] for g, s in zip(got, same) if s])
        bound = pred
        if (r.kind, r.field) == ("out", cmd_field):
            want, bound = want / m, pred * scale + extra[:, r.element]
        err = np.abs(wrap_np(have - want) if r.field in ANGLE_FIELDS else have - want)
        checks.append(RowCheck(r.field, r.element, r.kind, pred, float(np.max(err, initial=0.0)),
                               float(np.max(err / bound, initial=0.0))))
    return checks, int(same.sum()), _flips(p, values, ~same)


def _flips(p, values, mismatched):
    """(status mismatches, those not explained by a comparison whose operands were within their predicted errors
    of each other at that sample: a flip the budget did not allow for)."""
    idx = np.nonzero(mismatched)[0]
    if not len(idx):
        return 0, 0
    val = ranges.evaluate_np(p.nodes, [v[idx] for v in values])
    err = {r.node: pred for r, pred in zip(p.budget.rows, p.budget.predicted) if r.kind == "compare"}
    near = np.zeros(len(idx), dtype=bool)
    for k, n in enumerate(p.nodes):
        if n.op in budget.COMPARE_OPS:
            a, b = n.args
            near |= np.abs(val[a] - val[b]) <= err.get(a, 0.0) + err.get(b, 0.0)
    return len(idx), int((~near).sum())
