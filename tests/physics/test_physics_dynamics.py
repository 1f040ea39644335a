"""Bandwidth (ch. 6): p(t) = A sin(wt) d with k = 0 and carriages of 0.4 % of m_p (the thesis
neglects them), simulated at a 0.25 ms step: a 2 g carriage between two 1e5 N/m cable pieces
rings at about 1.2 kHz, too fast for the default 0.5 ms step (``Simulator.notes`` says so). The amplitude is ramped in over two periods (physics-notes 3: the thesis's
omega_max is a periodic steady state); the sliders follow the inverse kinematics with the
velocity set-points and the feed-forward actuator forces of ``mech.dynamics``. No cable goes
slack at 0.9 omega_max, one does at 1.15 omega_max, for Eq. 6.22 (edge normal), 6.36 (diagonal)
and 6.42/6.43 (spatial, face normal)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from cableloop_sim import closed_forms as cf

RAMP, STEADY = 2, 3  # periods


@dataclass
class Run:
    first_slack: tuple[float, str] | None  # (time, cable) of the first slack step
    steady_min: np.ndarray  # simulated minimum tension per cable over the steady periods
    model_min: np.ndarray  # the same from mech.dynamics along the commanded trajectory
    model_negative: set[str]  # cables whose model tension goes negative at some time


def sinusoid(sim, direction, amplitude, omega) -> Run:
    mech = sim.mech
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    h, T = sim.timestep, 2 * np.pi / omega
    Tr = RAMP * T
    t = h * np.arange(1, int(round((RAMP + STEADY) * T / h)) + 1)
    ramp = t < Tr
    s = np.where(ramp, 0.5 * (1 - np.cos(np.pi * t / Tr)), 1.0)  # smooth envelope and its derivatives
    sd = np.where(ramp, 0.5 * np.pi / Tr * np.sin(np.pi * t / Tr), 0.0)
    sdd = np.where(ramp, 0.5 * (np.pi / Tr) ** 2 * np.cos(np.pi * t / Tr), 0.0)
    sn, cs = np.sin(omega * t), np.cos(omega * t)
    x = amplitude * s * sn
    xd = amplitude * (sd * sn + s * omega * cs)
    xdd = amplitude * (sdd * sn + 2 * sd * omega * cs - s * omega**2 * sn)
    P, V, A = x[:, None] * d, xd[:, None] * d, xdd[:, None] * d
    q = mech.inverse_kinematics(P).actuators
    qd = np.einsum("nai,ni->na", mech.jacobian(P), V)
    dyn = mech.dynamics(P, V, A)
    sim.reset()
    steady = t >= Tr + T  # one settling period after the ramp
    low = np.full(len(mech.cable_names), np.inf)
    first = None
    for k in range(len(t)):
        sim.command(q[k], qd[k], dyn.actuator_forces[k])
        sim.step()
        tk = sim.tensions()
        if first is None and np.any(tk < sim.slack_tension):
            first = (float(t[k]), mech.cable_names[int(np.argmin(tk))])
        if steady[k]:
            low = np.minimum(low, tk)
    negative = {c for c, m in zip(mech.cable_names, dyn.tensions.min(axis=0)) if m < 0}
    return Run(first, low, dyn.tensions[steady].min(axis=0), negative)


#: Fraction of the closed forms' amplitude simulated (the frame stops sit 0.1 % inside the footprint).
INSIDE_THE_FRAME = 0.98

CASES = {
    "planar_edge_normal_6_22": ("planar_symmetric", lambda m: ([1, 0], m.half_width,
                                cf.eq6_22_omega_max(m.preload, m.end_effector_mass, m.half_width))),
    "planar_diagonal_6_36": ("planar_symmetric", lambda m: ([1, 1], m.half_width,
                             cf.eq6_36_omega_max(m.preload, m.end_effector_mass, m.half_width))),
    "spatial_face_normal_6_42": ("spatial_symmetric", lambda m: ([1, 1, 1], m.circumradius / np.sqrt(3),
                                 cf.eq6_43_omega_max(m.preload, m.end_effector_mass, m.circumradius))),
}


@pytest.mark.parametrize("case", list(CASES))
def test_no_cable_slackens_below_omega_max_and_one_does_above(case, simulator):
    name, setup = CASES[case]
    sim = simulator(name, stiffness=0.0, carriage_mass=0.002, timestep=2.5e-4)
    mech = sim.mech
    direction, amplitude, w_max = setup(mech)
    assert mech.carriage_mass <= 0.01 * mech.end_effector_mass
    # the closed form is the model's own slack frequency
    assert mech.max_trajectory_frequency(direction, amplitude) == pytest.approx(w_max, rel=2e-3)
    # The closed forms take the amplitude to the footprint's edge, where the simulated robot's
    # frame stops are (issue 9: the frame is solid); the simulation runs just inside them, at
    # the model's omega_max for that amplitude.
    amplitude *= INSIDE_THE_FRAME
    w_max = mech.max_trajectory_frequency(direction, amplitude)

    below = sinusoid(sim, direction, amplitude, 0.9 * w_max)
    print(f"{case}: 0.9 w_max: simulated min tensions {np.round(below.steady_min, 3)}, model {np.round(below.model_min, 3)}")
    assert below.first_slack is None, below.first_slack
    assert np.all(below.steady_min > 0.02 * mech.preload)
    # supplementary: the steady-state minimum tension is the model's (Eq. 6.13) within 2 % of f_o
    assert np.abs(below.steady_min - below.model_min).max() < 0.02 * mech.preload

    above = sinusoid(sim, direction, amplitude, 1.15 * w_max)
    print(f"{case}: 1.15 w_max: first slack {above.first_slack}, model negative {sorted(above.model_negative)}")
    assert above.first_slack is not None
    assert above.first_slack[1] in above.model_negative
    assert np.any(above.steady_min < sim.slack_tension)
