"""The generated controllers through cffi: golden vectors, dimensions from the library, status bits, safe command."""
import dataclasses
import math

import numpy as np
import pytest

from conftest import JR2
from rmc.codegen import controller, golden
from rmc.host import ccontroller
from rmc.model import contract, kinematics, laws, resolve as los
from rmc.model.contract import STATUS

ALL = [(law, v) for law in contract.C_LAWS for v in contract.law(law).variants]
FLOAT = [(law, v) for law, v in ALL if v != "fx"]
RESOLVED = [(law, v) for law, v in FLOAT if law != "pinv"]

# Not reached (reported, bound not loosened): the difference feedforward multiplies the absolute float rounding of
# eta_d by 1.5 * rate = 300, and kappa takes up to 33 times that through the wheel allocation. Rounding the exact
# eta_d to float, and nothing else, already puts kappa beyond the f32 tolerance
# (test_resolved_fd_f32_kappa_tolerance_is_below_the_float_floor), so no float step can pass; xi misses too, by
# q5's float error (up to 1.6e-6 rad: acos((p_x s1 - p_y c1 - d4) / d6) amplifies q1's rounding 5.5 / |sin q5|
# times). eta_d, the state and the status are within it (test_resolved_fd_f32_golden_apart_from_the_rates).
FD_F32_RATES = pytest.mark.xfail(strict=True, reason="resolved_fd f32: xi, kappa beyond the f32 golden tolerance "
                                                     "(below the float floor for kappa)")
GOLDEN_CASES = [pytest.param(law, v, marks=FD_F32_RATES) if (law, v) == ("resolved_fd", "f32") else (law, v)
                for law, v in ALL]


def make(law, v, **state):
    return ccontroller.controller(law, v, JR2, **state)


def golden_worst(law_name, v, fields=None):
    """Largest element / tolerance over the golden vectors of a law (every status must match exactly); fields:
    the output fields to compare (default all)."""
    ctrl = controller.generate(law_name, v, JR2)
    law = ctrl.law
    _, X, Y = golden.parse(golden.text(law, JR2))
    ins, outs = golden.columns(law)
    spec = dataclasses.replace(law, outputs=tuple(f for f in law.outputs if fields is None or f.name in fields))
    worst = 0.0
    for x, y in zip(X, Y):
        c = ccontroller.CController(ctrl)
        xin, want = golden.split(ins, x), golden.split(outs, y)
        for fl in law.state:
            c.set_state(fl.name, xin[fl.name])
        xi, kappa, eta_d, status = c.step(*[xin[f.name] for f in law.inputs])
        assert status == int(want["status"]), (hex(status), hex(int(want["status"])))
        got = {"xi": xi, "kappa": kappa, "eta_d": eta_d, **c.state_dict()}
        worst = max(worst, golden.tolerance_ratio(spec, got, want, ctrl.tolerance()))
    return worst, len(X)


@pytest.mark.parametrize("law,v", GOLDEN_CASES)
def test_golden_vectors_through_cffi(law, v):
    worst, n = golden_worst(law, v)
    print(f"{law} {v}: {n} vectors, worst element at {worst:.3g} of the tolerance")
    assert n >= 70 and worst <= 1.0, f"worst element at {worst:.3g} of the {v} tolerance"


def test_golden_vectors_cover_every_path_of_the_contract():
    """The golden vectors hold normal steps and each of the contract's paths: held heading, unreachable, the
    command limit, out of domain, bad state."""
    for law in contract.C_LAWS:
        spec = contract.law(law)
        _, X, Y = golden.parse(golden.text(spec, JR2))
        ins, outs = golden.columns(spec)
        seen = {int(golden.split(outs, y)["status"]) for y in Y}
        want = {0, STATUS["LIMITED"], STATUS["OUT_OF_DOMAIN"], STATUS["BAD_STATE"] | STATUS["OUT_OF_DOMAIN"]}
        if law != "pinv":
            want |= {STATUS["HEADING_HELD"], STATUS["UNREACHABLE"]}
        assert want <= seen, (law, sorted(seen))


