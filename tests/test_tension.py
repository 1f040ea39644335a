"""Tension distributions of the redundant mechanisms (issue 10): minimum_norm, Pott's closed form
(improved), and the bounded least squares about t_m (``reference``, the default). Checked against
the equilibrium W t + f = 0, the window, the formula t = t_m - W^+ (W t_m + f) computed here with
numpy's pseudo-inverse, scipy's QP, and continuity along a line."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import ConfigError, load_mechanism
METHODS = ("minimum_norm", "closed_form", "reference")  # cableloop_sim.tension.METHODS
from helpers import random_poses

REDUNDANT = ["planar_four_spool", "planar_three_loop", "spatial_six_spool"]


def structure(mech, P):
    """W (N, d, m) with W t + f = 0, recomputed from the geometry: spools pull P along the unit
    vectors to their pulleys; loop i pulls along -u_i = s_i1 + s_i2 (Eq. 2.19)."""
    S = mech.anchors[None] - P[:, None, :]
    S /= np.linalg.norm(S, axis=2, keepdims=True)
    if mech.family == "planar_three_loop":
        S = S.reshape(P.shape[0], 3, 2, 2).sum(axis=2)
    return S.transpose(0, 2, 1)


@pytest.mark.parametrize("name", REDUNDANT)
@pytest.mark.parametrize("method", METHODS)
def test_equilibrium_and_window_at_random_poses_and_forces(name, method, rng):
    mech = load_mechanism(name, tension_distribution=method)
    P = random_poses(mech, 400, rng, shrink=0.8)
    if hasattr(mech, "reachable"):
        P = P[mech.reachable(P)]
    F = rng.normal(scale=0.2 * mech.limits.max_tension, size=P.shape)
    st = mech.statics(P, F)
    ok = st.feasible
    assert 0.3 < ok.mean() <= 1.0
    W = structure(mech, P)
    resid = np.einsum("ndm,nm->nd", W, st.tensions) + F
    assert np.abs(resid[ok]).max() < 1e-9  # W t + f = 0
    b = mech.limits
    assert st.tensions[ok].min() >= b.min_tension - 1e-12 and st.tensions[ok].max() <= b.max_tension + 1e-12
    if method == "minimum_norm":
        assert not np.any(st.verdict.violated("distribution") & ok)


@pytest.mark.parametrize("name", REDUNDANT)
def test_closed_form_is_the_formula_where_it_lies_in_the_window_and_reference_equals_it(name, rng):
    """t = t_m - W^+ (W t_m + f), W^+ by numpy's pinv: the closed form is it exactly (to rounding)
    wherever it lies in the window, and so is the QP closest to t_m."""
    cf = load_mechanism(name, tension_distribution="closed_form")
    ref = load_mechanism(name, tension_distribution="reference")
    P = random_poses(cf, 300, rng, shrink=0.8)
    if hasattr(cf, "reachable"):
        P = P[cf.reachable(P)]
    F = rng.normal(scale=0.15 * cf.limits.max_tension, size=P.shape)
    W = structure(cf, P)
    t_m = np.full(W.shape[2], 0.5 * (cf.limits.min_tension + cf.limits.max_tension))
    assert cf.tension_reference == pytest.approx(t_m[0])
    formula = np.stack([t_m - np.linalg.pinv(W[k]) @ (W[k] @ t_m + F[k]) for k in range(len(P))])
    inside = np.all((formula > cf.limits.min_tension) & (formula < cf.limits.max_tension), axis=1)
    assert 20 < inside.sum() < len(P)  # both cases occur
    np.testing.assert_allclose(cf.statics(P[inside], F[inside]).tensions, formula[inside], rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(ref.statics(P[inside], F[inside]).tensions, formula[inside], rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("name", ["planar_three_loop", "spatial_six_spool"])
def test_reference_is_the_closest_admissible_tension_to_t_m(name, rng):
    """Against scipy's trust-constr on min |t - t_m|^2, W t + f = 0, lo <= t <= hi."""
    from scipy.optimize import Bounds, LinearConstraint, minimize
    mech = load_mechanism(name)
    b, t_m = mech.limits, mech.tension_reference
    P = random_poses(mech, 40, rng, shrink=0.7)
    checked = 0
    for p in P:
        f = rng.normal(scale=0.3 * b.max_tension, size=mech.dof)
        st = mech.statics(p, f)
        if not st.feasible:
            continue
        W = structure(mech, p[None])[0]
        m = W.shape[1]
        res = minimize(lambda x: (x - t_m) @ (x - t_m), np.full(m, t_m), jac=lambda x: 2 * (x - t_m),
                       hess=lambda x: 2 * np.eye(m), method="trust-constr", bounds=Bounds(b.min_tension, b.max_tension),
                       constraints=[LinearConstraint(W, -f, -f)], options={"gtol": 1e-12, "xtol": 1e-12, "maxiter": 5000})
        np.testing.assert_allclose(st.tensions, res.x, atol=1e-4)  # trust-constr's own accuracy
        checked += 1
    assert checked >= 10


