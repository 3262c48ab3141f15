"""Golden input/output vectors from the Python reference (model.laws), one text format for every consumer:
pytest (through cffi), the generated example main.c and the firmware checks.

Format: lines starting with '#' are comments (the first names the law and the columns); every other line is one
vector, whitespace-separated numbers printed with %.17g: the input struct's fields, the state before the step,
then the expected output struct's fields, the status word, and the state after the step, all in the order of
codegen.interface. Expected values follow the C contract (docs/c-api.md): when the reference reports the target
unreachable, eta_d is the measured eta (the safe command; the reference's xi and kappa are already zero).

Samples: the reference controller is run along four trajectories (circle, line with a z ramp, figure eight,
start-stop with zero planar speed), fed configurations near the resolved ones so the feedback term works; plus
other IK branches and gains, and targets out of reach. Everything is seeded: the file is deterministic.
"""
import math

import numpy as np

from model import laws, resolve as los

from .interface import LAWS, STATUS

TOOL_DOWN = (math.pi - 0.1, 0.05)  # alpha, beta: tool pointing down, slightly tilted (no exact singular pose)


def trajectory(shape, t):
    """(rho_d, rho_dot_d, rho_ddot_d) of a sample trajectory at time t (exact derivatives)."""
    if shape == "circle":
        w, R = 0.3, 1.5
        p = [R * math.cos(w * t), R * math.sin(w * t), 0.55]
        v = [-R * w * math.sin(w * t), R * w * math.cos(w * t), 0.0]
        a = [-R * w * w * math.cos(w * t), -R * w * w * math.sin(w * t), 0.0]
        g, gd, gdd = 0.2 + 0.1 * math.sin(t), 0.1 * math.cos(t), -0.1 * math.sin(t)
    elif shape == "line":
        p = [0.4 * t, 0.2 * t - 0.5, 0.45 + 0.02 * t]
        v, a = [0.4, 0.2, 0.02], [0.0, 0.0, 0.0]
        g, gd, gdd = -0.3, 0.0, 0.0
    elif shape == "eight":
        w = 0.25
        p = [2.0 * math.sin(w * t), math.sin(2 * w * t), 0.6]
        v = [2.0 * w * math.cos(w * t), 2 * w * math.cos(2 * w * t), 0.0]
        a = [-2.0 * w * w * math.sin(w * t), -4 * w * w * math.sin(2 * w * t), 0.0]
        g, gd, gdd = 0.0, 0.0, 0.0
    elif shape == "start_stop":  # x = 0.5 (1 - cos(pi t / 4)): speed zero at t = 0, 4, 8 (heading held)
        k = math.pi / 4
        p = [0.5 * (1 - math.cos(k * t)), 0.3, 0.5]
        v = [0.5 * k * math.sin(k * t), 0.0, 0.0]
        a = [0.5 * k * k * math.cos(k * t), 0.0, 0.0]
        g, gd, gdd = 0.1, 0.0, 0.0
    else:
        raise ValueError(f"unknown sample trajectory {shape!r}")
    rho = np.array(p + [TOOL_DOWN[0], TOOL_DOWN[1], g])
    return rho, np.array(v + [0.0, 0.0, gd]), np.array(a + [0.0, 0.0, gdd])


SHAPES = ("circle", "line", "eight", "start_stop")


def resolved_cases(rng, feedforward="exact"):
    """(controller, inputs) pairs for the resolved law (feedforward "difference": resolved_fd), in a fixed order.

    The difference feedforward gets two more blocks: a run of consecutive steps at its generation rate (the
    history as the closed loop builds it), and reachable steps after the unreachable ones (history restarted)."""
    fd = feedforward == "difference"

    def controller(**kw):
        return laws.ResolvedController(feedforward=feedforward, **kw)
    for shape in SHAPES:
        ctrl = controller()
        for t in np.arange(0.0, 8.0 + 1e-9, 0.25):
            rho, rd, rdd = trajectory(shape, float(t))
            eta = los.resolve(rho, rd, rdd, psi_hold=ctrl.psi_hold)[0] + rng.normal(0, 0.02, 9)
            yield ctrl, (eta, rho, rd, rdd)
    if fd:
        for shape in ("circle", "eight"):
            ctrl = controller()
            for t in 1.0 + np.arange(12) / laws.DEFAULT_RATE:
                rho, rd, rdd = trajectory(shape, float(t))
                eta = los.resolve(rho, rd, rdd, psi_hold=ctrl.psi_hold)[0] + rng.normal(0, 0.02, 9)
                yield ctrl, (eta, rho, rd, rdd)
    for branch in [(1, -1, 1), (-1, 1, -1), (1, 1, -1)]:  # other branches and gains, state not at 0
        ctrl = controller(branch=branch, k1=2.5, psi_hold=0.4, q6_seed=-0.7)
        for t in np.arange(0.0, 4.0 + 1e-9, 0.5):
            rho, rd, rdd = trajectory("circle", float(t))
            eta = los.resolve(rho, rd, rdd, branch=branch, psi_hold=ctrl.psi_hold)[0] + rng.normal(0, 0.05, 9)
            yield ctrl, (eta, rho, rd, rdd)
    ctrl = controller(psi_hold=1.0)
    if fd:  # some history first, so the unreachable steps below have one to reset
        for t in (0.99, 0.995):
            rho, rd, rdd = trajectory("line", t)
            yield ctrl, (los.resolve(rho, rd, rdd, psi_hold=ctrl.psi_hold)[0], rho, rd, rdd)
    for z in (1.6, -0.5, 2.5):  # out of reach: safe command, state kept
        rho, rd, rdd = trajectory("line", 1.0)
        rho[2] = z
        yield ctrl, (rng.normal(0, 0.5, 9), rho, rd, rdd)
    if fd:  # back in reach: the history starts again
        for t in (1.0, 1.005, 1.01):
            rho, rd, rdd = trajectory("line", t)
            yield ctrl, (los.resolve(rho, rd, rdd, psi_hold=ctrl.psi_hold)[0] + rng.normal(0, 0.02, 9), rho, rd, rdd)