def test_resolved_fd_f32_golden_apart_from_the_rates():
    """What resolved_fd f32 does meet: the status, eta_d and the whole next state within the f32 tolerance."""
    worst, _ = golden_worst("resolved_fd", "f32", fields=("eta_d",))
    print(f"resolved_fd f32 eta_d and state: worst element at {worst:.3g} of the tolerance")
    assert worst <= 1.0


def test_resolved_fd_f32_kappa_tolerance_is_below_the_float_floor():
    """Why FD_F32_RATES stays: on some golden vectors the change of kappa that rounding the reference's exact eta_d
    to float causes through the feedforward (weight times rate, J1^T, the wheel allocation) alone exceeds the f32
    tolerance on kappa. A float step has no more exact eta_d than that."""
    ctrl = controller.generate("resolved_fd", "f32", JR2)
    law, tol = ctrl.law, ctrl.tolerance()["kappa"]
    _, X, Y = golden.parse(golden.text(law, JR2))
    ins, outs = golden.columns(law)
    A = kinematics.allocation_matrix(JR2)
    worst = 0.0
    for x, y in zip(X, Y):
        xin, want = golden.split(ins, x), golden.split(outs, y)
        if int(want["status"]) & ~(STATUS["HEADING_HELD"] | STATUS["WRIST_SINGULAR"]) or xin["ff_count"] < 0.5:
            continue
        weight = (1.5 if xin["ff_count"] > 1.5 else 1.0) * law.rate
        d = weight * (np.asarray(np.float32(want["eta_d"]), dtype=float) - want["eta_d"])
        c, s = math.cos(xin["eta"][2]), math.sin(xin["eta"][2])
        dxi = np.concatenate([[c * d[0] + s * d[1], -s * d[0] + c * d[1]], d[2:]])
        worst = max(worst, float(np.max(np.abs(A @ dxi) / (tol.atol + tol.rtol * np.abs(want["kappa"])))))
    print(f"kappa moved by eta_d's float rounding alone: {worst:.3g} of the f32 tolerance")
    assert worst > 1.0


@pytest.mark.parametrize("law,v", ALL)
def test_dimensions_come_from_the_library(law, v):
    c = make(law, v)
    spec = contract.law(law)
    for f in spec.inputs + spec.state + spec.outputs:
        if f.size:
            assert c.length(f.name) == f.size == len(c.views[f.name])
    assert c.views["eta"].dtype == {"f64": np.float64, "f32": np.float32, "fx": np.int32}[v]
    for name, bit in STATUS.items():
        assert getattr(c.lib, f"RMC_STATUS_{name}") == bit
    if v == "fx":
        for name, frac in c.ctrl.formats.items():
            assert getattr(c.lib, f"{c.ctrl.prefix.upper()}_{name.upper()}_FRAC_BITS") == frac


def sample(t=1.0):
    rho = np.array([math.cos(t), math.sin(t), 0.55, math.pi - 0.1, 0.05, 0.2])
    rd = np.array([-math.sin(t), math.cos(t), 0.01, 0.0, 0.01, 0.02])
    rdd = np.array([-math.cos(t), -math.sin(t), 0.0, 0.0, 0.0, 0.0])
    eta = los.resolve(JR2, rho, rd, rdd)[0] + 0.01
    return [eta, rho, rd, rdd]


def assert_safe(c, xi, kappa, eta_d, eta):
    assert np.all(xi == 0) and np.all(kappa == 0)
    if eta_d is not None:  # eta_d shows the measured configuration, non-finite elements as 0
        want = c.codec.decode("eta_d", c.codec.encode("eta", np.where(np.isfinite(eta), eta, 0.0)))
        assert np.array_equal(eta_d, want)


def kept_or_reset(spec, c, before):
    """After a safe command: every state field as before, but the law's reset_on_safe fields at their value."""
    for f in spec.state:
        want = spec.reset_on_safe[f.name] if f.name in spec.reset_on_safe else before[f.name]
        assert np.array_equal(c.get_state(f.name), want, equal_nan=True), (f.name, c.get_state(f.name), want)


