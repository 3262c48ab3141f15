"""Each plant effect's physics (sim/plant.py) and the plant description files (sim/plantspec.py)."""
import math

import numpy as np
import pytest

from conftest import JR2
from rmc.cli import main
from rmc.model import kinematics as K
from rmc.sim import plant, plantspec
from rmc.sim.plantspec import PlantSpec

DT = 1e-3


def make(ideal=True, **kw):
    return plant.Plant(JR2, np.zeros(9), dt=DT, ideal=ideal, spec=PlantSpec(name="test", **kw))


def drive(p, kappa, steps):
    """Issue one command and run `steps` plant steps: (eta after each step, actuator velocity over each step)."""
    p.command(np.asarray(kappa, dtype=float))
    return p.run(steps)


def test_kinematic_profile_is_the_default_description():
    assert plantspec.profile("kinematic") == PlantSpec()
    assert PlantSpec().kinematic and not plantspec.profile("realistic").kinematic


def test_first_order_lag_has_its_time_constant():
    """Step response of the velocity loop: 1 - exp(-t / tau) per group, 63.2 % at t = tau."""
    c = np.array([10.0] * 4 + [1.0] * 6)
    _, v = drive(make(wheel_lag=0.08, joint_lag=0.02), c, 200)
    t = DT * np.arange(1, 201)
    assert np.allclose(v[:, 0], 10 * (1 - np.exp(-t / 0.08)), rtol=0, atol=1e-12)
    assert np.allclose(v[:, 9], 1 - np.exp(-t / 0.02), rtol=0, atol=1e-12)
    assert v[79, 0] / 10 == pytest.approx(1 - math.exp(-1), abs=1e-12)  # t = 80 ms = tau of the wheels
    assert v[19, 4] == pytest.approx(1 - math.exp(-1), abs=1e-12)      # t = 20 ms = tau of the joints


def test_acceleration_limit_ramps_from_rest():
    """From rest, each actuator's velocity rises by a dt per step until it meets its command."""
    spec = dict(wheel_accel=1.0, joint_accel=(1.4,) * 6)
    c = np.array([2.0] * 4 + [0.1] * 6)
    p = make(**spec)
    _, v = drive(p, c, 300)
    a_wheel = 1.0 / JR2.wheel_radius  # 1 m/s^2 at the rim
    k = np.arange(1, 301)
    assert np.allclose(v[:, 0], np.minimum(2.0, a_wheel * DT * k), atol=1e-12)
    assert np.allclose(v[:, 4], np.minimum(0.1, 1.4 * DT * k), atol=1e-12)
    assert p.accel_limited_steps == np.sum(np.any(v != c, axis=1)) > 100  # every step short of the command


def test_measurement_latency_delays_the_pose_by_whole_plant_steps():
    p = make(measurement_latency=0.02)  # 20 plant steps
    eta, _ = drive(p, [0, 0, 0, 0, 1.0, 0, 0, 0, 0, 0], 50)  # joint 1 at 1 rad/s
    seen = p.measure()
    assert seen[3] == pytest.approx(eta[50 - 1 - 20, 3], abs=0) and seen[3] == pytest.approx(0.030, abs=1e-12)


def test_actuation_latency_delays_the_command():
    p = make(actuation_latency=0.01)  # 10 plant steps, commanded to rest before the first command arrives
    _, v = drive(p, [0, 0, 0, 0, 1.0, 0, 0, 0, 0, 0], 20)
    assert np.all(v[:10] == 0) and np.all(v[10:, 4] == 1.0)


def test_latency_given_in_control_periods(tmp_path):
    f = tmp_path / "slow.toml"
    f.write_text("control_rate = 100.0\n[latency]\nmeasurement_periods = 3\nactuation = 0.005\n")
    spec = plantspec.load(f)
    assert spec.latency_steps() == (30, 5) and spec.name == "slow"