def pinv_cases(rng):
    for shape in SHAPES:
        ctrl = laws.PinvController()
        for t in np.arange(0.0, 8.0 + 1e-9, 0.5):
            rho, rd, rdd = trajectory(shape, float(t))
            eta = los.resolve(rho, rd, rdd)[0] + rng.normal(0, 0.02, 9)
            yield ctrl, (eta, rho, rd, rdd)
    ctrl = laws.PinvController(k2=1.5)
    for t in (1.0, 2.0, 3.0):
        rho, rd, rdd = trajectory("circle", t)
        yield ctrl, (los.resolve(rho, rd, rdd)[0] + rng.normal(0, 0.05, 9), rho, rd, rdd)


def _state(law, ctrl):
    if law.name == "resolved":
        return [ctrl.psi_hold, ctrl.q6_seed, list(ctrl.branch), ctrl.k1]
    if law.name == "resolved_fd":
        return [ctrl.psi_hold, ctrl.q6_seed, list(ctrl.branch), ctrl.k1, ctrl.eta_d_prev, ctrl.d_prev, ctrl.ff_count]
    return [ctrl.k2]


CASES = {"resolved": resolved_cases, "resolved_fd": lambda rng: resolved_cases(rng, "difference"),
         "pinv": pinv_cases}


def rows(law_name):
    """Golden vectors of a law as lists of floats (see the module docstring for the columns)."""
    law = LAWS[law_name]
    rng = np.random.default_rng(20261214)
    cases = CASES[law_name](rng)
    out = []
    for ctrl, inputs in cases:
        inputs = inputs[:len(law.inputs)]
        before = _state(law, ctrl)
        if law_name in laws.RESOLVED_LAWS:
            xi, kappa, eta_d, status = ctrl.step(*inputs)
            if status & STATUS["UNREACHABLE"]:
                eta_d = np.array(inputs[0], dtype=float)
            outputs = [xi, kappa, eta_d]
        else:
            xi, kappa = ctrl.step(*inputs)
            status, outputs = 0, [xi, kappa]
        after = _state(law, ctrl)
        out.append(flatten(list(inputs) + before) + flatten(outputs + [status] + after))
    return out


def flatten(values):
    flat = []
    for v in values:
        flat.extend(float(x) for x in np.ravel(np.asarray(v, dtype=float)))
    return flat


def columns(law):
    """(input columns, expected columns) as (name, size) lists; size 0 is a scalar."""
    ins = [(f.name, f.size) for f in law.inputs] + [(f.name, f.size) for f in law.state]
    outs = [(f.name, f.size) for f in law.outputs] + [("status", 0)] + [(f.name, f.size) for f in law.state]
    return ins, outs


def width(cols):
    return sum(max(n, 1) for _, n in cols)


def text(law_name):
    law = LAWS[law_name]
    ins, outs = columns(law)
    head = [f"# rmc golden vectors: law {law_name}, {width(ins)} input and {width(outs)} expected columns",
            "# inputs: " + " ".join(f"{n}[{s}]" if s else n for n, s in ins),
            "# expected: " + " ".join(f"{n}[{s}]" if s else n for n, s in outs)]
    body = [" ".join(f"{x:.17g}" for x in r) for r in rows(law_name)]
    return "\n".join(head + body) + "\n"


def parse(content):
    """(law name, inputs array, expected array) of a golden file's text."""
    lines = content.splitlines()
    first = lines[0].split()
    if not lines[0].startswith("# rmc golden vectors") or "law" not in first:
        raise ValueError("not an rmc golden vector file (first line)")
    law_name = first[first.index("law") + 1].rstrip(",")
    ins, outs = columns(LAWS[law_name])
    data = np.array([[float(x) for x in ln.split()] for ln in lines if ln.strip() and not ln.startswith("#")])
    if data.shape[1] != width(ins) + width(outs):
        raise ValueError(f"golden vectors have {data.shape[1]} columns, law {law_name} needs {width(ins) + width(outs)}")
    return law_name, data[:, :width(ins)], data[:, width(ins):]


def split(cols, row):
    """Split one row into a {name: array or float} dict along cols."""
    out, k = {}, 0
    for name, n in cols:
        out[name] = row[k:k + max(n, 1)] if n else row[k]
        k += max(n, 1)
    return out


def tolerance_ratio(spec, got, want, tol):
    """Largest |got - want| / (atol + rtol |want|) over the outputs and next state of one golden vector.

    got, want: {field name: values}; angle elements are compared on the circle. <= 1 means within tolerance.
    """
    fields = {f.name: f for f in spec.inputs + spec.state + spec.outputs}
    worst = 0.0
    for name in [f.name for f in spec.outputs] + [f.name for f in spec.state]:
        g = np.atleast_1d(np.asarray(got[name], dtype=float))
        w = np.atleast_1d(np.asarray(want[name], dtype=float))
        d = np.abs(g - w)
        ang = list(fields[name].angles)
        d[ang] = d[ang] % (2 * np.pi)
        d[ang] = np.minimum(d[ang], 2 * np.pi - d[ang])
        worst = max(worst, float(np.max(d / (tol.atol + tol.rtol * np.abs(w)))))
    return worst