def test_the_improved_closed_form_fixes_the_component_furthest_outside(rng):
    """Where the formula leaves the window, the improved method puts its worst component on that
    bound and solves the others by the formula for the remaining cables (recomputed here)."""
    mech = load_mechanism("planar_four_spool", tension_distribution="closed_form")
    lo, hi, t_m = mech.limits.min_tension, mech.limits.max_tension, mech.tension_reference
    P = random_poses(mech, 600, rng, shrink=0.8)
    F = rng.normal(scale=6.0, size=P.shape)
    W = structure(mech, P)
    done = 0
    for k in range(len(P)):
        Wk, f = W[k], F[k]
        t = t_m - np.linalg.pinv(Wk) @ (Wk @ np.full(4, t_m) + f)
        out = np.maximum(lo - t, t - hi)
        if out.max() <= 0:
            continue
        j = int(np.argmax(out))
        fixed = lo if t[j] < lo else hi
        keep = [i for i in range(4) if i != j]
        rest = -f - Wk[:, j] * fixed
        tk = t_m + np.linalg.pinv(Wk[:, keep]) @ (rest - Wk[:, keep] @ np.full(3, t_m))
        if tk.min() < lo or tk.max() > hi:
            continue  # a second pass is needed: covered by the equilibrium test
        expect = np.empty(4)
        expect[j], expect[keep] = fixed, tk
        st = mech.statics(P[k], F[k])
        assert st.feasible
        np.testing.assert_allclose(st.tensions, expect, atol=1e-9)
        done += 1
    assert done >= 10


LINES = {  # (start, end, external force): lines inside the workspace on which some cable reaches a bound
    "planar_four_spool": ([-0.2, -0.15], [0.2, 0.15], [8.0, 4.0]),
    "planar_three_loop": ([-0.12, -0.08], [0.1, 0.12], [30.0, 15.0]),
    "spatial_six_spool": ([-0.06, -0.05, -0.03], [0.06, 0.05, 0.04], [12.0, 6.0, -4.0]),
}
#: Stated Lipschitz bound of the tensions along those lines (N per m of travel); the smooth parts
#: reach 171 N/m (4-spool), 465 N/m (3-loop), 152 N/m (6-spool).
LIPSCHITZ = {"planar_four_spool": 400.0, "planar_three_loop": 1000.0, "spatial_six_spool": 400.0}


@pytest.mark.parametrize("name", REDUNDANT)
@pytest.mark.parametrize("method", ["closed_form", "reference"])
def test_tensions_are_continuous_along_a_line(name, method):
    """4001 poses on a line where some tension reaches its bound: the largest step between
    neighbours stays below the stated Lipschitz bound times the step (a switch of active set that
    jumped would break it by orders of magnitude), and below 1.5 x the line's own largest slope,
    measured by central differences 100 x finer at every pose."""
    mech = load_mechanism(name, tension_distribution=method)
    a, b, f = (np.asarray(x, dtype=float) for x in LINES[name])
    s = np.linspace(0.0, 1.0, 4001)[:, None]
    P = a + s * (b - a)
    st = mech.statics(P, f)
    assert st.feasible.all()
    lo, hi = mech.limits.min_tension, mech.limits.max_tension
    at_bound = np.any((np.abs(st.tensions - lo) < 1e-9) | (np.abs(st.tensions - hi) < 1e-9), axis=1)
    assert 0.01 < at_bound.mean() < 0.99  # the line does cross active-set switches
    ds = float(np.linalg.norm(b - a)) / 4000
    step = np.abs(np.diff(st.tensions, axis=0)).max()
    assert step <= LIPSCHITZ[name] * ds
    h = ds / 100 * (b - a) / np.linalg.norm(b - a)
    slope = np.abs(mech.statics(P[1:-1] + h, f).tensions - mech.statics(P[1:-1] - h, f).tensions).max() / (2 * ds / 100)
    assert step <= 1.5 * slope * ds


@pytest.mark.parametrize("name", REDUNDANT)
def test_the_default_keeps_a_preload_and_survives_a_5_N_push_in_16_directions(name):
    """At home the default distribution holds t_m (the middle of the window) in every cable, and a
    5 N push from any of 16 directions, taken by the held robot's cables, leaves every one above
    min_tension; the minimum-norm distribution sits on the floor and slackens under the same push."""
    from cableloop_sim.analysis.disturbance import push_margin
    mech = load_mechanism(name)
    b = mech.limits
    assert mech.tension_distribution == "reference"
    np.testing.assert_allclose(mech.statics(mech.home).tensions, 0.5 * (b.min_tension + b.max_tension), atol=1e-9)
    pm = push_margin(mech, mech.home[None])
    floor = load_mechanism(name, tension_distribution="minimum_norm")
    pm0 = push_margin(floor, floor.home[None])
    np.testing.assert_allclose(pm0.tensions, b.min_tension, atol=1e-9)
    for k in range(16):
        th = 2 * np.pi * k / 16
        f = 5.0 * np.array([np.cos(th), np.sin(th), 0.3][: mech.dof])
        t = pm.tensions[0] + pm.response[0] @ f
        assert t.min() >= b.min_tension and t.max() <= b.max_tension
        assert (pm0.tensions[0] + pm0.response[0] @ f).min() < b.min_tension
    assert pm.margin[0] >= 5.0 and pm0.margin[0] == 0.0


