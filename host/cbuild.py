"""Build a generated controller (codegen/controller.py) into a Python extension module with cffi in API mode.

The cffi declarations are written from the law's contract (model/contract.py) with every array length and constant
left as `...`, so cffi reads the real values from the compiled header. Builds go to the cache directory
(rmc/files.py: $RMC_CACHE_DIR, $XDG_CACHE_HOME/rmc or ~/.cache/rmc), keyed by a hash of everything that goes into
them, so a rerun with unchanged sources imports the existing library instead of compiling again.
"""
import hashlib
import importlib.util
import os
import pathlib
import shutil
import sys
import tempfile

from rmc.files import cache_dir
from rmc.model.contract import STATUS_BITS
from rmc.codegen.cheader import ctype

HOST_CFLAGS = ("-O2", "-ffp-contract=off")  # no FMA contraction: the double build matches CasADi's evaluation


def cdef(ctrl, instrument=False):
    """cffi declarations of one controller (docs/c-api.md)."""
    law, p = ctrl.law, ctrl.prefix
    P = p.upper()
    lines = [f"#define RMC_STATUS_{name} ..." for name, _, _ in STATUS_BITS]
    lines += [f"#define {P}_{fl.name.upper()}_LEN ..." for fl in law.inputs + law.state + law.outputs if fl.size]
    lines += [f"#define {P}_{name.upper()}_FRAC_BITS ..." for name in (ctrl.formats or {})]
    lines.append(f"typedef {ctrl.variant.ctype} {p}_real;")
    for kind, fields in (("input", law.inputs), ("state", law.state), ("output", law.outputs)):
        lines.append("typedef struct {")
        lines += [f"    {ctype(fl, p + '_real')} {fl.name}{'[...]' if fl.size else ''};" for fl in fields]
        lines.append(f"}} {p}_{kind};")
    lines.append(f"void {p}_init({p}_state *s);")
    lines.append(f"uint32_t {p}_step(const {p}_input *in, {p}_state *s, {p}_output *out);")
    if instrument:
        lines += [f"uint32_t {p}_node_saturations(uint32_t node);", f"int32_t {p}_node_peak(uint32_t node);",
                  f"void {p}_instrument_reset(void);"]
    return "\n".join(lines) + "\n"


def build(ctrl, instrument=False, cflags=HOST_CFLAGS, verbose=False, extra_files=None, extra_cdef="", tag="",
          include=None):
    """Compile the controller's files into an extension module and import it; returns the module (.ffi, .lib).
    instrument: -DRMC_FX_INSTRUMENT (fixed point: per-node saturation counts and peaks). extra_files ({name: text},
    the .c among them compiled too) and extra_cdef: host code built beside the controller (the closed loop of
    host/closedloop.py), `tag` naming the module, `include` the header the module's wrapper includes (default the
    controller's)."""
    import cffi

    flags = tuple(cflags) + (("-DRMC_FX_INSTRUMENT",) if instrument else ())
    decls = cdef(ctrl, instrument) + extra_cdef
    files = {**ctrl.files, **(extra_files or {})}
    key = hashlib.sha256()
    for name in sorted(files):
        key.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    key.update(decls.encode() + repr(flags).encode() + repr(include).encode() + sys.version.encode()
               + cffi.__version__.encode())
    module = f"_{ctrl.prefix}{tag}_{key.hexdigest()[:12]}"
    if module in sys.modules:
        return sys.modules[module]
    root = cache_dir("cffi")
    final = root / module
    if not final.is_dir():
        work = pathlib.Path(tempfile.mkdtemp(prefix=module + ".", dir=root))
        try:
            for name, text in files.items():
                (work / name).write_text(text)
            ffi = cffi.FFI()
            ffi.cdef(decls)
            sources = sorted(n for n in files if n.endswith(".c"))
            ffi.set_source(module, f'#include "{include or ctrl.header}"', sources=[str(work / n) for n in sources],
                           include_dirs=[str(work)], extra_compile_args=list(flags), libraries=["m"])
            ffi.compile(tmpdir=str(work), verbose=verbose)
            try:
                os.rename(work, final)  # atomic: a concurrent or interrupted build never leaves a half library
            except OSError:
                if not final.is_dir():
                    raise
        finally:
            if work.exists():
                shutil.rmtree(work, ignore_errors=True)
    lib = next(p for p in final.iterdir() if p.name.startswith(module) and p.suffix in (".so", ".pyd"))
    spec = importlib.util.spec_from_file_location(module, lib)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    sys.modules[module] = mod
    return mod
