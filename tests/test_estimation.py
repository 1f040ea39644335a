"""Issue 12 §1: the state estimate (stretch-aware forward kinematics) and the outer loop, in the
analytic model alone. The truth here is the model's own inverse: the stretch compensation's
coordinates at a pose, with the tensions it planned, must give that pose back (FK(IK(p)) = p)
for every family whose routing is known; the simulator comparison is
tests/physics/test_physics_estimation.py."""
from __future__ import annotations

import numpy as np
import pytest
from helpers import random_poses

from cableloop_sim import load_mechanism
from cableloop_sim.compensation import StretchCompensation
from cableloop_sim.errors import InputError, NotApplicableError
from cableloop_sim.estimation import ENCODER_FLOOR, OuterLoop, StateEstimator, sensor_std

ROUTED = ["planar_symmetric", "spatial_symmetric", "planar_nonsymmetric", "planar_four_spool",
          "spatial_six_spool", "planar_three_loop"]
PIECES = 1.7  # m: a stretching length per cable (no MuJoCo model needed for the identities)


def estimator(name: str, **kw) -> StateEstimator:
    mech = load_mechanism(name)
    return StateEstimator(mech, StretchCompensation(mech, elastic_lengths=PIECES), **kw)


@pytest.mark.parametrize("name", ROUTED)
def test_fk_of_the_compensated_coordinates_is_the_pose(name):
    est = estimator(name)
    mech = est.mech
    P = random_poses(mech, 40, np.random.default_rng(5), shrink=0.85)
    P = P[mech.in_workspace(P)][:8]
    assert len(P) >= 4
    for p in P:
        T = mech.statics(p).tensions
        q, delta = est.compensation.coordinates(p, T)
        e = est.estimate(q, delta, T, guess=mech.home)  # from home: converges from afar
        np.testing.assert_allclose(e.position, p, atol=1e-12 * mech.footprint.scale * 1e3)
        assert e.residual < 1e-3  # the coordinates fit to far below one encoder std
        # the rigid FK (no tensions) of the same coordinates is off by the stretch
        rigid = est.estimate(q, delta, None, guess=mech.home).position
        assert np.linalg.norm(rigid - p) > 1e-5


@pytest.mark.parametrize("name", ["planar_symmetric", "planar_four_spool"])
def test_rigid_fk_of_the_rigid_ik_is_the_pose_and_the_batch_agrees(name):
    est = estimator(name)
    mech = est.mech
    P = random_poses(mech, 12, np.random.default_rng(9), shrink=0.8)
    kin = mech.inverse_kinematics(P)
    home_T = np.broadcast_to(est.compensation.home_tensions, (len(P), len(mech.cable_names)))
    X, cov, res, _ = est.estimate_batch(kin.actuators, kin.spring_deformations, home_T)
    np.testing.assert_allclose(X, P, atol=1e-12)
    # and the rigid FK the library already has agrees (one of its assembly modes)
    modes = mech.forward_kinematics(kin.actuators[0]) if not mech.spring_names else None
    if modes is not None:
        assert np.min(np.linalg.norm(modes - P[0], axis=1)) < 1e-9
    assert cov.shape == (len(P), mech.dof, mech.dof) and np.all(np.linalg.eigvalsh(cov) > 0)


