"""Host build of the fixed-point controller (cffi, API mode, out of line, under build/) and a numpy wrapper.

The C is generated into the build directory and compiled together with the one runtime source tree
(codegen/runtime); nothing is copied. `instrument=True` defines RMC_FX_INSTRUMENT (per-node saturation counts).
"""
import os
import pathlib

import numpy as np

from codegen import fixed
from model import laws

ROOT = pathlib.Path(__file__).resolve().parents[1]
BUILD = ROOT / "build" / "host_fx"
STATUS = dict(fixed.STATUS)


def write_sources(out_dir, law="resolved"):
    """Generate rmc_<law>_fx.c/.h into out_dir (temp file then rename); returns their paths."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in fixed.generate(law=law).items():
        p = out_dir / name
        if not p.exists() or p.read_text() != text:
            tmp = p.with_suffix(p.suffix + ".tmp")
            tmp.write_text(text)
            os.replace(tmp, p)
        paths.append(p)
    return paths


def build(instrument=False, law="resolved"):
    """Compile (cached by content) and import the controller of law through host.cbuild; returns (ffi, lib)."""
    from codegen.interface import LAWS

    from . import cbuild
    runtime = pathlib.Path(fixed.RUNTIME_DIR)
    prefix = fixed.prefix(law)
    defines = [f"{prefix.upper()}_{name.upper()}_FRAC_BITS" for name in fixed.formats(law)]
    cdef = cbuild.cdef_for(LAWS[law], prefix, "int32_t", defines)
    if instrument:
        cdef += (f"uint32_t {prefix}_node_saturations(uint32_t node);\nint32_t {prefix}_node_peak(uint32_t node);\n"
                 f"void {prefix}_instrument_reset(void);\n")
    flags = cbuild.HOST_CFLAGS + (("-DRMC_FX_INSTRUMENT",) if instrument else ())
    mod = cbuild.build(prefix, fixed.generate(law=law), cdef, BUILD, flags, sources=[runtime / "rmc_fx_runtime.c"],
                       include_dirs=[runtime])
    return mod.ffi, mod.lib


class FxController:
    """The generated fixed-point step with SI numpy arrays at the boundary (quantised by the header's scalings).
    law "resolved_fd": the difference feedforward, for the control rate laws.DEFAULT_RATE (host.sim checks it);
    its history lives in the C state (reset to none by the C on a safe command), like laws.ResolvedController's."""

    def __init__(self, branch=None, k1=None, psi_hold=0.0, q6_seed=0.0, instrument=False, law="resolved"):
        self.law, self.prefix = law, fixed.prefix(law)
        if fixed.history(law):
            self.feedforward, self.rate = "difference", laws.DEFAULT_RATE
        self.ffi, self.lib = build(instrument, law)
        up = self.prefix.upper()
        self.fr = {name: int(getattr(self.lib, f"{up}_{name.upper()}_FRAC_BITS")) for name in fixed.formats(law)}
        self._step = getattr(self.lib, f"{self.prefix}_step")
        self.state = self.ffi.new(f"{self.prefix}_state *")
        getattr(self.lib, f"{self.prefix}_init")(self.state)
        if branch is not None:
            for i, b in enumerate(branch):
                self.state.branch[i] = int(b)
        if k1 is not None:
            self.state.k1 = self.q(k1, "k1")
        self.state.psi_hold = self.q(psi_hold, "psi_hold")
        self.state.q6_seed = self.q(q6_seed, "q6_seed")
        self.inp = self.ffi.new(f"{self.prefix}_input *")
        self.out = self.ffi.new(f"{self.prefix}_output *")
        self.saturations = 0

    def q(self, v, field):
        """SI value(s) -> int32 at the field's scaling (rounded, clipped to int32)."""
        x = np.clip(np.rint(np.asarray(v, dtype=float) * 2.0 ** self.fr[field]), -2 ** 31, 2 ** 31 - 1)
        return x.astype(np.int64).tolist() if x.ndim else int(x)

    def step(self, eta, rho_d, rho_dot_d, rho_ddot_d):
        """(xi[9], kappa[10], eta_d[9], status) in SI."""
        for field, v in (("eta", eta), ("rho_d", rho_d), ("rho_dot_d", rho_dot_d), ("rho_ddot_d", rho_ddot_d)):
            getattr(self.inp, field)[0:len(v)] = self.q(v, field)
        status = int(self._step(self.inp, self.state, self.out))
        if status & STATUS["RMC_STATUS_SATURATED"]:
            self.saturations += 1
        get = lambda f, n: np.array(list(getattr(self.out, f)[0:n]), dtype=float) / 2.0 ** self.fr[f]  # noqa: E731
        return get("xi", 9), get("kappa", 10), get("eta_d", 9), status

    def load_sample(self, inputs, i):
        """Set the state from sample i of a range-analysis batch (codegen.ranges.sample_inputs: one array per
        Function input, state fields from the fifth on, in the law's input order)."""
        from codegen import domain as D
        names = list(D.input_fields(self.law))
        for name in names[4:]:
            x = inputs[names.index(name)][i]
            if name == "branch":
                for j in range(3):
                    self.state.branch[j] = int(x[j])
            elif len(x) > 1:
                getattr(self.state, name)[0:len(x)] = self.q(x, name)
            else:
                setattr(self.state, name, self.q(x[0], name))

    def node_saturations(self, k):
        return getattr(self.lib, f"{self.prefix}_node_saturations")(k)

    def node_peak(self, k):
        return getattr(self.lib, f"{self.prefix}_node_peak")(k)

    def instrument_reset(self):
        getattr(self.lib, f"{self.prefix}_instrument_reset")()

    @property
    def psi_hold(self):
        return self.state.psi_hold / 2.0 ** self.fr["psi_hold"]

    @property
    def ff_count(self):
        return int(self.state.ff_count)

    def history(self):
        """(eta_d_prev[9], d_prev[9]) in SI (resolved_fd)."""
        get = lambda f: np.array(list(getattr(self.state, f)[0:9]), dtype=float) / 2.0 ** self.fr[f]  # noqa: E731
        return get("eta_d_prev"), get("d_prev")
