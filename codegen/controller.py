"""One generated controller: a law (model/contract.py) in one variant for one robot, as files. What every consumer
builds from: `rmc codegen` (codegen/folder.py adds the build files, example and README), the host's cffi build,
the sanitizer harnesses and the firmware images.
"""
from dataclasses import dataclass
from functools import lru_cache

from rmc.model import contract

from . import cgen, fixed, tolerances
from .cheader import prefix
from .variants import variant as variant_of


@dataclass(frozen=True)
class Controller:
    law: object           # model.contract.Law
    variant: object       # codegen.variants.Variant
    robot: object         # model.robot.Robot
    files: dict           # {file name: text}: the law's .h and .c, and for fx the runtime it calls (stamped)
    formats: dict = None  # fx: field name -> fraction bits of its int32 elements
    budgets: tuple = ()   # fx: ((kind, value), ...) the error budget it was generated for (empty: the defaults)

    @property
    def prefix(self):
        return prefix(self.law, self.variant)

    @property
    def header(self):
        return f"{self.prefix}.h"

    @property
    def sources(self):
        """The .c files of the controller (and its runtime), in a stable order."""
        return sorted(name for name in self.files if name.endswith(".c"))

    def tolerance(self):
        """field name -> golden-vector Tolerance (codegen/tolerances.py)."""
        return tolerances.golden(self)

    def codec(self):
        """SI <-> the C's numbers, field by field (codegen/codec.py)."""
        from .codec import Codec
        return Codec(self)


def check(law_name, variant_name):
    """The law and variant, or ValueError naming what does not exist."""
    law = contract.law(law_name)
    v = variant_of(variant_name)
    if v.name not in law.variants:
        have = ", ".join(law.variants) or "none (Python only)"
        raise ValueError(f"law {law.name!r} has no {v.name} variant (its variants: {have})")
    return law, v


@lru_cache(maxsize=None)
def generate(law_name, variant_name, robot, budgets=()):
    """The Controller; budgets (fx only): ((kind, value), ...) over codegen.budget.BUDGETS, sorted."""
    law, v = check(law_name, variant_name)
    if v.fixed:
        plan = fixed.plan(law.name, robot, budgets)
        files = fixed.generate(law, robot, budgets)
        files.update(fixed.runtime_files(plan))
        return Controller(law, v, robot, files, plan.formats(), budgets)
    return Controller(law, v, robot, cgen.generate(law, v, robot))
