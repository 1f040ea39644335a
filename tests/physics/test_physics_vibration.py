"""Small oscillations (Sec. 6.5) and the rigid transmission (Sec. 3.2).

Sec. 6.5 freezes the cable tensions: that is the robot with its actuators in force mode (a
constant force, no position loop) and constant-force springs (k = 0). Knocked along a mode of
``mech.natural_frequencies``, the end-effector oscillates at its frequency (6.58 at the planar
centre, f_o/(a m_p) at the spatial one), the slider and carriage masses being part of the
model's effective mass (``include_inertia``) or made negligible. With the sliders held by their
servos instead, a force inside the available force set moves the end-effector only by the
stretch of the cables, EA/L per piece."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import closed_forms as cf
from cableloop_sim.geometry import Spans


def oscillation_frequency(sim, p, kick, coordinate, omega, periods=4.0, amplitude=1e-3):
    """Settle at p, switch to force mode, kick the end-effector along ``kick`` (with the
    sliders and carriages moving as rigid cables require); the angular frequency of the
    coordinate ``coordinate . (x - x_0)`` from its zero crossings."""
    st = sim.reset(p)
    sim.set_actuator_mode("force")
    sim.set_ee_velocity(amplitude * omega * kick)
    n = int(periods * 2 * np.pi / omega / sim.timestep)
    y, t = np.empty(n), np.empty(n)
    for k in range(n):
        sim.step()
        y[k] = coordinate @ (sim.state().ee_position - st.ee_position)
        t[k] = sim.time
    sim.set_actuator_mode("position")
    z = np.nonzero((y[:-1] < 0) != (y[1:] < 0))[0]
    tz = t[z] - y[z] * (t[z + 1] - t[z]) / (y[z + 1] - y[z])
    return np.pi / np.mean(np.diff(tz))


POSES = {"planar_symmetric": [[0.0, 0.0], [0.1, -0.05], [-0.052, 0.068]],
         "spatial_symmetric": [[0.0, 0.0, 0.0], [0.12, -0.06, 0.036], [-0.063, 0.081, -0.036]]}


@pytest.mark.parametrize("name", list(POSES))
def test_force_mode_oscillation_matches_natural_frequencies_within_3_percent(name, simulator):
    sim = simulator(name, stiffness=0.0)
    mech = sim.mech
    for p in POSES[name]:
        w2, modes = mech.natural_frequencies(p, include_inertia=True)
        Phi = np.linalg.inv(modes)  # rows: modal coordinates; kicking along a column excites one mode
        for k in range(mech.dof):
            w_model = np.sqrt(w2[k])
            w_sim = oscillation_frequency(sim, p, modes[:, k], Phi[k], w_model)
            print(f"{name} p={p} mode {k}: omega model {w_model:.4f}, simulated {w_sim:.4f} ({100 * (w_sim / w_model - 1):+.3f} %)")
            assert w_sim == pytest.approx(w_model, rel=0.03)


@pytest.mark.parametrize("name", list(POSES))
def test_centre_frequency_is_eq_6_58_with_negligible_slider_and_carriage_masses(name, simulator):
    # 0.5 g bodies on 1e5 N/m cables ring at a few kHz: a 0.25 ms step keeps them stable
    sim = simulator(name, stiffness=0.0, actuator_mass=5e-4, carriage_mass=5e-4, timestep=2.5e-4)
    mech = sim.mech
    if mech.dof == 2:
        w2_thesis = cf.eq6_58_omega2(mech.preload, mech.end_effector_mass, mech.half_width)
    else:
        w2_thesis = cf.eq6_spatial_centre_omega2(mech.preload, mech.end_effector_mass, mech.circumradius)
    w2, modes = mech.natural_frequencies(mech.home, include_inertia=True)
    for k in range(mech.dof):
        w_sim = oscillation_frequency(sim, mech.home, modes[:, k], np.linalg.inv(modes)[k], np.sqrt(w2[k]))
        print(f"{name} centre mode {k}: thesis {np.sqrt(w2_thesis):.4f}, simulated {w_sim:.4f} rad/s")
        assert w_sim == pytest.approx(np.sqrt(w2_thesis), rel=0.03)


def cable_stretch_displacement(sim, p, tensions, df):
    """The end-effector's displacement under df with the sliders fixed, if the only compliance
    is each cable piece's EA/L (the sim's calibrated constants) and the tensions' geometric
    stiffness: unknowns dp and the carriage displacements d_delta, linearised."""
    mech = sim.mech
    n, m = mech.dof, len(mech.cable_names)
    k = np.array([c.stiffness for c in sim.cables])
    springs = list(mech.spring_names)
    sp = Spans.from_points(mech.anchors, np.asarray(p)[None])
    S, G = sp.unit[0], sp.stiffness(np.asarray(tensions)[None])[0]
    B = np.zeros((m, n + len(springs)))  # dL_j = B [dp, d_delta]
    B[:, :n] = -S
    for j, c in enumerate(sim.cables):
        for g, coeff in c.coefficients.items():
            if g in springs:
                B[j, n + springs.index(g)] = coeff
    K = B.T @ (k[:, None] * B)  # cable stretch energy
    K[:n, :n] -= G  # the tensions turning with the spans
    K[n:, n:] += mech.stiffness * np.eye(len(springs))
    rhs = np.zeros(n + len(springs))
    rhs[:n] = df
    return np.linalg.solve(K, rhs)[:n]


@pytest.mark.parametrize("name", ["planar_symmetric", "spatial_symmetric", "planar_nonsymmetric"])
def test_servo_held_transmission_is_rigid_up_to_the_cable_stretch(name, simulator):
    """Sec. 3.2: with the sliders held (position servos with the statics' feed-forward for the
    loaded pose, so no servo error), a test force of half the isotropic capability r_f displaces
    the end-effector by the cables' stretch only: compared with EA/L of each piece within 2 %."""
    sim = simulator(name)
    mech = sim.mech
    for p in (mech.home, 0.4 * mech.footprint.upper * np.array([1.0, -0.5, 0.3])[: mech.dof]):
        rf = mech.max_isotropic_force(p)
        for angle in (0.0, 2.0):
            u = np.array([np.cos(angle), np.sin(angle), 0.3])[: mech.dof]
            df = 0.5 * rf * u / np.linalg.norm(u)
            sim.apply_force(np.zeros(mech.dof))
            st0 = sim.reset(p)
            q0 = st0.actuator_positions  # the sliders stay here
            sim.apply_force(df)
            pos = st0.ee_position
            for _ in range(3):  # feed-forward of the statics at the loaded pose
                sim.command(q0, effort=mech.statics(pos, df).actuator_forces)
                sim.settle()
                pos = sim.state().ee_position
            st1 = sim.state()
            dp = st1.ee_position - st0.ee_position
            pred = cable_stretch_displacement(sim, st0.ee_position, st0.tensions(mech.cable_names), df)
            slider_moved = np.abs(st1.actuator_positions - q0).max()
            err = np.linalg.norm(dp - pred) / np.linalg.norm(pred)
            print(f"{name} p={np.round(p, 3)} |df|={np.linalg.norm(df):.2f} N: dp {np.round(dp * 1e6, 2)} um, "
                  f"EA prediction {np.round(pred * 1e6, 2)} um ({100 * err:.3f} %), sliders moved {slider_moved * 1e6:.3f} um")
            assert err < 0.02
            assert np.linalg.norm(dp) < 5e-3 * mech.footprint.scale  # rigid: sub-millimetre for N-level loads
