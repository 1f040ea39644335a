"""Sensors a real robot has (issue 11, section 3): each model against its parameters, exact
readings by default, seeded reproducibility, and the driver publishing the corrupted readings
(lock-step suite)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.errors import ConfigError, InputError
from cableloop_sim.sensors import GROUPS, Corruption, CorruptionChain, Sensors

PERIOD = 0.004  # the driver's default publish period (250 Hz)


def run(corruption: Corruption, x, n: int, seed: int = 0) -> np.ndarray:
    """n readings of the signal ``x(k)`` (or a constant) at the publish period."""
    chain = CorruptionChain(corruption, np.random.default_rng(seed))
    f = x if callable(x) else (lambda k: x)
    return np.array([chain(k * PERIOD, f(k)) for k in range(n)])


def state(t: float = 0.0, rng=None):
    """A SimState-like object (the fields the sensors read)."""
    rng = rng or np.random.default_rng(1)
    return SimpleNamespace(time=t, actuator_positions=rng.normal(size=2), actuator_velocities=rng.normal(size=2),
                           spring_deformations=rng.normal(size=2), ee_position=rng.normal(size=2),
                           cable_tensions=dict(zip(["a1", "b1", "a2", "b2"], rng.uniform(1, 50, 4))))


def test_zero_settings_reproduce_the_state_exactly():
    mech = load_mechanism("planar_symmetric")
    sensors = Sensors.from_config(mech.config, mech.cable_names)
    assert sensors.ideal
    for k in range(5):
        st = state(k * PERIOD, np.random.default_rng(k))
        r = sensors.read(st)
        assert np.array_equal(r.actuator_positions, st.actuator_positions)
        assert np.array_equal(r.actuator_velocities, st.actuator_velocities)
        assert np.array_equal(r.spring_deformations, st.spring_deformations)
        assert np.array_equal(r.ee_position, st.ee_position)
        assert np.array_equal(r.tensions, [st.cable_tensions[c] for c in mech.cable_names])


@pytest.mark.parametrize("group", list(GROUPS))
def test_noise_and_bias_have_the_configured_mean_and_std(group):
    """20000 readings of a constant: mean = true + bias within 4 std/sqrt(N), std within 3 %
    (the std of a sample std is about 0.7 %), channels uncorrelated."""
    prefix = GROUPS[group][0]
    sigma, bias, n = 0.2, -0.35, 20000
    mech = load_mechanism("planar_symmetric", **{f"{prefix}_noise": sigma, f"{prefix}_bias": bias, "sensor_seed": 5})
    sensors = Sensors.from_config(mech.config, mech.cable_names)
    st = state()
    field = {"encoders": "actuator_positions", "load_cells": "tensions", "mocap": "ee_position"}[group]
    truth = np.array([st.cable_tensions[c] for c in mech.cable_names]) if group == "load_cells" else getattr(st, field)
    y = np.array([getattr(sensors.read(SimpleNamespace(**{**vars(st), "time": k * PERIOD})), field) for k in range(n)])
    e = y - truth
    np.testing.assert_allclose(e.mean(axis=0), bias, atol=4 * sigma / np.sqrt(n))
    np.testing.assert_allclose(e.std(axis=0), sigma, rtol=0.03)
    c = np.corrcoef(e.T)
    assert np.abs(c[~np.eye(len(c), dtype=bool)]).max() < 0.05
    others = [g for g in GROUPS if g != group]  # the other groups stay exact
    r = sensors.read(SimpleNamespace(**{**vars(st), "time": n * PERIOD}))
    for g in others:
        f = {"encoders": "actuator_positions", "load_cells": "tensions", "mocap": "ee_position"}[g]
        want = np.array([st.cable_tensions[c] for c in mech.cable_names]) if g == "load_cells" else getattr(st, f)
        assert np.array_equal(getattr(r, f), want)


def test_quantisation_gives_whole_counts_within_half_a_count():
    res = 1e-4  # m per count
    x = np.random.default_rng(2).uniform(-0.3, 0.3, size=(500, 3))
    y = run(Corruption(resolution=res), lambda k: x[k], 500)
    counts = y / res
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert np.abs(y - x).max() <= 0.5 * res * (1 + 1e-9)
    assert np.unique(np.round(np.diff(np.sort(y.ravel())) / res)).min() >= 0  # every step a whole count
    # noise before quantisation: still whole counts, dithered around the truth (mean error ~0)
    y = run(Corruption(noise=2 * res, resolution=res), np.full(3, 0.123456), 20000, seed=3)
    np.testing.assert_allclose(y / res, np.round(y / res), atol=1e-6)
    np.testing.assert_allclose(y.mean(axis=0), 0.123456, atol=4 * 2 * res / np.sqrt(20000))


@pytest.mark.parametrize("latency,samples", [(PERIOD, 1), (0.02, 5), (0.0101, 3)])
def test_latency_delays_by_whole_samples(latency, samples):
    """A ramp read with a latency is the ramp ``ceil(latency / period)`` samples earlier: the
    newest reading at least ``latency`` old (0.0101 s at 4 ms: 3 samples); before the pipeline
    fills, the first reading is held."""
    y = run(Corruption(latency=latency), lambda k: np.array([float(k)]), 50)[:, 0]
    k = np.arange(50)
    assert np.array_equal(y[samples:], k[:-samples].astype(float))
    assert np.all(y[:samples] == 0.0)


def test_the_chain_order_is_noise_bias_quantise_delay():
    """Bias before quantisation: 0.26 counts of bias on a true 0 reads 0, 0.74 counts reads 1;
    the delay applies to the quantised value."""
    assert np.all(run(Corruption(bias=0.26, resolution=1.0), np.zeros(1), 3) == 0.0)
    y = run(Corruption(bias=0.74, resolution=1.0, latency=2 * PERIOD), lambda k: np.array([10.0 * k]), 6)[:, 0]
    assert list(y) == [1.0, 1.0, 1.0, 11.0, 21.0, 31.0]


def test_seeded_readings_repeat_and_groups_have_their_own_streams():
    kw = dict(encoder_noise=1e-3, load_cell_noise=0.1, mocap_noise=1e-4)
    mech = load_mechanism("planar_symmetric", sensor_seed=11, **kw)

    def readings(m, n=20):
        s = Sensors.from_config(m.config, m.cable_names)
        return [s.read(SimpleNamespace(**{**vars(state()), "time": k * PERIOD})) for k in range(n)]

    a, b = readings(mech), readings(mech)
    assert all(np.array_equal(x.actuator_positions, y.actuator_positions) and np.array_equal(x.tensions, y.tensions)
               for x, y in zip(a, b))
    c = readings(load_mechanism("planar_symmetric", sensor_seed=12, **kw))
    assert not np.array_equal(a[0].tensions, c[0].tensions)
    # switching the encoders' noise off leaves the load cells' samples unchanged
    d = readings(load_mechanism("planar_symmetric", sensor_seed=11, load_cell_noise=0.1, mocap_noise=1e-4))
    assert all(np.array_equal(x.tensions, y.tensions) and np.array_equal(x.ee_position, y.ee_position)
               for x, y in zip(a, d))


def test_bad_settings_are_rejected_with_the_key():
    with pytest.raises(ConfigError, match="sensors.load_cell_noise"):
        load_mechanism("planar_symmetric", load_cell_noise=-0.1)
    with pytest.raises(ConfigError, match="sensors.sensor_seed"):
        load_mechanism("planar_symmetric", sensor_seed=0.5)
    with pytest.raises(InputError, match="latency"):
        Corruption(latency=-1.0)
    with pytest.raises(InputError, match="increasing times"):
        chain = CorruptionChain(Corruption(latency=0.01), np.random.default_rng(0))
        chain(1.0, [0.0])
        chain(0.5, [0.0])


SUITE_SENSORS = dict(encoder_bias=2e-4, encoder_resolution=1e-5, load_cell_noise=0.3, load_cell_bias=0.5,
                     mocap_noise=5e-5, mocap_latency=0.02, sensor_seed=3)


@pytest.mark.cableloop(mechanism="planar_symmetric", overrides=SUITE_SENSORS)
def test_the_driver_publishes_the_corrupted_readings(cableloop_suite):
    """Lock-step suite with encoder bias and counts, load-cell noise and bias, motion-capture
    noise and 20 ms latency: every published joint_states / cable_tensions / ee_position
    message is compared with the simulator's true state at its publish time."""
    from msgs_py import topics
    from msgs_py.convert import joint_state_arrays, point_array

    h = cableloop_suite
    mech = h.mech
    driver = h.suite["driver"]
    truth, seen = {}, {"js": {}, "ten": {}, "ee": {}}
    publish = driver.publish_state

    def recording_publish():
        st = driver.sim.state()
        truth[int(round(st.time * 1e9))] = st
        publish()

    driver.publish_state = recording_publish
    import rclpy.node

    node = rclpy.node.Node("sensor_probe", context=h.context)
    stamp = lambda m: m.header.stamp.sec * 10**9 + m.header.stamp.nanosec  # noqa: E731
    for key, t in (("js", topics.JOINT_STATES), ("ten", topics.CABLE_TENSIONS), ("ee", topics.EE_POSITION)):
        node.create_subscription(t.msg_class, t.name, lambda m, key=key: seen[key].__setitem__(stamp(m), m), t.qos)
    h.add_node(node)
    h.wait_until(lambda: len(seen["ee"]) > 0, what="the probe to hear the driver")
    h.publish_goal([0.08, 0.05])  # a move, so that the latency shows
    h.advance(1.5)
    common = sorted(set(truth) & set(seen["js"]) & set(seen["ten"]) & set(seen["ee"]))
    assert len(common) > 300
    times = sorted(truth)
    enc, ten, ee, ee_true_lag, ee_true_now = [], [], [], [], []
    for s in common:
        st = truth[s]
        js = joint_state_arrays(seen["js"][s], mech.actuator_names + mech.spring_names)
        enc.append(js.position - np.concatenate([st.actuator_positions, st.spring_deformations]))
        counts = js.position / 1e-5
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
        meas = joint_state_arrays(seen["ten"][s], mech.cable_names).effort
        ten.append(meas - st.tensions(mech.cable_names))
        i = times.index(s)
        if i >= 5:
            ee.append(point_array(seen["ee"][s], mech.dof, frame_ids=None))
            ee_true_lag.append(truth[times[i - 5]].ee_position)
            ee_true_now.append(st.ee_position)
    enc, ten = np.array(enc), np.array(ten)
    assert np.abs(enc - 2e-4).max() <= 0.5e-5 * (1 + 1e-6)  # bias, then whole counts of 10 um
    assert ten.mean() == pytest.approx(0.5, abs=4 * 0.3 / np.sqrt(ten.size))
    assert ten.std() == pytest.approx(0.3, rel=0.1)
    ee, lag, now = np.array(ee), np.array(ee_true_lag), np.array(ee_true_now)
    assert (ee - lag).std() == pytest.approx(5e-5, rel=0.15)  # the reading of 5 samples (20 ms) ago
    assert (ee - now).std() > 2 * (ee - lag).std()  # ... not of now: P moved meanwhile
    # the ee axes of joint_states are the same motion-capture reading
    js = joint_state_arrays(seen["js"][common[-1]], ["ee_x", "ee_y"])
    np.testing.assert_array_equal(js.position, point_array(seen["ee"][common[-1]], mech.dof, frame_ids=None))


