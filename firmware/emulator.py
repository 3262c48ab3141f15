"""Run functions of a Cortex-M ELF in the unicorn engine: Thumb, M-profile. Unicorn's Cortex-M0 model does
not refuse ARMv7-M instructions, so every executed block of an M0+ run is checked to be ARMv6-M when priced.

A call sets r0-r3, SP at the top of RAM and LR at a stub address, runs to the stub, and returns r0/r1 with
the executed instruction count, the estimated cycles (firmware/timing.py, priced per basic block) and the
stack depth measured by painting the stack before the call and finding the lowest word that changed.
"""
import bisect
from collections import Counter
from dataclasses import dataclass, field

from elftools.elf.elffile import ELFFile
from unicorn import Uc, UcError, UC_ARCH_ARM, UC_MODE_THUMB, UC_MODE_MCLASS, UC_HOOK_BLOCK
from unicorn import arm_const as R

from . import timing
from .toolchain import cpu as cpu_by_name

UC_MODELS = {"cortex-m0plus": R.UC_CPU_ARM_CORTEX_M0, "cortex-m3": R.UC_CPU_ARM_CORTEX_M3,
             "cortex-m4f": R.UC_CPU_ARM_CORTEX_M4}
STUB = 0x10000000          # return address of every call: emulation stops when the PC reaches it
SCRATCH = 0x60000000       # host-owned memory for the arguments the caller passes by pointer
SCRATCH_BYTES = 0x10000
SCS = 0xE000E000          # system control space page (CPACR at 0xE000ED88)
CPACR = 0xE000ED88
PAINT = 0xA5
PAGE = 0x1000
ARG_REGS = (R.UC_ARM_REG_R0, R.UC_ARM_REG_R1, R.UC_ARM_REG_R2, R.UC_ARM_REG_R3)


class EmulationError(RuntimeError):
    pass


@dataclass
class Run:
    r0: int
    r1: int
    instructions: int
    cycles: int
    stack_bytes: int
    classes: dict = field(default_factory=dict)
    branches_taken: int = 0
    functions: dict = field(default_factory=dict)  # function symbol -> cycles spent in its own blocks
    calls: dict = field(default_factory=dict)      # function symbol -> times its entry block ran


def _round_up(n):
    return (n + PAGE - 1) // PAGE * PAGE


