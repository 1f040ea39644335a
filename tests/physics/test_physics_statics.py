"""Statics of the simulated robot against the analytic model (``mech.statics``): settled cable
tensions, spring forces and actuator forces (Eqs. 3.10/3.11, 3.32, 3.37/3.38, 3.42, 4.8-4.12),
and one-sided cables that go slack exactly where the model says a tension would be negative."""
from __future__ import annotations

import numpy as np
import pytest

from physics_helpers import SPRING_LOADED

N_POSES = 32
#: Cable damping (N s) of the settling tests. Equilibria do not depend on damping; the shipped
#: cables' realistic 2.5 N s leaves some near-singular directions (e.g. planar_nonsymmetric near
#: its lower edge, where both a-cables are nearly horizontal) with 0.4 % of critical damping, so
#: a 5 cm/s knock would ring for tens of seconds before the equilibrium can be read.
SETTLING_DAMPING = 50.0


def workspace_poses(mech, n, rng, f_ext=None):
    """Seeded poses inside the static workspace (tensions >= 0 for the force), whose actuator
    forces are inside the sliders' limit (the robot's servos saturate at max_actuator_force)."""
    lo, hi = mech.footprint.lower, mech.footprint.upper
    P = rng.uniform(lo, hi, size=(40 * n, mech.dof))
    P = P[mech.footprint.margin(P) > 1e-3 * mech.footprint.scale]
    P = P[mech.in_workspace(P, f_ext_box=None if f_ext is None else np.abs(f_ext))]
    st = mech.statics(P, f_ext)
    ok = st.feasible & np.all(np.abs(st.actuator_forces) <= 0.95 * float(mech.config["max_actuator_force"]), axis=1)
    P = P[ok]
    assert len(P) >= n, f"only {len(P)} poses in the workspace of {mech.name}"
    return P[:n]


@pytest.mark.parametrize("with_force", [False, True], ids=["no_load", "external_force"])
@pytest.mark.parametrize("name", SPRING_LOADED)
def test_settled_forces_match_the_statics_within_1_percent_of_fo(name, with_force, simulator):
    sim = simulator(name, cable_damping=SETTLING_DAMPING)
    mech = sim.mech
    f_o = mech.preload
    f_ext = (np.array([0.1, -0.06, 0.04])[: mech.dof] * f_o) if with_force else None
    P = workspace_poses(mech, N_POSES, np.random.default_rng(2024 + with_force), f_ext)
    sim.apply_force(np.zeros(mech.dof) if f_ext is None else f_ext)
    got = {k: [] for k in ("p", "t", "fm", "fs")}
    kick = np.random.default_rng(3).normal(size=(len(P), mech.dof))
    for p, v in zip(P, kick):
        sim.reset(p)
        sim.set_ee_velocity(0.05 * v / np.linalg.norm(v))  # knocked off its equilibrium, it returns
        sim.settle()
        st = sim.state()
        got["p"].append(st.ee_position)
        got["t"].append(st.tensions(mech.cable_names))
        got["fm"].append(st.actuator_forces)
        got["fs"].append(st.spring_forces)
    got = {k: np.array(v) for k, v in got.items()}
    ref = mech.statics(got["p"], f_ext)  # at the settled poses, one vectorised call
    err = {"tensions": np.abs(got["t"] - ref.tensions).max(), "actuator forces": np.abs(got["fm"] - ref.actuator_forces).max(),
           "spring forces": np.abs(got["fs"] - ref.spring_forces).max()}
    print(f"{name} {'f_ext' if with_force else 'no load'}: max errors / f_o", {k: f"{v / f_o:.2e}" for k, v in err.items()})
    for what, e in err.items():
        assert e <= 0.01 * f_o, f"{what}: {e:.4g} N > 1 % of f_o"
    # the end-effector settles where it was put (stretch-compensated set-points)
    assert np.abs(got["p"] - P).max() < 2e-4 * mech.footprint.scale


def test_cables_go_slack_where_the_statics_predict_a_negative_tension(simulator):
    """planar_symmetric with kr/f_o = 10, near the corners: exactly the cable the model names
    carries no tension (it is slack for the whole second after settling), every other one is
    taut. Beyond the workspace the end-effector is not held at p any more (it drifts along the
    slack loop's free direction), which is the physics of a one-sided cable."""
    r, f_o = 0.25, 40.0
    sim = simulator("planar_symmetric", stiffness=10 * f_o / r)
    mech = sim.mech
    rng = np.random.default_rng(11)
    P = rng.uniform(-0.95 * r, 0.95 * r, size=(4000, 2))
    P = P[(np.abs(P) > 0.6 * r).all(axis=1)]
    t = mech.statics(P).tensions
    one = ((t < -0.05 * f_o).sum(axis=1) == 1) & ((t > 0.05 * f_o) | (t < -0.05 * f_o)).all(axis=1)
    P, t = P[one], t[one]
    picks = [np.nonzero(np.argmin(t, axis=1) == j)[0][:2] for j in range(4)]  # each cable, twice
    idx = np.concatenate(picks)
    assert len(idx) == 8
    for p, tp in zip(P[idx], t[idx]):
        expected = mech.cable_names[int(np.argmin(tp))]
        sim.reset(p)
        flags = []
        for _ in range(50):
            sim.step(20)
            flags.append(sim.tensions() < sim.slack_tension)
        flags = np.array(flags)
        slack_names = [c for c, f in zip(mech.cable_names, flags.all(axis=0)) if f]
        ever = [c for c, f in zip(mech.cable_names, flags.any(axis=0)) if f]
        assert slack_names == [expected] and ever == [expected], (p, tp, slack_names, ever)
        assert sim.state().slack == {c: c == expected for c in mech.cable_names}


@pytest.mark.parametrize("name", ["planar_four_spool", "spatial_six_spool", "planar_three_loop"])
def test_redundant_mechanisms_settle_on_the_commanded_tension_distribution(name, simulator):
    """Spools and ch. 2 loops are redundant: the tensions follow the feed-forward (the model's
    minimum-norm distribution) because the set-points are stretch-compensated."""
    sim = simulator(name)
    mech = sim.mech
    P = workspace_poses(mech, 12, np.random.default_rng(5))
    T = []
    pos = []
    for p in P:
        st = sim.reset(p)
        T.append(st.tensions(mech.cable_names))
        pos.append(st.ee_position)
    ref = mech.statics(np.array(pos))
    assert np.abs(np.array(T) - ref.tensions).max() < 1e-3 * float(mech.config["max_tension"])
