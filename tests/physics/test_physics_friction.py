"""Pulley friction in the simulator (issue 13 §3): per-span tensions coupled at each frame pulley by
its friction law, against the analytic quasi-static model: slow motion one way then the other
(the hysteresis of the measured tensions), and the energy the sliders put into a closed cycle
against what the pulleys' friction and the carriages' dampers dissipate."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism

MU = 0.1
F_O = 40.0  # planar_symmetric's preload: the tolerances are fractions of it


def _cycle(sim, mech, periods=1.5, period=4.0, amplitude=0.05, y0=0.03, dt=0.004):
    """Drive the sliders along the inverse kinematics of x = A sin(w t) at y0 (velocity
    feed-forward), sampling every dt; returns arrays by sample."""
    sim.reset(np.array([0.0, y0]))
    n = int(round(dt / sim.timestep))
    w = 2 * np.pi / period
    out = {k: [] for k in ("t", "p", "v", "span", "beyond", "f_m", "q_dot", "feed_v", "net", "d_dot")}
    feeds = [sim.data.joint(sim.feed_joints[c]).id for c in mech.cable_names]
    feed_dofs = sim.model.jnt_dofadr[feeds]
    for k in range(int(round(periods * period / dt))):
        t = (k + 1) * dt
        p = np.array([amplitude * np.sin(w * t), y0])
        v = np.array([amplitude * w * np.cos(w * t), 0.0])
        sim.command(mech.inverse_kinematics(p).actuators, mech.jacobian(p) @ v)
        sim.step(n)
        st = sim.state()
        span = st.tensions(mech.cable_names)
        beyond = np.array([st.beyond_tensions[c] for c in mech.cable_names])
        for key, val in (("t", t), ("p", st.ee_position), ("v", st.ee_velocity), ("span", span),
                         ("beyond", beyond), ("f_m", st.actuator_forces), ("q_dot", st.actuator_velocities),
                         ("feed_v", sim.data.qvel[feed_dofs]), ("net", span - beyond),
                         ("d_dot", sim.data.qvel[sim._v_spring])):
            out[key].append(np.array(val, dtype=float))
    return {k: np.array(v) for k, v in out.items()}


@pytest.fixture(scope="module")
def run():
    from cableloop_sim.physics import Simulator
    mech = load_mechanism("planar_symmetric", pulley_friction=MU)
    sim = Simulator(mech)
    return mech, sim, _cycle(sim, mech)


def test_zero_friction_builds_todays_model(simulator):
    """mu = 0: one tendon per piece and no feed joint, exactly the model without the key."""
    from cableloop_sim.physics import build_spec
    plain = build_spec(load_mechanism("planar_symmetric")).to_xml()
    zero = build_spec(load_mechanism("planar_symmetric", pulley_friction=0.0)).to_xml()
    assert plain == zero and "feed_" not in zero and "beyond_" not in zero


def test_slow_motion_each_way_gives_the_quasi_static_tensions(run):
    """Moving one way then the other (after the first half period, while the speed is at least a
    third of its peak): the span tensions and the tensions beyond the pulleys are the analytic
    direction-dependent statics at the measured pose and velocity within 1 % of f_o, and the
    hysteresis (the same pose moving +x and -x) is there and is the model's."""
    mech, sim, r = run
    speed = np.linalg.norm(r["v"], axis=1)
    use = (r["t"] > 2.0) & (speed > speed.max() / 3)
    model = mech.statics(r["p"][use], motion=r["v"][use])
    assert np.abs(model.tensions - r["span"][use]).max() < 0.01 * F_O
    assert np.abs(model.loop_tensions[..., 0] - r["beyond"][use]).max() < 0.01 * F_O
    # the same x moving each way: the band's width, measured and modelled
    near = np.abs(r["p"][:, 0]) < 0.004
    plus, minus = use & near & (r["v"][:, 0] > 0), use & near & (r["v"][:, 0] < 0)
    assert plus.any() and minus.any()
    p_mid = np.array([0.0, r["p"][near, 1].mean()])
    each_way = [mech.statics(p_mid, motion=[d, 0.0]) for d in (1.0, -1.0)]
    for measured, modelled in ((r["span"], [f.tensions for f in each_way]),
                               (r["beyond"], [f.loop_tensions[:, 0] for f in each_way])):
        width = measured[plus].mean(axis=0) - measured[minus].mean(axis=0)
        model_width = modelled[0] - modelled[1]
        assert np.abs(model_width).max() > 0.2  # friction opens a band
        assert np.abs(width - model_width).max() < 0.1 * np.abs(model_width).max()

