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
