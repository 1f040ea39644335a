"""Cables and servos that behave like hardware (issue 11, section 2).

* A cable is an elastic one-sided element with no inertia of its own: a mass m hanging on one
  cable of stiffness EA/L oscillates at sqrt(EA/(L m)) (the former tendon-limit cables added
  0.03-0.33 kg of fictitious stretch inertia and rang 5-7 % low even with a stiff servo).
* A slack cable carries exactly nothing, damper included.
* Every shipped mechanism is stable at its default step (a step's linearised transition has
  spectral radius <= 1) over its workspace, and the simulator says when a step is too long.
* The slider servo holds against a hard stop at its force limit and lets go again.
"""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from helpers import random_poses
from physics_helpers import ALL_MECHANISMS

SPOOLS = ["planar_four_spool", "spatial_six_spool"]


def loaded_cable_oscillation(sim, j: int, load: float, pluck: float, duration: float = 0.1):
    """End-effector on cable ``j`` alone: a load pulls P away from the cable's pulley, the cable
    on the far side is paid out by 5 mm (slack), P is displaced by a further ``pluck`` N and let
    go. Returns (times, displacement along the cable from its loaded equilibrium, tensions)."""
    mech = sim.mech
    d = mech.home - mech.anchors[j]
    d /= np.linalg.norm(d)
    u = (mech.anchors - mech.home) / np.linalg.norm(mech.anchors - mech.home, axis=1)[:, None]
    far = int(np.argmax(u @ d))
    sim.apply_force(load * d)
    st0 = sim.reset()
    pay_out = np.zeros(len(mech.actuator_names))
    pay_out[far] = -0.005  # a winch reels in with +q (q = L0 - L)
    sim.command(st0.actuator_positions + pay_out, effort=st0.actuator_forces)
    sim.settle(velocity=1e-7)
    x0 = sim.state().ee_position
    sim.apply_force((load + pluck) * d)
    sim.settle(velocity=1e-7)
    sim.apply_force(load * d)
    n = int(round(duration / sim.timestep))
    t, x, T = np.empty(n), np.empty(n), np.empty((n, len(mech.cable_names)))
    for k in range(n):
        sim.step()
        st = sim.state()
        t[k], x[k], T[k] = st.time, d @ (st.ee_position - x0), st.tensions(mech.cable_names)
    sim.apply_force(np.zeros(mech.dof))
    sim.reset()
    return t, x, T, far


def crossing_frequency(t, x) -> float:
    z = np.nonzero((x[:-1] < 0) != (x[1:] < 0))[0]
    assert len(z) >= 4, "no oscillation"
    tz = t[z] - x[z] * (t[z + 1] - t[z]) / (x[z + 1] - x[z])
    return float(np.pi / np.mean(np.diff(tz)))


@pytest.mark.parametrize("name", SPOOLS)
def test_axial_mode_of_a_loaded_cable_is_sqrt_EA_over_L_m(name, simulator):
    """Cable a1 alone holds the 0.5 kg end-effector against a 10 N load: it rings at
    sqrt(EA/(L m_p)) within 5 % (L the cable's natural length, winch to P), and within 1 % of the
    same cable with its servo-held winch in series (k = EA/L, winch mass m_w on kp). The winch
    is held by a stiff servo (the spools ship with a soft one, see their configs)."""
    sim = simulator(name, servo_kp=1e6, servo_kv=180.0, timestep=5e-4)
    mech = sim.mech
    t, x, T, far = loaded_cable_oscillation(sim, 0, load=10.0, pluck=0.5)
    w = crossing_frequency(t, x)
    EA, m = float(mech.config["cable_stiffness"]), mech.end_effector_mass
    L = sim.cables[0].natural_length
    bare = np.sqrt(EA / (L * m))
    k = EA / L
    M, K = np.diag([m, mech.actuator_mass]), np.array([[k, k], [k, k + sim.kp]])
    in_series = float(np.sqrt(np.min(np.linalg.eigvals(np.linalg.solve(M, K)).real)))
    print(f"{name}: L = {L:.4f} m, simulated {w:.2f} rad/s, sqrt(EA/(L m)) {bare:.2f} ({100 * (w / bare - 1):+.2f} %), "
          f"with the servo-held winch {in_series:.2f} ({100 * (w / in_series - 1):+.2f} %)")
    assert w == pytest.approx(bare, rel=0.05)
    assert w == pytest.approx(in_series, rel=0.01)
    # the paid-out cable stays slack: exactly no force, its damper included
    assert np.all(T[:, far] == 0.0)


@pytest.mark.parametrize("name", ALL_MECHANISMS)
def test_default_step_is_stable_over_the_workspace(name):
    """One step's linearised transition (mjd_transitionFD) has spectral radius <= 1 at the
    reference pose and at five random poses, at the mechanism's default step; the simulator
    notes nothing. A step twice too long is noted."""
    from cableloop_sim.physics import Simulator
    from cableloop_sim.physics.builder import STABILITY_TOLERANCE, step_stability

    mech = load_mechanism(name)
    sim = Simulator(mech)
    assert not [n for n in sim.notes if "unstable" in n], sim.notes
    P = random_poses(mech, 5, np.random.default_rng(12), shrink=0.8)
    if name.startswith("planar_three_loop"):
        P = P[mech.reachable(P)]
    for p in [mech.home, *P]:
        sim.reset(p)
        rho = step_stability(sim.model, sim.data)
        assert rho <= 1.0 + STABILITY_TOLERANCE, (p, rho)
    if name in ("planar_symmetric", "planar_decoupled"):  # the two whose step is set by light bodies
        long = Simulator(mech, timestep=4 * sim.timestep)
        assert any("unstable" in n for n in long.notes), long.notes