def test_odometry_drifts_with_a_known_radius_error():
    """True radius 2 % above the nominal one: the odometry (nominal radius) under-reads the distance by 2 %."""
    p = make(odometry=True)
    p.ground_speed = p.ground_speed * 1.02
    w = 10.0  # rad/s on every wheel: straight ahead
    eta, _ = drive(p, [w] * 4 + [0] * 6, 2000)
    true_x, seen_x = eta[-1, 0], p.measure()[0]
    assert true_x == pytest.approx(1.02 * JR2.wheel_radius * w * 2.0, rel=1e-12)
    assert seen_x == pytest.approx(JR2.wheel_radius * w * 2.0, rel=1e-12)
    assert true_x - seen_x == pytest.approx(0.02 * JR2.wheel_radius * w * 2.0, rel=1e-9)


def test_per_actuator_clipping_beside_common_scaling():
    lim = np.array(JR2.actuator_limits)
    kappa = np.array([80.0, 10, -20, 5, 0.5, -7.0, 0, 0, 1, 0])
    scaled, s1 = plant.saturate(kappa, lim)
    clipped, s2 = plant.clip(kappa, lim)
    assert s1 == s2 < 1
    assert np.allclose(scaled, kappa * s1)
    assert clipped[0] == lim[0] and clipped[5] == -lim[5] and clipped[1] == 10 and clipped[8] == 1


def test_joint_limits_stop_a_joint():
    p = make(joint_min=(-1.0,) * 6, joint_max=(0.5,) * 6)
    eta, v = drive(p, [0] * 4 + [1.0] * 6, 1000)
    assert np.all(eta[:, 3:] <= 0.5) and eta[-1, 3] == 0.5
    assert np.all(v[-400:, 4:] == 0) and p.joint_limit_steps > 0


def test_noise_on_the_seen_pose_has_the_stated_spread_and_ideal_removes_it():
    spec = dict(position_noise=0.001, heading_noise=0.002, joint_noise=0.0001)
    p = make(ideal=False, **spec)
    errors = np.array([p.measure() - p.eta for _ in range(4000)])
    assert np.allclose(errors.std(axis=0), [0.001, 0.001, 0.002] + [0.0001] * 6, rtol=0.06)
    assert not make(ideal=True, **spec).measure().any()


def test_plant_steps_with_no_actuator_dynamics_equal_the_kinematic_plant():
    """A non-kinematic description without dynamics (only clipping) moves the robot exactly as the kinematic plant."""
    xi = np.array([0.3, -0.2, 0.4, 0.1, 0.2, 0.3, -0.1, -0.2, -0.3])
    kappa = K.allocation_matrix(JR2) @ xi
    a, b = make(ideal=False), make(ideal=False, velocity_limit="clip")
    ea, _ = drive(a, kappa, 25)
    eb, _ = drive(b, kappa, 25)
    assert np.allclose(ea, eb, rtol=0, atol=1e-15)


@pytest.mark.parametrize("text,words", [
    ("colour = 1\n", ["unknown key", "colour"]),
    ("[actuators]\nwheel_lag = -1\n", ["wheel_lag", "negative"]),
    ("[actuators]\nvelocity_limit = 'soft'\n", ["velocity_limit", "soft"]),
    ("[actuators]\njoint_accel = [1, 2]\n", ["joint_accel", "1 or 6"]),
    ("[latency]\nmeasurement = 0.0005\n", ["measurement", "whole number"]),
    ("[latency]\nmeasurement = 0.01\nmeasurement_periods = 2\n", ["given twice"]),
    ("[sensing]\nodometry = 1\n", ["odometry", "true or false"]),
    ("[disturbance]\nbound = [0.1]\n", ["bound", "9"]),
    ("[sensing]\njoint_noise = nan\n", ["joint_noise", "finite"]),
    ("control_rate = 0\n", ["control_rate", "positive"]),
])
def test_a_bad_plant_file_is_refused_naming_the_key(tmp_path, capsys, text, words):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(plantspec.PlantError) as e:
        plantspec.load(f)
    assert all(w in str(e.value) for w in words), str(e.value)
    rc = main(["simulate", "--law", "resolved", "--trajectory", "eight", "--plant", str(f)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "--plant" in err
