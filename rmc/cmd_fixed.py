"""`rmc codegen --variant fixed [--law resolved|resolved_fd] --out DIR` (dispatched from rmc/cmd_codegen.py): writes
rmc_<law>_fx.c/.h."""
import os
import pathlib

from .cli import UsageError

FIXED_NAMES = ("fixed", "fx")
FIXED_LAWS = ("resolved", "resolved_fd")  # = codegen.fixed.LAWS (a test checks), without importing the generator


def write_fixed(out, law="resolved"):
    """Write the generated sources of law into out (temp file then rename); returns their paths."""
    from codegen import fixed
    files = fixed.generate(law=law)
    out = pathlib.Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        paths = []
        for name, text in files.items():
            p = out / name
            tmp = p.with_name(p.name + ".tmp")
            tmp.write_text(text)
            os.replace(tmp, p)
            paths.append(p)
    except OSError as e:
        raise UsageError(f"argument --out: cannot write {out}: {e.strerror or e}") from None
    return paths


def result(paths, law="resolved"):
    from codegen import fixed
    return {"law": law, "variant": "fx", "files": [str(p) for p in paths],
            "runtime": [str(pathlib.Path(fixed.RUNTIME_DIR) / n) for n in ("rmc_fx_runtime.c", "rmc_fx_runtime.h")],
            "frac_bits": fixed.formats(law)}
