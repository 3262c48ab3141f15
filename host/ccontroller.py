"""numpy wrappers of the generated C controllers, built through host.cbuild.

`CController` is generic over the law's interface: the C structs are allocated once and exposed as numpy
views (their lengths and element types read from the library), so a step is a few array copies and one call.
The status word comes back as flags like the Python reference's; with strict=True (the default) the error bits
(non-finite input, bad state, non-finite result) raise StatusError, which carries the safe command returned.
"""
from functools import lru_cache

import numpy as np

from codegen import cgen
from codegen.interface import LAWS, STATUS, canonical_variant
from model import laws

from . import cbuild

ERROR_BITS = STATUS["NONFINITE_INPUT"] | STATUS["BAD_STATE"] | STATUS["NONFINITE_RESULT"]


class StatusError(ValueError):
    def __init__(self, status, outputs):
        names = [n for n, b in STATUS.items() if status & b]
        super().__init__(f"controller status 0x{status:02x} ({', '.join(names)}): safe command returned")
        self.status, self.outputs = status, outputs


def status_names(status):
    return [n for n, b in STATUS.items() if status & b]


@lru_cache(maxsize=None)
def load(law_name, variant):
    """The built module (ffi, lib) of a generated floating-point controller."""
    law, v = LAWS[law_name], cgen.VARIANTS[canonical_variant(variant)]
    prefix = cgen.prefix(law, v)
    return cbuild.build(prefix, cgen.generate(law_name, v.name), cbuild.cdef_for(law, prefix, v.ctype))


def load_variant(law_name, variant):
    return load(law_name, canonical_variant(variant))


def _view(ffi, cdata, name):
    """numpy view of an array field of a cffi struct (no copy)."""
    arr = getattr(cdata, name)
    ctype = ffi.typeof(arr).item
    dtype = {"double": np.float64, "float": np.float32, "int8_t": np.int8, "int32_t": np.int32}[ctype.cname]
    n = len(arr)
    return np.frombuffer(ffi.buffer(arr, ffi.sizeof(ctype) * n), dtype=dtype)


class CController:
    """One generated controller instance: input, state and output structs, a step(...) taking numpy arrays."""

    def __init__(self, law, module, prefix, strict=True, **state):
        self.law, self.ffi, self.lib, self.strict, self.prefix = law, module.ffi, module.lib, strict, prefix
        self._step = getattr(self.lib, f"{prefix}_step")
        self.inp = self.ffi.new(f"{prefix}_input *")
        self.state = self.ffi.new(f"{prefix}_state *")
        self.out = self.ffi.new(f"{prefix}_output *")
        getattr(self.lib, f"{prefix}_init")(self.state)
        P = prefix.upper()
        self.sizes = {fl.name: int(getattr(self.lib, f"{P}_{fl.name.upper()}_LEN"))
                      for fl in law.inputs + law.state + law.outputs if fl.size}
        self.in_views = [_view(self.ffi, self.inp, fl.name) for fl in law.inputs]
        self.out_views = [_view(self.ffi, self.out, fl.name) for fl in law.outputs]
        self.dtype = self.in_views[0].dtype
        for k, v in state.items():
            self.set_state(k, v)

    def set_state(self, name, value):
        fields = {fl.name: fl for fl in self.law.state}
        if name not in fields:
            raise KeyError(f"{self.law.name} state has no field {name!r}")
        if fields[name].size:
            _view(self.ffi, self.state, name)[:] = value
        else:
            setattr(self.state, name, value)

    def get_state(self, name):
        fields = {fl.name: fl for fl in self.law.state}
        if fields[name].size:
            return _view(self.ffi, self.state, name).copy()
        return getattr(self.state, name)

    def call(self, *inputs):
        """Raw step: (outputs tuple of arrays, status int); never raises on a status."""
        for view, x in zip(self.in_views, inputs):
            view[:] = x
        status = int(self._step(self.inp, self.state, self.out))
        return tuple(v.copy() for v in self.out_views), status

    def step(self, *inputs):
        outputs, status = self.call(*inputs[:len(self.in_views)])
        if self.strict and status & ERROR_BITS:
            raise StatusError(status, outputs)
        return outputs + (status,)


def resolved(variant="f64", strict=True, branch=None, k1=None, psi_hold=0.0, q6_seed=0.0, law="resolved"):
    """C resolved-motion controller with the protocol of model.laws.ResolvedController:
    step(eta, rho_d, rho_dot_d, rho_ddot_d) -> (xi, kappa, eta_d, status).
    law "resolved_fd": the difference feedforward (its history starts empty, as after init)."""
    if law not in laws.RESOLVED_LAWS:
        raise ValueError(f"unknown resolved-motion law {law!r} (expected one of {', '.join(laws.RESOLVED_LAWS)})")
    state = {"psi_hold": psi_hold, "q6_seed": q6_seed}
    if branch is not None:
        state["branch"] = np.asarray(branch, dtype=np.int8)
    if k1 is not None:
        state["k1"] = k1
    spec = LAWS[law]
    prefix = cgen.prefix(spec, cgen.VARIANTS[canonical_variant(variant)])
    return CController(spec, load_variant(law, variant), prefix, strict, **state)


def resolved_fd(variant="f64", strict=True, branch=None, k1=None, psi_hold=0.0, q6_seed=0.0):
    """C resolved-motion controller with the difference feedforward (generated for 200 Hz), the protocol of
    model.laws.ResolvedController(feedforward="difference")."""
    return resolved(variant, strict, branch, k1, psi_hold, q6_seed, law="resolved_fd")


def pinv(variant="f64", strict=True, k2=None):
    """C conventional controller: step(eta, rho_d, rho_dot_d[, rho_ddot_d ignored]) -> (xi, kappa, status)."""
    law = LAWS["pinv"]
    prefix = cgen.prefix(law, cgen.VARIANTS[canonical_variant(variant)])
    return CController(law, load_variant("pinv", variant), prefix, strict, **({} if k2 is None else {"k2": k2}))