@pytest.mark.parametrize("law,v", FLOAT)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nonfinite_input_gives_safe_command_and_keeps_state(law, v, bad):
    spec = contract.law(law)
    for field_index, fl in enumerate(spec.inputs):
        for element in (0, fl.size - 1):
            c = make(law, v)
            ok_inputs = sample()[:len(spec.inputs)]
            c.step(*ok_inputs)  # a normal step first, so the state is not the initial one
            before = {f.name: np.copy(c.get_state(f.name)) for f in spec.state}
            inputs = [np.array(a, dtype=float) for a in ok_inputs]
            inputs[field_index][element] = bad
            xi, kappa, eta_d, status = c.step(*inputs)
            assert status == STATUS["NONFINITE_INPUT"], (fl.name, element, hex(status))
            assert_safe(c, xi, kappa, eta_d, inputs[0])
            if spec.reset_on_safe:
                assert any(not np.array_equal(before[f], 0) for f in spec.reset_on_safe)  # the reset is seen
            kept_or_reset(spec, c, before)


BAD_STATES = [{"branch": [1, 0, 1]}, {"branch": [2, 1, 1]}, {"branch": [1, 1, -128]}, {"k1": 0.0}, {"k1": -5.0},
              {"k1": math.nan}, {"k1": math.inf}, {"k1": 50.0}, {"k1": 0.05}, {"psi_hold": math.nan},
              {"q6_seed": -math.inf}, {"psi_hold": 7.0}]


@pytest.mark.parametrize("law,v", [(law, v) for law, v in ALL if law != "pinv"])
def test_bad_state_gives_the_contracts_status_and_the_safe_command(law, v):
    """Every variant refuses a bad state with exactly the bits model/contract.py's check gives (fx has no NaN:
    those cases are the float variants')."""
    spec = contract.law(law)
    inputs = sample()
    for state in BAD_STATES:
        if v == "fx" and not all(np.all(np.isfinite(x)) for x in state.values()):
            continue
        c = make(law, v, **state)
        want = contract.check(spec, JR2, {**dict(zip(("eta", "rho_d", "rho_dot_d", "rho_ddot_d"), inputs)),
                                          **contract.reference(law, JR2, **state).state()})
        xi, kappa, eta_d, status = c.step(*inputs)
        assert status == want != 0, (state, hex(status), hex(want))
        assert_safe(c, xi, kappa, eta_d, inputs[0])


@pytest.mark.parametrize("v", ["f64", "f32"])
def test_nonfinite_history_is_a_nonfinite_input(v):
    spec = contract.law("resolved_fd")
    inputs = sample()
    for name, element, bad in [("d_prev", 0, math.nan), ("d_prev", 8, math.inf), ("eta_d_prev", 4, -math.inf),
                               ("ff_count", None, math.nan)]:
        c = make("resolved_fd", v)
        c.step(*sample(0.99))
        c.step(*sample(0.995))  # two normal steps: ff_count 2, a history to keep
        assert c.get_state("ff_count") == 2 and np.all(c.get_state("d_prev") != 0)
        value = bad if element is None else c.get_state(name)
        if element is not None:
            value[element] = bad
        c.set_state(name, value)
        before = {f.name: np.copy(c.get_state(f.name)) for f in spec.state}
        xi, kappa, eta_d, status = c.step(*inputs)
        assert status == STATUS["NONFINITE_INPUT"], (name, hex(status))
        assert_safe(c, xi, kappa, eta_d, inputs[0])
        kept_or_reset(spec, c, before)  # kept (the bad value too) but ff_count = 0
        assert c.get_state("ff_count") == 0


@pytest.mark.parametrize("v", ["f64", "f32"])
def test_pinv_bad_gain(v):
    for k2 in (0.0, -1.0, math.nan):
        c = make("pinv", v, k2=k2)
        xi, kappa, eta_d, status = c.step(*sample()[:3])
        assert status & STATUS["BAD_STATE"] and eta_d is None
        assert_safe(c, xi, kappa, None, None)


