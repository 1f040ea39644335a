"""The analyses of the robots as configured (issue 10): ``disturbance_margin`` maps the largest
push, in any direction, that keeps every cable in its window with the actuators held, for each
tension distribution of a redundant robot beside the spring-loaded robots at their preload. The
independent truth is a brute-force search over push directions of the held robot's affine
tension response (itself checked against the held equilibrium in tests/test_tension.py)."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.errors import InputError


def brute_margin(mech, p, directions: np.ndarray) -> float:
    """min over push directions u of the largest rho with lo <= t_0 + rho T u <= hi for every cable."""
    b = mech.limits
    t0 = mech.statics(p).tensions
    if not mech.statics(p).feasible:
        return 0.0
    T = mech.held_response(p)
    du = directions @ T.T  # (n_dirs, m): dt/drho along each direction
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(du > 0, (b.max_tension - t0) / du, np.where(du < 0, (b.min_tension - t0) / du, np.inf))
    return float(max(room.min(), 0.0))


def directions(dof: int, n: int) -> np.ndarray:
    if dof == 2:
        th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        return np.stack([np.cos(th), np.sin(th)], axis=1)
    u = np.random.default_rng(1).normal(size=(n * 40, 3))  # dense on the sphere
    return u / np.linalg.norm(u, axis=1)[:, None]


@pytest.mark.parametrize("name", ["planar_four_spool", "planar_three_loop", "spatial_six_spool"])
def test_disturbance_margin_is_the_largest_push_in_any_direction(name):
    from cableloop_sim.report import run_analysis
    res = run_analysis("disturbance_margin", mechanism=name, quick=True)
    try:
        cases = {c["label"]: c for c in res.data["cases"]}
        spring = ("spatial_symmetric",) if name.startswith("spatial") else ("planar_symmetric", "planar_nonsymmetric")
        assert [k.split(",")[0] for k in cases] == [name] * 3 + list(spring)
        for method in ("minimum_norm", "closed_form", "reference"):
            assert f"{name}, {method}" in cases
        u = directions(load_mechanism(name).dof, 3600)
        for label, c in cases.items():
            mech = load_mechanism(c["mechanism"], **({"tension_distribution": label.split(", ")[1]}
                                                    if c["mechanism"] == name else {}))
            brute = brute_margin(mech, mech.home, u)
            assert c["home_margin"] == pytest.approx(brute, rel=2e-3, abs=1e-9), label
            assert res.summary[f"margin at home, {label} (N)"] == pytest.approx(c["home_margin"], abs=1e-4)
            # the map at a few poses of its grid: the same margin (z = 0 for the spatial robots)
            X, Y = np.meshgrid(c["x"], c["y"], indexing="ij")
            M = np.asarray(c["margin"])
            idx = np.flatnonzero(np.isfinite(M))
            assert idx.size > 0.3 * M.size
            for k in idx[:: max(1, idx.size // 6)]:
                p = np.array([X.flat[k], Y.flat[k], 0.0][: mech.dof])
                assert M.flat[k] == pytest.approx(brute_margin(mech, p, u), rel=2e-3, abs=1e-9), (label, p)
        # minimum_norm keeps a cable on the floor everywhere: no margin; the preloaded ones are alike
        m0 = np.asarray(cases[f"{name}, minimum_norm"]["margin"])
        assert np.nanmax(m0) == pytest.approx(0.0, abs=1e-9)
        # preloaded about the window's middle, the redundant robot is at least as robust as the
        # spring-loaded ones; the spool robots (window 1-20 N) alike, the 3-loop (1-100 N) more
        ref = cases[f"{name}, reference"]["home_margin"]
        ratios = [ref / cases[label]["home_margin"] for label in cases if label.startswith(spring)]
        assert min(ratios) > 0.9
        if "spool" in name:
            assert max(ratios) < 1.2
    finally:
        res.figure.clear()


def test_disturbance_margin_refuses_an_unknown_distribution():
    from cableloop_sim.report import run_analysis
    with pytest.raises(InputError, match="--distributions: expected names from minimum_norm, closed_form, reference"):
        run_analysis("disturbance_margin", options={"distributions": "pott"}, quick=True)