def test_the_sliders_work_over_a_cycle_is_what_friction_dissipates(run):
    """Over one closed cycle (the last period) the work the sliders do, the area of their
    force-displacement loops, equals the energy the pulleys' friction dissipates (the feed
    joints' T_span - T_beyond times their slip, integrated) plus the carriages' viscous losses,
    within 2 %; and the friction's share is the analytic model's dissipation integrated over the
    same motion within 5 %."""
    mech, sim, r = run
    t = r["t"]
    last = t > t[-1] - 4.0 + 1e-9
    integrate = lambda y: float(np.trapezoid(y[last], t[last]))  # noqa: E731
    work = integrate(np.einsum("na,na->n", r["f_m"], r["q_dot"]))
    friction = integrate(np.einsum("nk,nk->n", r["net"], r["feed_v"]))
    damping = integrate(float(mech.config["carriage_damping"]) * np.einsum("ns,ns->n", r["d_dot"], r["d_dot"]))
    assert friction > 0.5 * work > 0
    assert work == pytest.approx(friction + damping, rel=0.02)
    model = mech.statics(r["p"], motion=r["v"])
    rates = -np.einsum("nkd,nd->nk", mech.layout.spans(r["p"]).unit, r["v"])
    analytic = integrate(np.einsum("nk,nk->n", model.tensions - model.loop_tensions[..., 0], rates))
    assert friction == pytest.approx(analytic, rel=0.05)


def _move_and_hold(sim, mech, direction, hold=1.0, x_end=0.02, y0=0.03, dt=0.004):
    """A 2 s quintic of 0.08 m along direction d ending at x_end, then held still for ``hold`` s."""
    x0 = x_end - 0.08 * direction
    sim.reset(np.array([x0, y0]))
    n = int(round(dt / sim.timestep))
    T = 2.0
    for k in range(int(round((T + hold) / dt))):
        s = min((k + 1) * dt / T, 1.0)
        p = np.array([x0 + 0.08 * direction * (10 * s**3 - 15 * s**4 + 6 * s**5), y0])
        v = np.array([0.08 * direction * (30 * s**2 - 60 * s**3 + 30 * s**4) / T, 0.0])
        sim.command(mech.inverse_kinematics(p).actuators, mech.jacobian(p) @ v)
        sim.step(n)
    return sim.state()


def test_settled_tensions_at_rest_remember_the_direction_of_the_last_motion(run):
    """Brought to rest at one pose moving +x, then moving -x, and held 1 s: the stuck pulleys keep
    the tensions of the last slip, the analytic statics for that direction at the measured pose
    within 1 % of f_o (spans and beyond the pulleys); the two rest states at the same pose differ
    by the hysteresis band, as the model's do."""
    mech, sim, _ = run
    rest = {}
    for d in (1.0, -1.0):
        st = _move_and_hold(sim, mech, d)
        assert np.abs(st.ee_velocity).max() < 1e-4
        model = mech.statics(st.ee_position, motion=[d, 0.0])
        span = st.tensions(mech.cable_names)
        beyond = np.array([st.beyond_tensions[c] for c in mech.cable_names])
        assert np.abs(model.tensions - span).max() < 0.01 * F_O
        assert np.abs(model.loop_tensions[:, 0] - beyond).max() < 0.01 * F_O
        assert not any(st.slack.values())
        rest[d] = (beyond, model.loop_tensions[:, 0])
    measured, modelled = rest[1.0][0] - rest[-1.0][0], rest[1.0][1] - rest[-1.0][1]
    assert np.abs(modelled).max() > 1.0  # the band beyond the pulleys, about 1.6 N
    assert np.abs(measured - modelled).max() < 0.05 * np.abs(modelled).max()


def _drive(sim, mech, move, dt=0.004, hold=0.5):
    """Command the sliders along a planned move (IK of p(t), velocity feed-forward), then hold;
    the smallest span and beyond tension seen on the way, by cable."""
    n = int(round(dt / sim.timestep))
    lowest = np.full(len(mech.cable_names), np.inf)
    for k in range(int(round((move.duration + hold) / dt))):
        p, v, _ = move.sample((k + 1) * dt)
        sim.command(mech.inverse_kinematics(p).actuators, mech.jacobian(p) @ v)
        sim.step(n)
        st = sim.state()
        span = st.tensions(mech.cable_names)
        seen = np.minimum(span, [st.beyond_tensions.get(c, t) for c, t in zip(mech.cable_names, span)])
        lowest = np.minimum(lowest, seen)
    return lowest


def test_the_friction_aware_planner_rejects_what_would_slacken_a_span():
    """mu = 0.3: a goal near the bottom edge that the frictionless planner plans (every cable
    >= 1 N in its model) slackens a span beyond its pulley in the simulator; the friction-aware
    planner rejects it, and a goal it accepts runs with every span taut."""
    from cableloop_sim.physics import Simulator
    from cableloop_sim.trajectory import Limits, Move, Rejection, plan_move
    frictionless = load_mechanism("planar_symmetric")
    mech = load_mechanism("planar_symmetric", pulley_friction=0.3)
    sim = Simulator(mech)
    z, limits = np.zeros(2), Limits(f_min=1.0)
    edge = np.array([0.125, -0.233])
    planned = plan_move(frictionless, z, z, z, edge, limits)
    assert isinstance(planned, Move)
    assert isinstance(plan_move(mech, z, z, z, edge, limits), Rejection)
    sim.reset()
    assert _drive(sim, mech, planned).min() < sim.slack_tension  # a span went slack
    plain = Simulator(frictionless)
    plain.reset()
    assert _drive(plain, frictionless, planned).min() > 0.5  # without friction it stays taut
    inside = np.array([0.08, -0.1])
    accepted = plan_move(mech, z, z, z, inside, limits)
    assert isinstance(accepted, Move)
    sim.reset()
    assert _drive(sim, mech, accepted).min() > 0.5  # taut all the way (the planner kept 1 N)
