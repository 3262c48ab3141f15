"""The generated C controllers in Python: any law x variant (codegen/controller.py) through its cffi build.

`CController` is generic over the law's contract: the C structs are allocated once and exposed as numpy views
(lengths and element types read from the library), so a step is a few array copies and one call. At the boundary
values are SI (the codec of codegen/codec.py turns them into the C's numbers: floats, or fixed point's int32 at
each field's binary point). `step` has the controller protocol of model/laws.py: (xi, kappa, eta_d or None,
status); `call_raw` takes and returns the C's own numbers, which is what bit-exactness compares.
"""
import numpy as np

from rmc.codegen import controller as codegen

from . import cbuild

NUMPY = {"double": np.float64, "float": np.float32, "int8_t": np.int8, "int32_t": np.int32}


def _view(ffi, cdata, name):
    """numpy view of a field of a cffi struct (no copy); a scalar field is a view of length 1."""
    field = getattr(cdata, name)
    if isinstance(field, (int, float)):
        addr = ffi.addressof(cdata[0], name)
        ctype = ffi.typeof(addr).item
        return np.frombuffer(ffi.buffer(addr, ffi.sizeof(ctype)), dtype=NUMPY[ctype.cname])
    ctype = ffi.typeof(field).item
    return np.frombuffer(ffi.buffer(field, ffi.sizeof(ctype) * len(field)), dtype=NUMPY[ctype.cname])


class CController:
    """One instance of a generated controller: its input, state and output structs and a step on numpy arrays."""

    def __init__(self, ctrl, instrument=False, **state):
        self.ctrl, self.law = ctrl, ctrl.law
        module = cbuild.build(ctrl, instrument)
        self.ffi, self.lib = module.ffi, module.lib
        p = ctrl.prefix
        self._step = getattr(self.lib, f"{p}_step")
        self.inp = self.ffi.new(f"{p}_input *")
        self.state = self.ffi.new(f"{p}_state *")
        self.out = self.ffi.new(f"{p}_output *")
        getattr(self.lib, f"{p}_init")(self.state)
        self.codec = ctrl.codec()
        self.rate = self.law.rate
        self.views = {}
        for kind, struct, fields in (("in", self.inp, self.law.inputs), ("state", self.state, self.law.state),
                                     ("out", self.out, self.law.outputs)):
            for fl in fields:
                self.views[fl.name] = _view(self.ffi, struct, fl.name)
        self.saturations = 0
        for name, value in state.items():
            self.set_state(name, value)

    def length(self, name):
        """An array field's length as the library states it (its _LEN define)."""
        return int(getattr(self.lib, f"{self.ctrl.prefix.upper()}_{name.upper()}_LEN"))

    def set_state(self, name, value):
        if self.law.where(name) != "state":
            raise KeyError(f"{self.law.name} state has no field {name!r}")
        self.views[name][:] = self.codec.encode(name, value)

    def get_state(self, name):
        """A state field in SI (a float for a scalar)."""
        v = self.codec.decode(name, self.views[name])
        return float(v[0]) if not self.law.field(name).size else v

    def state_dict(self):
        return {fl.name: self.get_state(fl.name) for fl in self.law.state}

    def set_raw_state(self, name, raw):
        self.views[name][:] = raw

    def raw_state(self, name):
        return self.views[name].copy()

    def call_raw(self, *inputs):
        """One step in the C's own numbers: (outputs tuple of arrays in contract order, status int)."""
        for fl, x in zip(self.law.inputs, inputs):
            self.views[fl.name][:] = x
        status = int(self._step(self.inp, self.state, self.out))
        return tuple(self.views[fl.name].copy() for fl in self.law.outputs), status

    def step(self, eta, rho_d, rho_dot_d, rho_ddot_d=None):
        """(xi, kappa, eta_d or None, status) in SI, the protocol of model/laws.py."""
        outputs, status = self.call_raw(*self.codec.encode_inputs(eta, rho_d, rho_dot_d, rho_ddot_d))
        if status & self.lib.RMC_STATUS_SATURATED:
            self.saturations += 1
        return (*self.codec.decode_outputs(outputs), status)

    # fixed point, instrumented builds only
    def node_saturations(self, k):
        return getattr(self.lib, f"{self.ctrl.prefix}_node_saturations")(k)

    def node_peak(self, k):
        return getattr(self.lib, f"{self.ctrl.prefix}_node_peak")(k)

    def instrument_reset(self):
        getattr(self.lib, f"{self.ctrl.prefix}_instrument_reset")()


def controller(law, variant, robot, instrument=False, **state):
    """A C controller of law x variant for robot, its state set from SI values (gain, branch, psi_hold, ...)."""
    return CController(codegen.generate(law, variant, robot), instrument, **state)


def for_trajectory(law, variant, robot, trajectory, gain=None, instrument=False, gains=None):
    """The C controller in the state the simulator's reference starts from (rmc.sim.loop.controller_state)."""
    from rmc.sim import loop
    codegen.check(law, variant)
    return controller(law, variant, robot, instrument, **loop.controller_state(law, trajectory, gain, gains))
