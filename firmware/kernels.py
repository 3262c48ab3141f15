"""The runtime kernels (codegen/kernels.py) on the emulated Cortex-M: one image per CPU and optimisation holding
every kernel and its test shim, the kernels' integers on given inputs (bit-exactness against the host build,
tests/test_kernels.py) and their estimated cycles (firmware/timing.py).

    python -m rmc.firmware.kernels     prints every kernel's (min, max) cycles and stack bytes on the M0+ and M3
"""
from functools import lru_cache

import numpy as np

from rmc.codegen import kernels, runtime
from rmc.files import write_atomic

from . import toolchain as tc
from .emulator import Emulator, SCRATCH

CHUNK = 2048                      # shim calls per emulator call: inputs and outputs fit the scratch memory
OUT_AT = SCRATCH + 0x6000         # the shim's outputs (inputs at SCRATCH)


def image(cpu_name, opt=tc.OPT):
    """The ELF of every runtime file and the kernels' shims for one CPU (build products in the cache)."""
    target = tc.cpu(cpu_name)
    out = tc.build_dir("kernels", cpu_name, opt.lstrip("-"))
    files = runtime.all_files()
    files["rmc_kt_shims.c"] = kernels.shims_source()
    for name, text in files.items():
        path = out / name
        if not path.exists() or path.read_text() != text:
            write_atomic(path, text)
    objs = [tc.compile_c(target, out / n, out / (n[:-2] + ".o"), includes=[out], opt=opt)
            for n in sorted(files) if n.endswith(".c")]
    keep = [f"rmc_kt_{k.short}" for k in kernels.KERNELS] + [entry(k) for k in kernels.KERNELS]
    return tc.link(target, objs, out / "kernels.elf", entry=keep[0], keep=keep, libs=("-lgcc",))


def entry(k):
    """The symbol a cycle count calls: the kernel, or the wrapper of an inline one."""
    return f"rmc_kt_call_{k.short}" if k.inline else k.name


@lru_cache(maxsize=None)
def emulator(cpu_name, opt=tc.OPT):
    return Emulator(image(cpu_name, opt), cpu_name)


def run(cpu_name, k, words, opt=tc.OPT):
    """Output words ((m, OUT_WORDS) uint32) of kernel k on the emulated CPU for input words ((m, IN_WORDS))."""
    em = emulator(cpu_name, opt)
    words = np.ascontiguousarray(words, dtype="<u4")
    out = []
    for i in range(0, len(words), CHUNK):
        part = words[i:i + CHUNK]
        em.write(SCRATCH, part.tobytes())
        em.call(f"rmc_kt_{k.short}", SCRATCH, OUT_AT, len(part), price=False)
        out.append(np.frombuffer(em.read(OUT_AT, part.size * 4), dtype="<u4").reshape(-1, kernels.OUT_WORDS))
    return np.concatenate(out) if out else np.zeros((0, kernels.OUT_WORDS), dtype=np.uint32)


def _registers(k, row):
    """The call's register arguments: input words in order, pointer parameters to scratch words."""
    regs, word, ptr = [], 0, SCRATCH
    for ctype, _ in k.params:
        if ctype.endswith("*"):
            regs.append(ptr)
            ptr += 4
        else:
            regs.append(int(row[word]))
            word += 1
    return regs


def cycles(cpu_name, k, words, opt=tc.OPT):
    """Per input row: (estimated cycles, stack bytes) of one call of k from its entry to its return."""
    em = emulator(cpu_name, opt)
    out = []
    for row in np.asarray(words, dtype=np.uint32):
        em.write(SCRATCH, bytes(16))
        r = em.call(entry(k), *_registers(k, row))
        out.append((r.cycles, r.stack_bytes))
    return out


def measure(k, n=kernels.CYCLE_SAMPLES, cpus=kernels.CPUS, opt=tc.OPT):
    """{cpu: {"min", "mean", "max", "stack_bytes"}} over sample_inputs(k, n)."""
    rows = kernels.sample_inputs(k, n)
    res = {}
    for cpu in cpus:
        c = cycles(cpu, k, rows, opt)
        cyc = [x for x, _ in c]
        res[cpu] = {"min": min(cyc), "mean": round(float(np.mean(cyc)), 1), "max": max(cyc),
                    "stack_bytes": max(s for _, s in c)}
    return res


def function_bytes(k, cpu_name="cortex-m0plus", opt=tc.OPT):
    """Code bytes of k's own symbol (its tables and callees not included)."""
    return emulator(cpu_name, opt).symbols[entry(k)][1]


if __name__ == "__main__":
    for k in kernels.KERNELS:
        m = measure(k)
        print(f"{k.name:24s} " + "  ".join(f"{cpu}: ({v['min']}, {v['max']}) mean {v['mean']} stack {v['stack_bytes']}"
                                            for cpu, v in m.items()))