class Emulator:
    def __init__(self, elf_path, cpu_name, stack_window=16 * 1024):
        self.cpu = cpu_by_name(cpu_name)
        self.timer = timing.BlockTimer(self.cpu.name)
        with open(elf_path, "rb") as fh:
            elf = ELFFile(fh)
            self.symbols = {s.name: (s["st_value"], s["st_size"]) for s in elf.get_section_by_name(".symtab").iter_symbols()
                            if s.name}
            segments = [(seg["p_vaddr"], seg["p_paddr"], seg.data(), seg["p_memsz"])
                        for seg in elf.iter_segments() if seg["p_type"] == "PT_LOAD"]
        uc = self.uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
        uc.ctl_set_cpu_model(UC_MODELS[self.cpu.name])
        uc.mem_map(self.cpu.flash_origin, _round_up(self.cpu.flash_bytes))
        uc.mem_map(self.cpu.ram_origin, _round_up(self.cpu.ram_bytes))
        uc.mem_map(STUB, PAGE)
        uc.mem_write(STUB, b"\xfe\xe7")  # b . (never executed: emulation stops on arrival)
        uc.mem_map(SCRATCH, SCRATCH_BYTES)
        uc.mem_map(SCS, PAGE)  # system control space as plain memory: the reset handler's CPACR write lands here
        for vaddr, paddr, data, memsz in segments:
            uc.mem_write(vaddr, data)
            if paddr != vaddr:  # .data: its initial values also sit in flash, where the reset handler copies from
                uc.mem_write(paddr, data)
        if self.cpu.has_fpu:
            uc.reg_write(R.UC_ARM_REG_FPEXC, 1 << 30)  # FPU on, as the reset handler's CPACR write does on silicon
        self._funcs = sorted((v & ~1, n) for n, (v, size) in self.symbols.items() if v & 1 and size)
        self._func_starts = [a for a, _ in self._funcs]
        self._entry = dict(self._funcs)
        self.stack_top = self.cpu.ram_origin + self.cpu.ram_bytes
        bss_end = self.symbols.get("_ebss", (self.cpu.ram_origin, 0))[0]
        self.stack_bottom = max(bss_end, self.stack_top - stack_window)
        self._trace = []
        self._hook = None

    def _on_block(self, uc, address, size, _):
        self._trace.append((address, size))

    def function_at(self, addr):
        k = bisect.bisect_right(self._func_starts, addr) - 1
        return self._funcs[k][1] if k >= 0 else "?"

    def address(self, name):
        try:
            return self.symbols[name][0]
        except KeyError:
            raise EmulationError(f"symbol {name} not in the image") from None

    def read(self, addr, n):
        return bytes(self.uc.mem_read(addr, n))

    def write(self, addr, data):
        self.uc.mem_write(addr, bytes(data))

    def call(self, function, *args, timeout_s=60.0, price=True):
        """Call a function (symbol name or Thumb address) with up to four integer arguments."""
        entry = self.address(function) if isinstance(function, str) else function
        uc = self.uc
        for reg, value in zip(ARG_REGS, args):
            uc.reg_write(reg, value & 0xFFFFFFFF)
        depth = self.stack_top - self.stack_bottom
        uc.mem_write(self.stack_bottom, bytes([PAINT]) * depth)
        uc.reg_write(R.UC_ARM_REG_SP, self.stack_top)
        uc.reg_write(R.UC_ARM_REG_LR, STUB | 1)
        self._trace = []
        if price and self._hook is None:  # the block hook costs a Python call per block: only when pricing
            # blocks translated while unhooked are cached without the hook and would run unseen: flush them
            uc.ctl_flush_tb()
            self._hook = uc.hook_add(UC_HOOK_BLOCK, self._on_block)
        elif not price and self._hook is not None:
            uc.hook_del(self._hook)
            self._hook = None
        try:
            uc.emu_start(entry | 1, STUB, timeout=int(timeout_s * 1e6))
        except UcError as e:
            pc = uc.reg_read(R.UC_ARM_REG_PC)
            raise EmulationError(f"{function}: {e} at pc={pc:#x}") from None
        pc = uc.reg_read(R.UC_ARM_REG_PC)
        if pc != STUB:
            raise EmulationError(f"{function} did not return within {timeout_s} s (pc={pc:#x})")
        stack = bytes(uc.mem_read(self.stack_bottom, depth))
        used = depth - next((k for k, b in enumerate(stack) if b != PAINT), depth)
        if used >= depth:
            raise EmulationError(f"{function} used the whole {depth}-byte stack window")
        run = Run(uc.reg_read(R.UC_ARM_REG_R0), uc.reg_read(R.UC_ARM_REG_R1), 0, 0, used)
        if price:
            self._price(run)
        return run

    def _price(self, run):
        """Instructions and cycles of the last call, from its block trace."""
        counts = Counter(self._trace)
        try:
            blocks = {key: self.timer.block(self.read(*key), key[0]) for key in counts}
        except timing.NotInArchitecture as e:
            raise EmulationError(f"{self.cpu.name}: {e}") from None
        cycles = instructions = taken = 0
        classes, functions, calls = Counter(), Counter(), Counter()
        for key, n in counts.items():
            b = blocks[key]
            if key[0] in self._entry:
                calls[self._entry[key[0]]] += n
            cycles += n * b.cycles
            functions[self.function_at(key[0])] += n * b.cycles
            instructions += n * b.n
            for k, c in b.classes.items():
                classes[k] += n * c
        # a block whose last instruction can branch costs `taken` when the next block is not its fall-through
        trace = self._trace
        nxt = trace[1:] + [(STUB, 0)]
        for (addr, size), (next_addr, _) in zip(trace, nxt):
            b = blocks[(addr, size)]
            if b.taken is not None and next_addr != addr + size:
                cycles += b.taken - b.cycles
                functions[self.function_at(addr)] += b.taken - b.cycles
                taken += 1
        run.cycles, run.instructions, run.classes, run.branches_taken = cycles, instructions, dict(classes), taken
        run.functions, run.calls = dict(functions), dict(calls)
        return run

