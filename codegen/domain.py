"""The declared domain as the fixed-point generator sees it: per Function input, the contract's intervals
(model/contract.py, the same for every variant) and the interface format; and the task margins over which range
analysis may rely on samples.

Interface format of a field: the most fraction bits f that hold every element's bound with one guard bit,
max |bound| 2^(f + 1) <= INT32_MAX (so the clamp constants and a rounding at the edge stay inside int32); sign
and count fields are integers (f = 0).

Task margins (see codegen/ranges.py and docs/fixed-point.md): the IK's derivative terms are unbounded at the
wrist and elbow singularities and the line-of-sight heading rate is unbounded as the planar speed goes to zero,
so sampled ranges are taken over in-domain inputs that keep |sin q5|, |sin q3| >= SINGULAR_MARGIN and a heading
rate <= HEADING_RATE_MAX (or a held heading). A law with a difference feedforward adds history margins: where the
step uses its history, each component of the wrapped eta_d - eta_d_prev (and of d_prev) is at most one step of
the fastest motion the task margins allow, (top speed + R_min HEADING_RATE_MAX) / rate for the base position and
HISTORY_RATE_ANGLE / rate for the angles, with HISTORY_SLACK. Outside the margins the step still has no UB: a
node that overflows saturates and sets RMC_STATUS_SATURATED.
"""
from dataclasses import dataclass
from functools import lru_cache
import math

from rmc.model import contract, laws

GUARD_BITS = 1
SINGULAR_MARGIN = 0.05   # |sin q5|, |sin q3| kept by the sampled task domain (joint-rate gain <= 20)
# the heading rate (kept wherever the planar speed is at least 0.99 x the hold threshold: fixed-point rounding may
# flip the hold test) and the history margins are the model's: the difference feedforward clamps to them
HEADING_RATE_MAX = laws.HEADING_RATE_MAX


def frac_bits(intervals, kind="real"):
    if kind in ("sign", "count"):
        return 0
    bound = max(max(abs(lo), abs(hi)) for lo, hi in intervals)
    return math.floor(math.log2((2 ** 31 - 1) / (bound * 2 ** GUARD_BITS)))


@dataclass(frozen=True)
class Domain:
    """One law's declared domain for one robot, in the order of its CasADi Function's inputs."""
    law: object            # model.contract.Law
    robot: object          # model.robot.Robot
    names: tuple           # field name per Function input
    intervals: tuple       # per Function input: ((lo, hi) per element)
    fracs: tuple           # per Function input: interface fraction bits
    targets: tuple         # per Function output: where it goes (the law's bind_out entry, None if nowhere)

    def output_index(self, target):
        """The Function output bound to target: ("out", "eta_d"), ("status",), ("next", "d_prev"), ..."""
        return self.targets.index(target)

    def frac(self, name):
        return self.fracs[self.names.index(name)]

    def field_intervals(self, name):
        return self.intervals[self.names.index(name)]

    @property
    def has_history(self):
        return "eta_d_prev" in self.names

    def history_step(self):
        """Per eta_d component: the largest step between two control periods inside the history margins."""
        return laws.history_limits(self.robot, self.law.rate)


@lru_cache(maxsize=None)
def of(law_name, robot):
    law = contract.law(law_name)
    f = law.function(robot)
    names = tuple(law.bind_in[f.name_in(i)] for i in range(f.n_in()))
    fields = {fl.name: fl for fl in law.inputs + law.state}
    intervals = tuple(fields[n].intervals(robot) for n in names)
    fracs = tuple(frac_bits(iv, fields[n].kind) for n, iv in zip(names, intervals))
    targets = tuple(law.bind_out.get(f.name_out(i)) for i in range(f.n_out()))
    return Domain(law, robot, names, intervals, fracs, targets)