@pytest.mark.parametrize("law,v", ALL)
def test_null_pointers_return_bad_state_and_write_nothing(law, v):
    c = make(law, v)
    spec = contract.law(law)
    for fl in spec.outputs:
        c.views[fl.name][:] = 7
    ffi = c.ffi
    for args in [(ffi.NULL, c.state, c.out), (c.inp, ffi.NULL, c.out), (c.inp, c.state, ffi.NULL)]:
        assert c._step(*args) == STATUS["BAD_STATE"]
    assert all(np.all(c.views[fl.name] == 7) for fl in spec.outputs)
    getattr(c.lib, f"{c.ctrl.prefix}_init")(ffi.NULL)  # init(NULL) is a no-op, no crash


@pytest.mark.parametrize("law,v", [(law, v) for law, v in ALL if law != "pinv"])
def test_unreachable_target_safe_command_state_kept(law, v):
    c = make(law, v, psi_hold=0.7, q6_seed=0.3)
    ref = contract.reference(law, JR2, psi_hold=0.7, q6_seed=0.3)
    eta, rho, rd, rdd = sample()
    rho[2] = 1.7  # 1.28 m above the mount: out of reach, inside the declared domain
    rd[:2] = 0.0  # and heading held
    xi, kappa, eta_d, status = c.step(eta, rho, rd, rdd)
    assert status == STATUS["UNREACHABLE"] | STATUS["HEADING_HELD"] == ref.step(eta, rho, rd, rdd)[3]
    assert_safe(c, xi, kappa, eta_d, eta)
    assert c.get_state("psi_hold") == pytest.approx(0.7, abs=1e-7)
    assert c.get_state("q6_seed") == pytest.approx(0.3, abs=1e-7)


@pytest.mark.parametrize("v", ["f64", "f32", "fx"])
def test_resolved_fd_unreachable_step_resets_the_history_like_the_reference(v):
    """Reachable, reachable, unreachable, reachable x 3: after the unreachable step ff_count is 0 in the C state as
    in the reference, the rest of the history is kept, and the restarted history agrees step by step."""
    c, ref = make("resolved_fd", v), contract.reference("resolved_fd", JR2)
    tol = c.ctrl.tolerance()
    counts = []
    for k, t in enumerate([1.0, 1.005, 1.01, 1.015, 1.02, 1.025]):
        eta, rho, rd, rdd = sample(t)
        if k == 2:
            rho[2] = 1.7  # out of reach
        got = c.step(eta, rho, rd, rdd)
        want = ref.step(eta, rho, rd, rdd)
        assert got[3] == want[3]
        assert bool(got[3] & STATUS["UNREACHABLE"]) == (k == 2)
        if v != "f32":  # f32 rates: see FD_F32_RATES
            np.testing.assert_allclose(got[0], want[0], atol=tol["xi"].atol, rtol=tol["xi"].rtol)
        np.testing.assert_allclose(got[2], want[2], atol=tol["eta_d"].atol, rtol=tol["eta_d"].rtol)
        counts.append((c.get_state("ff_count"), ref.ff_count))
        for name in ("d_prev", "eta_d_prev"):
            np.testing.assert_allclose(c.get_state(name), getattr(ref, name), atol=tol[name].atol,
                                       rtol=tol[name].rtol)
    assert counts == [(1, 1), (2, 2), (0, 0), (1, 1), (2, 2), (2, 2)]


@pytest.mark.parametrize("law,v", [(law, v) for law, v in ALL if law != "pinv"])
def test_heading_held_uses_the_state(law, v):
    c = make(law, v, psi_hold=1.1)
    eta, rho, rd, rdd = sample()
    rd[:2] = [1e-4, -2e-4]
    xi, kappa, eta_d, status = c.step(eta, rho, rd, rdd)
    assert status & ~STATUS["LIMITED"] == STATUS["HEADING_HELD"]  # a 1.1 rad heading error: maybe limited
    assert eta_d[2] == pytest.approx(1.1, abs=1e-6)
    assert c.get_state("psi_hold") == pytest.approx(1.1, abs=1e-6)


