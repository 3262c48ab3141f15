"""The architecture from the source: imports point down (model -> codegen | sim -> host | firmware, the CLI on
top), no import cycles, no production code reads tests/, and the law registry (model/contract.py) covers every
consumer: each law x variant is generated, built, stepped, described in golden vectors, a folder, a fuzz harness
and a firmware layout, from the one description."""
import ast
import pathlib

import numpy as np
import pytest

from conftest import JR2, ROOT
from rmc.model import contract

PACKAGES = {"rmc.model": "model", "rmc.codegen": "codegen", "rmc.sim": "sim", "rmc.host": "host",
            "rmc.firmware": "firmware"}
# what each layer may import (besides itself); rmc.files and rmc (its __version__) are the bottom of everything
ALLOWED = {"rmc.model": set(), "rmc.codegen": {"rmc.model"}, "rmc.sim": {"rmc.model"},
           "rmc.host": {"rmc.model", "rmc.codegen", "rmc.sim"}, "rmc.firmware": {"rmc.model", "rmc.codegen", "rmc.sim"}}
BASE = {"rmc.files", "rmc"}


def modules():
    """module name -> source path of every production module."""
    out = {}
    for pkg, folder in PACKAGES.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out[".".join([pkg] + parts)] = path
    for path in sorted((ROOT / "rmc").glob("*.py")):
        out["rmc" if path.stem == "__init__" else f"rmc.{path.stem}"] = path
    return out


def imports(name, path):
    """Absolute names of the rmc modules `name` imports (relative imports resolved)."""
    tree = ast.parse(path.read_text())
    package = name if path.stem == "__init__" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] in ("rmc", "bench", "tests", "conftest")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                mod = f"{base}.{node.module}" if node.module else base
            else:
                mod = node.module or ""
            if mod.split(".")[0] in ("rmc", "bench", "tests", "conftest"):
                found.add(mod)
                found |= {f"{mod}.{a.name}" for a in node.names}
    return found


def layer(module):
    if module in BASE or module.startswith("rmc.files"):
        return "base"
    for pkg in PACKAGES:
        if module == pkg or module.startswith(pkg + "."):
            return pkg
    return "cli"


def test_imports_point_down():
    mods = modules()
    bad = []
    for name, path in mods.items():
        own = layer(name)
        for target in imports(name, path):
            if target.split(".")[0] in ("bench", "tests", "conftest"):
                bad.append(f"{name} imports {target} (not production code)")
                continue
            if target not in mods and target.rsplit(".", 1)[0] in mods:
                target = target.rsplit(".", 1)[0]  # `from pkg import name` of a function, not a module
            if target not in mods:
                continue
            other = layer(target)
            if other in ("base", own) or own == "cli":
                continue
            if own == "base" or other == "cli" or other not in ALLOWED[own]:
                bad.append(f"{name} ({own}) imports {target} ({other})")
    assert not bad, "\n".join(bad)


def test_the_rule_can_fail(tmp_path):
    """The import walk finds an upward import in a made-up module."""
    fake = tmp_path / "fake_layer.py"
    fake.write_text("from rmc.host import sil\nfrom ..codegen import golden\n")
    found = imports("rmc.model.fake_layer", fake)
    assert "rmc.host.sil" in found and "rmc.codegen.golden" in found
    assert layer("rmc.host.sil") not in ALLOWED["rmc.model"]


def test_no_import_cycles():
    mods = modules()
    graph = {}
    for name, path in mods.items():
        deps = set()
        for target in imports(name, path):
            if target not in mods and target.rsplit(".", 1)[0] in mods:
                target = target.rsplit(".", 1)[0]
            if target in mods and target != name and not (name.startswith(target + ".") or target == "rmc"):
                deps.add(target)
        graph[name] = deps
    state, stack = {}, []

    def visit(n):
        state[n] = "open"
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == "open":
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(m):] + [m]))
            if m not in state:
                visit(m)
        stack.pop()
        state[n] = "done"
    for n in sorted(graph):
        if n not in state:
            visit(n)


def test_no_production_code_reads_tests():
    for name, path in modules().items():
        text = path.read_text()
        assert '"tests"' not in text and "'tests'" not in text and "tests/fixtures" not in text, name


@pytest.mark.parametrize("law", list(contract.LAWS))
def test_every_law_is_described_completely(law):
    """bind_in covers the Function's inputs, bind_out names Function outputs and contract fields, every state field
    has an initial value, every output a safe value, every input and state field a domain of the right size."""
    spec = contract.law(law)
    f = spec.function(JR2)
    assert sorted(spec.bind_in) == sorted(f.name_in(i) for i in range(f.n_in()))
    assert set(spec.bind_in.values()) <= {fl.name for fl in spec.inputs + spec.state}
    outs = {f.name_out(i) for i in range(f.n_out())}
    assert set(spec.bind_out) <= outs
    for target in spec.bind_out.values():
        if target[0] in ("out", "next"):
            assert spec.where(target[1]) == {"out": "out", "next": "state"}[target[0]], target
    assert set(spec.defaults) == {fl.name for fl in spec.state}
    assert set(spec.safe) == {fl.name for fl in spec.outputs}
    assert all(spec.where(name) for name in spec.limited)
    for fl in spec.inputs + spec.state:
        assert len(fl.intervals(JR2)) == fl.length and all(lo <= hi for lo, hi in fl.intervals(JR2))
        assert len(fl.units) == fl.length, fl.name


@pytest.mark.parametrize("law,v", [(law, v) for law in contract.C_LAWS for v in contract.law(law).variants])
def test_the_registry_covers_every_consumer(law, v):
    """One law x variant through every consumer, each derived from the description: C files, cffi build and step,
    golden vectors, the generated folder, the fuzz harness, the firmware's layout and loop."""
    from rmc.codegen import controller, folder, golden
    from rmc.firmware import sources
    from rmc.host import ccontroller, closedloop, fuzz
    spec = contract.law(law)
    ctrl = controller.generate(law, v, JR2)
    names = [fl.name for fl in spec.inputs + spec.state + spec.outputs]
    header = ctrl.files[ctrl.header]
    assert all(f" {n}" in header for n in names)
    c = ccontroller.CController(ctrl)
    _, X, Y = golden.parse(golden.text(spec, JR2))
    ins, outs = golden.columns(spec)
    x = golden.split(ins, X[0])
    xi, kappa, eta_d, status = c.step(*[x[f.name] for f in spec.inputs])
    assert status == int(golden.split(outs, Y[0])["status"]) and np.all(np.isfinite(kappa))
    files = folder.files(ctrl)
    assert {f"rmc_example_{law}_{v}.c", f"{ctrl.prefix}.cmake", f"{ctrl.prefix}_README.md"} <= set(files)
    assert all(n in files[f"{ctrl.prefix}_README.md"] for n in names)
    harness = fuzz.harness(ctrl)
    assert all(f".{n}" in harness for n in names)
    fw = sources.files(spec, ctrl.prefix)
    assert all(f"offsetof(rmc_fw_{k}, {fl.name})" in fw["rmc_fw_layout.c"] for k, fl in sources.layout_fields(spec))
    assert all(f"rmc_board_read_{fl.name}" in fw["rmc_fw_loop.c"] for fl in spec.inputs)
    loop_header = closedloop.config_header(ctrl)
    assert all(f"(IN_).{fl.name}[i_]" in loop_header for fl in spec.inputs)