@pytest.mark.parametrize("name", ALL_MECHANISMS)
def test_guides_have_hard_stops_beyond_the_workspace(name):
    """Every guide (slider, winch, spring carriage, connector) has a hard stop at each end of
    its rail (a limited joint: a slider's travel, a spring's stroke), and the stops are beyond
    every actuator position and spring deformation the inverse kinematics asks for over the
    workspace, so they never act while the robot works."""
    import mujoco

    from cableloop_sim.physics import Simulator

    mech = load_mechanism(name)
    sim = Simulator(mech)
    m = sim.model
    rng = {}
    for j in range(m.njnt):
        jn = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        if jn.startswith("ee_"):
            assert not m.jnt_limited[j]
            continue
        assert m.jnt_limited[j], f"{jn} has no hard stop"
        rng[jn] = m.jnt_range[j]
    P = random_poses(mech, 200, np.random.default_rng(3), shrink=0.98)
    if name.startswith("planar_three_loop"):
        P = P[mech.reachable(P)]
    kin = mech.inverse_kinematics(P)
    needs = [(sim.actuator_names, kin.actuators)]
    if sim.spring_names:
        needs.append((sim.spring_names, kin.spring_deformations))
    for names, values in needs:
        for k, jn in enumerate(names):
            lo, hi = rng[jn]
            assert lo < values[:, k].min() and values[:, k].max() < hi, (jn, lo, hi)


def test_servo_holds_against_its_hard_stop_at_its_force_limit_and_lets_go(simulator):
    """A set-point 20 mm beyond the slider's travel: the slider stops at the end of its rail
    (the stop yields by at most a few mm at f_max), the servo force saturates at
    max_actuator_force while it presses, nothing diverges; with the set-point back inside, the
    slider returns there (a PD servo has no integrator to wind up)."""
    import mujoco

    sim = simulator("planar_symmetric")
    m = sim.model
    j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "slider1")
    hi = float(m.jnt_range[j][1])
    st = sim.reset()
    q0 = st.actuator_positions.copy()
    sim.command(q0 + [hi - q0[0] + 0.02, 0.0], effort=st.actuator_forces)
    q, f = [], []
    for _ in range(int(round(0.5 / sim.timestep))):
        sim.step()
        s = sim.state()
        q.append(s.actuator_positions[0])
        f.append(s.actuator_forces[0])
        assert np.all(np.isfinite(s.ee_position))
    q, f = np.array(q), np.array(f)
    pressing = q > hi - 1e-3
    assert pressing.mean() > 0.2  # it got there and stayed a while
    assert q.max() < hi + 0.003  # stopped, nowhere near the set-point
    assert np.all(f[pressing] == pytest.approx(sim.max_actuator_force, abs=1e-9))  # saturated
    sim.command(q0, effort=st.actuator_forces)
    sim.settle(max_time=10.0)
    assert np.abs(sim.state().actuator_positions - q0).max() < 1e-4
    sim.reset()


def test_without_feed_forward_the_sliders_sit_within_f_over_kp_of_their_set_points(simulator):
    """With kp = 1e6 N/m a 40 N static slider force costs 40 um of servo error (it was 1-5 mm at
    the former 2 kN/m), i.e. the servo is far stiffer than the cables it drives."""
    sim = simulator("planar_symmetric")
    mech = sim.mech
    assert sim.kp >= 1e5
    p = np.array([0.12, 0.1])
    st = sim.reset(p)
    q = st.actuator_positions
    sim.command(q)  # no feed-forward
    sim.settle()
    err = np.abs(sim.state().actuator_positions - q)
    f_m = np.abs(mech.statics(p).actuator_forces)
    assert np.all(err <= 1.05 * f_m / sim.kp) and err.max() < 1e-4
    sim.reset()


@pytest.mark.parametrize("name", ALL_MECHANISMS)
def test_servo_recovers_from_saturation_without_chatter(name, simulator):
    """A set-point jump of 5 f_max/kp (0.2 mm at kp = 1e6 N/m) saturates the servo; once the set-point is
    back, the servo leaves saturation for good and its force changes smoothly from step to step
    (a servo too stiff for its step would flip between +-f_max), while the cables ring; the
    slider returns to within 1 um of its set-point."""
    sim = simulator(name)
    mech = sim.mech
    fmax = sim.max_actuator_force
    st0 = sim.reset()
    jump = np.zeros(len(mech.actuator_names))
    jump[0] = 5 * fmax / sim.kp
    sim.command(st0.actuator_positions + jump, effort=st0.actuator_forces)
    peak = 0.0
    for _ in range(int(round(0.005 / sim.timestep))):
        sim.step()
        peak = max(peak, abs(sim.state().actuator_forces[0]))
    assert peak == pytest.approx(fmax)
    sim.command(st0.actuator_positions, effort=st0.actuator_forces)
    sim.step(int(round(0.1 / sim.timestep)))
    f = []
    for _ in range(int(round(0.1 / sim.timestep))):
        sim.step()
        f.append(sim.state().actuator_forces.copy())
    f = np.array(f)
    assert np.all(np.abs(f) < fmax)
    assert np.abs(np.diff(f, axis=0)).max() < 0.25 * fmax
    sim.settle(max_time=10.0)
    assert np.abs(sim.state().actuator_positions - st0.actuator_positions).max() < 1e-6
    sim.reset()