def held_equilibrium(mech, p, f):
    """The held robot under a push f, solved here: every cable keeps its rest length (actuator held)
    and stretches with stiffness k (the model's, EA/L with the servo in series), and P moves to where
    the cable forces and f balance. Returns the tensions there."""
    t0 = mech.statics(p).tensions
    k = mech._pull_stiffness(p[None])[0]
    loops = mech.family == "planar_three_loop"

    def lengths(x):
        L = np.linalg.norm(mech.anchors - x, axis=1)
        return L.reshape(3, 2).sum(axis=1) if loops else L

    L0 = lengths(p)

    def tensions(x):
        return t0 + k * (lengths(x) - L0)  # held: the rest lengths stay, a longer cable pulls harder

    def balance(x):
        return structure(mech, x[None])[0] @ tensions(x) + f

    x = p.copy()
    for _ in range(20):  # Newton, Jacobian by central differences
        h = 1e-7
        J = np.stack([(balance(x + h * e) - balance(x - h * e)) / (2 * h) for e in np.eye(len(p))], axis=1)
        step = np.linalg.solve(J, balance(x))
        x = x - step
        if np.linalg.norm(step) < 1e-13:
            break
    assert np.abs(balance(x)).max() < 1e-9
    return tensions(x)


@pytest.mark.parametrize("name", REDUNDANT)
def test_the_held_response_is_the_held_robots_equilibrium(name, rng):
    """T of ``held_response`` against the equilibrium of the held robot solved from scratch (with
    the geometric stiffness it brings), for a 0.5 N push at two poses."""
    mech = load_mechanism(name)
    for p in (mech.home, mech.home + 0.05 * (mech.footprint.upper - mech.home) * rng.uniform(-1, 1, mech.dof)):
        T = mech.held_response(p)
        for _ in range(3):
            f = rng.normal(size=mech.dof)
            f *= 0.5 / np.linalg.norm(f)
            expect = held_equilibrium(mech, p, f) - mech.statics(p).tensions
            np.testing.assert_allclose(T @ f, expect, atol=2e-3 * np.abs(expect).max())


def test_the_spool_robots_preload_is_comparable_to_the_spring_loaded_ones():
    """f_o/4 = 10 N per cable of planar_symmetric (f_o = 40 N) against 10.5 N for the 4-spool by
    default; their disturbance margins at home, 18 N and 19 N, are alike too."""
    from cableloop_sim.analysis.disturbance import push_margin
    spring = load_mechanism("planar_symmetric")
    spool = load_mechanism("planar_four_spool")
    t_spring, t_spool = spring.statics(spring.home).tensions, spool.statics(spool.home).tensions
    assert abs(t_spool.mean() / t_spring.mean() - 1) < 0.1
    m_spring, m_spool = push_margin(spring, spring.home[None]).margin[0], push_margin(spool, spool.home[None]).margin[0]
    assert abs(m_spool / m_spring - 1) < 0.1


def test_distribution_config_keys_and_errors():
    m = load_mechanism("planar_four_spool", tension_distribution="closed_form", tension_reference=5.0)
    assert m.tension_distribution == "closed_form" and m.tension_reference == 5.0
    np.testing.assert_allclose(m.statics(m.home).tensions, 5.0)
    with pytest.raises(ConfigError, match="tension_distribution.*one of minimum_norm, closed_form, reference"):
        load_mechanism("planar_four_spool", tension_distribution="pott")
    with pytest.raises(ConfigError, match="tension_reference.*must lie in"):
        load_mechanism("planar_three_loop", tension_reference=500.0)
    with pytest.raises(ConfigError, match="'tension_distribution' does not apply"):
        load_mechanism("planar_symmetric", tension_distribution="reference")


@pytest.mark.parametrize("name", REDUNDANT)
def test_dynamics_and_the_kinematics_feed_forward_use_the_same_distribution(name):
    """At rest the dynamics are the statics, and the reference generator's feed-forward is the
    dynamics of its target: the distribution is the one chosen in the config."""
    from cableloop_sim.reference import ReferenceGenerator
    from cableloop_sim.trajectory import Limits
    mech = load_mechanism(name, tension_distribution="closed_form", tension_reference=8.0)
    p = mech.home + 0.02
    still = mech.dynamics(p, np.zeros(mech.dof), np.zeros(mech.dof))
    np.testing.assert_allclose(still.tensions, mech.statics(p).tensions, atol=1e-12)
    gen = ReferenceGenerator(mech, Limits(0.2, 1.0, mech.limits.min_tension), start=p)
    sp = gen.update(0.004, 0.004)
    np.testing.assert_allclose(sp.tensions, mech.statics(p).tensions, atol=1e-12)
    assert abs(np.mean(sp.tensions) - 8.0) < 2.0