@pytest.mark.parametrize("law,v", ALL)
def test_over_limit_command_is_scaled_to_the_limits_like_the_reference(law, v):
    """A 1 m base error at the largest gain: the command is scaled as a whole onto the actuator limits
    (RMC_STATUS_LIMITED), in the direction of the unlimited one, as the reference does."""
    spec = contract.law(law)
    gain = spec.gains()[0].name
    eta, rho, rd, rdd = sample()
    eta = eta + np.array([1.0, -1.0] + [0.0] * 7)
    c = make(law, v, **{gain: contract.GAIN_RANGE[1]})
    ref = contract.reference(law, JR2, **{gain: contract.GAIN_RANGE[1]})
    xi, kappa, _, status = c.step(eta, rho, rd, rdd)
    xr, kr, _, sr = ref.step(eta, rho, rd, rdd)
    assert status == sr and status & STATUS["LIMITED"]
    limits = np.array(JR2.actuator_limits)
    assert np.all(np.abs(kappa) <= limits) and np.max(np.abs(kappa) / limits) > 0.999
    tol = c.ctrl.tolerance() if v == "fx" else None
    atol = tol["kappa"].atol if tol else 1e-3
    assert np.allclose(kappa, kr, atol=atol, rtol=1e-4)


@pytest.mark.parametrize("law,v", FLOAT)
def test_huge_finite_inputs_are_out_of_the_domain(law, v, rng):
    """Inputs so large that the arithmetic would overflow are outside the declared domain: refused, safe command."""
    spec = contract.law(law)
    big = 0.9 * float(np.finfo(np.float64 if v == "f64" else np.float32).max)
    for _ in range(100):
        c = make(law, v)
        inputs = [np.array(a, dtype=float) for a in sample(rng.uniform(0, 6))[:len(spec.inputs)]]
        k = rng.integers(len(inputs))
        inputs[k][rng.integers(len(inputs[k]))] = big * rng.choice([-1, 1])
        xi, kappa, eta_d, status = c.step(*inputs)
        assert status == STATUS["OUT_OF_DOMAIN"]
        assert_safe(c, xi, kappa, eta_d, inputs[0])


def wrist_singular_sample():
    """A target whose IK on branch (-1, 1, 1) has q5 = 0 exactly: flange at (0.45, 0, 0.1) in A with q5 = q6 = 0."""
    from conftest import plain_arm_fk, plain_rpy

    def resid(x):
        return plain_arm_fk(np.array([*x, 0.0, 0.0]))[:3, 3] - [0.45, 0.0, 0.1]
    x = np.array([0.0, -1.0, 1.5, -2.0])
    for _ in range(30):  # Gauss-Newton with a numeric Jacobian
        r = resid(x)
        J = np.array([(resid(x + 1e-7 * e) - r) / 1e-7 for e in np.eye(4)]).T
        x = x - np.linalg.pinv(J) @ r
    assert np.max(np.abs(resid(x))) < 1e-12
    rpy = plain_rpy(plain_arm_fk(np.array([*x, 0.0, 0.0]))[:3, :3])
    rho = np.array([0.75, 0.0, 0.1 + 0.42, *rpy])
    rd, rdd = np.array([0.2, 0, 0, 0, 0, 0.0]), np.zeros(6)
    return rho, rd, rdd


def test_exact_wrist_singularity():
    """f64 reports the singularity like the reference. There the feedforward (d/dt acos at the clamp) is NaN; the
    reference and the C both report NONFINITE_RESULT and stop (safe command) instead of passing NaN on."""
    b = (-1, 1, 1)
    rho, rd, rdd = wrist_singular_sample()
    eta = los.resolve(JR2, rho, rd, rdd, branch=b, q6_seed=0.3)[0]
    ref = laws.ResolvedController(JR2, branch=b, q6_seed=0.3).step(eta, rho, rd, rdd)
    assert ref[3] == STATUS["WRIST_SINGULAR"] | STATUS["NONFINITE_RESULT"]
    assert not ref[0].any() and not ref[1].any()
    for v in ("f64", "f32"):
        c = make("resolved", v, branch=b, q6_seed=0.3)
        xi, kappa, eta_d, status = c.step(eta, rho, rd, rdd)
        assert all(np.all(np.isfinite(o)) for o in (xi, kappa, eta_d))
        if v == "f64":
            assert status == ref[3]
        if status & (STATUS["NONFINITE_RESULT"] | STATUS["UNREACHABLE"]):
            assert_safe(c, xi, kappa, eta_d, eta)
            assert c.get_state("q6_seed") == pytest.approx(0.3, abs=1e-7)
