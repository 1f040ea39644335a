"""Ch. 7, the decoupled slider mechanism: a static external force, actuators held, displaces the
end-effector by the stiffness of Eq. 7.32 with k = EA and k_2 = EA/l_2 (7.38), and the actuator
force is -f_e (7.13).

Which 7.32: the thesis's (7.31) has three members that differ (docs/thesis-notes.md, ch. 7) and
(7.32) is built on the last. The routing, a closed belt of five elastic pieces plus an assist
loop holding two strands of each P-slider span, gives the first member: the ``corrected`` reading
of ``cableloop_sim.families.decoupled`` (it adds 4 l_11 l_13 to l_12 (l_11 + l_13)). The test
holds the simulation to that reading; the printed one is reported alongside (it is 1.5 times
stiffer for the shipped lengths, l_11 = l_13 = 0.6 m, l_12 = 1.2 m)."""
from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize("f", [[0.0, 10.0], [10.0, 0.0], [-7.0, 4.0], [3.0, -25.0]])
def test_static_force_gives_the_displacement_of_eq_7_32_and_fa_is_minus_fe(f, simulator):
    sim = simulator("planar_decoupled")
    mech = sim.mech
    f = np.asarray(f)
    for p in (np.zeros(2), np.array([0.1, -0.08])):
        st0 = sim.reset(p)
        sim.apply_force(f)
        sim.command(st0.actuator_positions, effort=mech.statics(p, f).actuator_forces)  # actuators held
        sim.settle()
        st1 = sim.state()
        dp = st1.ee_position - st0.ee_position
        expected = mech.static_displacement(f, model="corrected")
        printed = mech.static_displacement(f, model="as_printed")
        print(f"f={f} p={p}: dp {np.round(dp * 1e6, 3)} um, 7.32 (routing reading) {np.round(expected * 1e6, 3)}, "
              f"as printed {np.round(printed * 1e6, 3)}; f_a {np.round(st1.actuator_forces, 4)}")
        np.testing.assert_allclose(dp, expected, rtol=0.02, atol=0.02 * np.abs(expected).max())
        np.testing.assert_allclose(st1.actuator_forces, -f, atol=1e-3 * np.abs(f).max())  # (7.13)
        assert np.abs(st1.actuator_positions - st0.actuator_positions).max() < 1e-2 * np.abs(dp).max()
        ref = mech.statics(st1.ee_position, f).tensions  # assist 7.17/7.18, drive 7.30
        assert np.abs(st1.tensions(mech.cable_names) - ref).max() < 0.01 * float(mech.config["assist_preload"])
        sim.apply_force(np.zeros(2))


@pytest.mark.parametrize("servo", [None, (1e5, 140.0), (2e3, 40.0)], ids=["default_servo", "kp_1e5", "kp_2e3"])
def test_stiffness_is_the_cable_network_in_series_with_the_servo_within_2_percent(servo, simulator):
    """The end-effector's stiffness, measured with the servo set-points left alone (so the servo
    yields by its force change over kp), is K = sum (EA/L) g g^T + sum T (I - u u^T)/l over the
    cable network, condensed onto P, in series with the servo (``network_stiffness``). The
    network's elastic part alone (T = 0, rigid servo) is the routing reading of (7.32), k = EA,
    k_2 = EA/l_2: the analytic family and the geometry agree."""
    from physics_helpers import network_stiffness, simulated_stiffness

    overrides = {} if servo is None else {"servo_kp": servo[0], "servo_kv": servo[1]}
    sim = simulator("planar_decoupled", **overrides)
    mech = sim.mech
    poses = [np.zeros(2), np.array([0.1, -0.08])] if servo is None else [np.zeros(2)]
    for p in poses:
        K_sim = simulated_stiffness(sim, p, force=2.0)
        sim.reset(p)
        K = network_stiffness(sim)
        K_elastic = network_stiffness(sim, servo_kp=1e15, tensions=np.zeros(len(mech.cable_names)))
        print(f"kp={sim.kp:g} p={p}: simulated diag {np.round(np.diag(K_sim))} N/m, network in series with the servo "
              f"{np.round(np.diag(K))}, cables alone {np.round(np.diag(K_elastic))}, (7.32) routing reading "
              f"{np.round(mech.stiffness('corrected'))}, as printed {np.round(mech.stiffness('as_printed'))}")
        np.testing.assert_allclose(np.diag(K_elastic), mech.stiffness("corrected"), rtol=1e-6)
        np.testing.assert_allclose(K_sim, K, rtol=0, atol=0.02 * np.abs(np.diag(K)).max())
    sim.reset()


def test_ch7_stiffness_is_the_cables_not_the_servo(simulator):
    """Ch. 7's claim (7.36)-(7.39): the mechanism's stiffness is that of its cable network, a
    multiple of the cable's (5.3 EA/(l_12 + l_2) in the routing reading for the shipped
    lengths, where the printed 7.39 says 8). With the default servo it shows in simulation:
    the measured stiffness is at least 95 % of (7.32) (the servo takes < 5 %, against 96 %
    at the former kp = 2 kN/m, when a 5 N push moved P 2.6 mm), and a 5 N push moves P by
    about 0.12 mm."""
    from physics_helpers import simulated_stiffness

    sim = simulator("planar_decoupled")
    mech = sim.mech
    K_sim = np.diag(simulated_stiffness(sim, np.zeros(2), force=2.0))
    k_732 = mech.stiffness("corrected")
    EA = float(mech.config["cable_stiffness"])
    l12 = sum(mech.config["drive_lengths_y"][2:4])
    single = EA / (l12 + float(mech.config["assist_length_y"]))
    print(f"simulated {np.round(K_sim)} N/m = {np.round(K_sim / single, 2)} EA/(l_12 + l_2); (7.32) {np.round(k_732)}; "
          f"5 N moves P {np.round(5e3 / K_sim, 4)} mm")
    assert np.all(K_sim >= 0.95 * k_732) and np.all(K_sim <= 1.005 * k_732)
    assert np.all(K_sim / single > 5.0)