def test_the_covariance_is_the_linearised_spread_of_noisy_readings():
    """Monte Carlo: 4000 readings with encoder and load-cell noise; the sample covariance of the
    estimates matches (J^T C^-1 J)^-1 within 10 % (the std within 5 %)."""
    est = estimator("planar_symmetric", encoder_std=5e-6, load_cell_std=0.3)
    mech = est.mech
    p = np.array([0.08, -0.11])
    T = mech.statics(p).tensions
    q, d = est.compensation.coordinates(p, T)
    rng = np.random.default_rng(3)
    n = 4000
    Q = q + rng.normal(0, 5e-6, (n, 2))
    D = d + rng.normal(0, 5e-6, (n, 2))
    TT = T + rng.normal(0, 0.3, (n, 4))
    X, cov, res, _ = est.estimate_batch(Q, D, TT, guess=p)
    sample = np.cov((X - p).T)
    np.testing.assert_allclose(np.sqrt(np.diag(sample)), np.sqrt(np.diag(cov[0])), rtol=0.05)
    np.testing.assert_allclose(sample, cov[0], atol=0.1 * np.abs(cov[0]).max())
    assert np.abs(X.mean(axis=0) - p).max() < 4 * np.sqrt(np.diag(cov[0])).max() / np.sqrt(n)
    assert 0.9 < np.sqrt(np.mean(res ** 2)) < 1.1  # residuals in encoder stds: about 1
    # load cells matter: without their noise the spread is smaller
    small = StateEstimator(mech, est.compensation, encoder_std=5e-6, load_cell_std=0.0)
    assert np.trace(small.measurement_covariance(p[None])[0]) < np.trace(est.measurement_covariance(p[None])[0])


def test_sensor_std_from_the_config_and_bad_input():
    mech = load_mechanism("planar_symmetric", encoder_noise=3e-6, encoder_resolution=1e-5, load_cell_noise=0.1)
    enc, cell = sensor_std(mech.config)
    assert enc == pytest.approx(np.hypot(3e-6, 1e-5 / np.sqrt(12)))
    assert cell == pytest.approx(0.1)
    assert sensor_std(load_mechanism("planar_symmetric").config) == (ENCODER_FLOOR, 0.0)
    est = StateEstimator(mech, StretchCompensation(mech, elastic_lengths=PIECES))
    with pytest.raises(InputError, match="spring deformations"):
        est.estimate([0.0, 0.0])
    with pytest.raises(InputError, match="not finite"):
        est.estimate([np.nan, 0.0], [0.0, 0.0])
    with pytest.raises(InputError, match="encoder_std"):
        StateEstimator(mech, est.compensation, encoder_std=0.0)


def test_planar_decoupled_has_no_estimate_and_says_why():
    mech = load_mechanism("planar_decoupled")
    with pytest.raises(NotApplicableError, match="routing"):
        StateEstimator(mech, None)


def test_the_outer_loop_integrates_only_at_rest_and_stays_bounded():
    loop = OuterLoop(2, gain=2.0, limit=0.001)
    ref, est = np.array([0.1, 0.0]), np.array([0.1, -0.0002])
    c = loop.update(ref, est, 0.1)
    np.testing.assert_allclose(c, [0.0, 2.0 * 0.1 * 0.0002])
    np.testing.assert_array_equal(loop.update(ref, est, 0.1, resting=False), c)  # held while moving
    for _ in range(1000):
        c = loop.update(ref, ref - [0.0, 0.01], 0.1)
    assert np.linalg.norm(c) == pytest.approx(0.001) and loop.saturated
    loop.set_gains(2.0, 0.0005)
    assert np.linalg.norm(loop.correction) == pytest.approx(0.0005)
    c = loop.update(ref, [np.nan, 0.0], 0.1)  # a bad estimate changes nothing
    assert np.all(np.isfinite(c))
    with pytest.raises(InputError):
        OuterLoop(2, gain=-1.0)
    loop.reset()
    assert not np.any(loop.correction)


def test_the_outer_loop_removes_a_static_error_the_estimate_sees_without_overshoot():
    """A plant whose static error is a constant offset b (p = c + r - b): the discrete integral
    at gain 1/s and 50 Hz converges monotonically (first order, no oscillation)."""
    loop = OuterLoop(2, gain=1.0, limit=0.01)
    ref, b = np.array([0.05, 0.02]), np.array([0.0008, -0.0003])
    errs = []
    for _ in range(500):  # 10 s
        p = ref + loop.correction - b
        errs.append(np.linalg.norm(ref - p))
        loop.update(ref, p, 0.02)
    errs = np.array(errs)
    assert np.all(np.diff(errs) <= 1e-15) and errs[-1] < 1e-4 * errs[0]