def test_sensor_settings_from_the_command_line_read_1e_5_as_a_number():
    """``--set encoder_resolution=1e-5`` (YAML 1.1 would read '1e-5' as a string)."""
    from cableloop_sim.config import parse_overrides

    over = parse_overrides(["encoder_resolution=1e-5", "load_cell_noise=0.2", "sensor_seed=4"])
    assert over == {"encoder_resolution": 1e-5, "load_cell_noise": 0.2, "sensor_seed": 4}
    mech = load_mechanism("planar_symmetric", **over)
    assert Sensors.from_config(mech.config).models["encoders"].resolution == 1e-5


def test_a_standalone_driver_and_a_parameter_file_take_the_sensor_settings(ros_context, tmp_path):
    """Outside the suite the sensor settings come as ROS parameters (``--ros-args -p
    load_cell_bias:=0.5``) or from a parameter file's ``/**`` block, like every other
    mechanism override; neither may drop them silently."""
    from rclpy.parameter import Parameter

    from cableloop_ros.driver_node import DriverNode
    from cableloop_ros.suite import params_file_mechanism

    node = DriverNode(context=ros_context(), parameter_overrides=[
        Parameter("mechanism", value="planar_symmetric"), Parameter("load_cell_bias", value=0.5),
        Parameter("encoder_resolution", value=1e-5), Parameter("sensor_seed", value=7)])
    try:
        node.trigger_configure()  # a managed node: configure loads the simulation and its sensors
        assert node.sensors.models["load_cells"].bias == 0.5
        assert node.sensors.models["encoders"].resolution == 1e-5
        assert node.sensors.seed == 7
        st = node.sim.state()
        r = node.sensors.read(st)
        np.testing.assert_allclose(r.tensions - st.tensions(node.mech.cable_names), 0.5)
    finally:
        node.destroy_node()
    f = tmp_path / "params.yaml"
    f.write_text("/**:\n  ros__parameters:\n    mechanism: planar_symmetric\n    mocap_noise: 1.0e-4\n")
    assert params_file_mechanism(f) == ("planar_symmetric", {"mocap_noise": 1e-4})
