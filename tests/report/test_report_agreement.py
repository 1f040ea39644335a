"""The numbers behind the figures agree with the library at sampled points (recomputed here
directly through the public API, not through the report's helpers)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cableloop_sim import closed_forms as cf
from cableloop_sim import load_mechanism
from cableloop_sim.analysis import boundary_along, disk_average_rf, footprint_grid, plane_grid
from cableloop_sim.families.decoupled_dynamics import THESIS_FIGURES, THESIS_OMEGA, CompliantAxis
from cableloop_sim.report import run_analysis
from cableloop_sim.report.mechanisms import load_any

SQ2 = math.sqrt(2.0)
UNIT = dict(half_side=1.0, preload=1.0, stiffness=0.0, end_effector_mass=1.0, actuator_mass=0.0,
            carriage_mass=0.0, min_tension=0.0)
SPATIAL = dict(circumradius=1.0, preload=1.0, stiffness=0.0, end_effector_mass=1.0, actuator_mass=0.0,
               carriage_mass=0.0, min_tension=0.0)


def sample(rng, mask, k=25):
    idx = np.argwhere(mask)
    return idx[rng.choice(len(idx), size=min(k, len(idx)), replace=False)]


# ----------------------------------------------------------------------------- chapter 3
def test_workspace_maps_are_the_library_statics(rng):
    res = run_analysis("workspace_symmetric", options={"kr_fo": "inf,2", "grid": 17})
    for case in res.data["cases"]:
        mech = load_mechanism("planar_symmetric", **{**UNIT, "preload": case["preload"], "stiffness": case["stiffness"]})
        grid = footprint_grid(mech, 17)
        X, Y = np.meshgrid(*grid.axes, indexing="ij")
        inside = grid.reshape(grid.inside)
        for i, j in sample(rng, inside):
            p = np.array([X[i, j], Y[i, j]])
            assert bool(case["workspace"][i, j]) == bool(mech.in_workspace(p))
            t = mech.statics(p).tensions
            for c, name in enumerate(mech.cable_names):
                assert case["tensions"][name][i, j] == pytest.approx(t[c], abs=1e-12)
    assert res.data["cases"][0]["fraction"] < res.data["cases"][1]["fraction"]  # f_o = 0 is the small one


def test_force_box_tensions_are_the_worst_corner_and_the_diagonal_is_eq3_74(rng):
    res = run_analysis("workspace_force_box", options={"rho": "0.1", "grid": 13})
    case = res.data["cases"][0]
    mech = load_mechanism("planar_symmetric", **{**UNIT, "stiffness": SQ2})
    grid = footprint_grid(mech, 13)
    X, Y = np.meshgrid(*grid.axes, indexing="ij")
    corners = np.array([[a, b] for a in (-0.1, 0.1) for b in (-0.1, 0.1)])
    for i, j in sample(rng, grid.reshape(grid.inside), 10):
        p = np.array([X[i, j], Y[i, j]])
        t = np.min([mech.statics(p, f).tensions for f in corners], axis=0)
        assert [case["tensions"][n][i, j] for n in mech.cable_names] == pytest.approx(t, abs=1e-12)
        assert bool(case["workspace"][i, j]) == bool(mech.in_workspace(p, 0.1))
    assert case["diagonal_x_lim"] == pytest.approx(0.717157, abs=1e-6)
    assert case["eq3_74_x_lim"] == pytest.approx(1 - 2 * SQ2 * 0.1, abs=1e-9)


def test_xlim_rho_points_are_boundary_along_and_eq3_70():
    res = run_analysis("xlim_rho", options={"gamma": "1", "points": 4})
    sq = res.data["square"]
    mech = load_mechanism("planar_symmetric", **UNIT)
    for rho, x in zip(sq["rho_points"], sq["model_x_lim"]):
        f = -rho * np.array([1.0, -1.0])
        assert x == pytest.approx(boundary_along(mech, [1.0, -1.0], f_ext_box=np.stack([f, f])) / SQ2, abs=1e-12)
        if rho > (SQ2 - 1) / 4:
            assert x == pytest.approx(cf.eq3_70_x_lim(rho), abs=1e-8)
    rect = res.data["rectangles"][0]  # gamma = 1 under f = rho (1, -1) is the square again
    np.testing.assert_allclose(rect["x_lim"][rect["rho"] < 0.35], [
        boundary_along(mech, [1.0, -1.0], f_ext_box=np.stack([-r * np.array([1.0, -1.0])] * 2)) / SQ2
        for r in rect["rho"][rect["rho"] < 0.35]], atol=1e-12)


def test_simple_spool_concept_equals_the_nonsymmetric_workspace_at_k0():
    """Fig. 3.2(a) and Fig. 3.8(a) are the same workspace (Sec. 3.3), a check of the Fig. 3.1(a) model."""
    a = run_analysis("workspace_simple_spool", options={"kr_fo": "0", "grid": 21}).data["cases"][0]["workspace"]
    b = run_analysis("workspace_nonsymmetric", options={"kr_fo": "0", "grid": 21}).data["cases"][0]["workspace"]
    assert np.array_equal(a, b) and 0.3 < a.mean() < 0.9


# ----------------------------------------------------------------------------- chapter 4
def test_spatial_section_is_in_workspace_on_the_plane(rng):
    res = run_analysis("spatial_sections", options={"qs": "0", "grid": 15})
    mech = load_mechanism("spatial_symmetric", **SPATIAL)
    grid = plane_grid(mech, 0, 0.0, 15)
    ws = res.data["cases"][0]["workspace"]
    for i, j in sample(rng, grid.reshape(grid.inside), 30):
        p = grid.points[np.ravel_multi_index((i, j), grid.shape)]
        assert bool(ws[i, j]) == bool(mech.in_workspace(p))


def test_3d_boundary_radii_are_workspace_boundaries():
    res = run_analysis("spatial_workspace_3d", options={"qs": "0", "qf": "0", "n_theta": 4, "n_phi": 6})
    R = res.data["cases"][0]["radii"]
    mech = load_mechanism("spatial_symmetric", **SPATIAL)
    th, ph = res.data["theta"], res.data["phi"]
    for i, t in enumerate(th):
        for j, f in enumerate(ph):
            d = np.array([np.sin(t) * np.cos(f), np.sin(t) * np.sin(f), np.cos(t)])
            assert R[i, j] == pytest.approx(boundary_along(mech, d), abs=1e-6)
    w = np.sin(th)[:, None] * np.ones((1, len(ph)))
    w *= 4 * np.pi / w.sum()
    assert res.data["cases"][0]["volume"] == pytest.approx(np.sum(R**3 / 3 * w), rel=1e-12)
    assert 0.3 < res.data["cases"][0]["fraction"] < 0.7  # "a ball with six bumps" inside the octahedron


def test_xlim_qs_points_and_threshold():
    res = run_analysis("xlim_qs", options={"points": 4})
    for q, x in zip(res.data["qs_points"], res.data["model_x_lim"]):
        mech = load_mechanism("spatial_symmetric", **{**SPATIAL, "stiffness": q})
        assert x == pytest.approx(-boundary_along(mech, [-1.0, 0.0, 0.0]), abs=1e-12)
        if -1.45 < q < 3:  # monotone branch of (4.32)
            assert cf.eq4_32_qs(x) == pytest.approx(q, abs=1e-6)
    assert res.data["qs_threshold"] == pytest.approx(-1.464435, abs=1e-5)


# ----------------------------------------------------------------------------- chapter 5
def test_force_sets_and_rf_are_the_library_zonotopes():
    res = run_analysis("force_sets_planar", options={"poses": "0.4,0.3;-0.2,0.5"})
    loop = load_mechanism("planar_symmetric", **{**UNIT, "preload": 2.0})
    spool = load_mechanism("planar_four_spool", half_side=1.0, min_tension=0.0, max_tension=1.0, end_effector_mass=1.0)
    for p, L, S in zip(res.data["poses"], res.data["loop"], res.data["spool"]):
        np.testing.assert_allclose(L["vertices"], loop.available_force_set(p, 0.0), atol=1e-12)
        np.testing.assert_allclose(S["vertices"], spool.available_force_set(p, 0.0, 1.0), atol=1e-12)
        assert L["r_f"] == pytest.approx(loop.max_isotropic_force(p, 0.0))
        assert S["r_f"] >= L["r_f"]  # Sec. 5.2.1.2: the spool does at least as well off the centre


def test_rf_maps_are_max_isotropic_force(rng):
    res = run_analysis("rf_maps", options={"grid": 11})
    loop = load_mechanism("planar_symmetric", **{**UNIT, "preload": 2.0})
    spool = load_mechanism("planar_four_spool", half_side=1.0, min_tension=0.0, max_tension=1.0, end_effector_mass=1.0)
    grid = footprint_grid(loop, 11)
    X, Y = np.meshgrid(*grid.axes, indexing="ij")
    for i, j in sample(rng, grid.reshape(grid.inside), 20):
        p = [X[i, j], Y[i, j]]
        assert res.data["loop_rf"][i, j] == pytest.approx(loop.max_isotropic_force(p, 0.0), abs=1e-12)
        assert res.data["spool_rf"][i, j] == pytest.approx(spool.max_isotropic_force(p, 0.0, 1.0), abs=1e-12)
    assert res.data["loop_rf"][5, 5] == pytest.approx(1.0)  # the centre (Sec. 5.2)


def test_mean_rf_curve_is_disk_average_rf():
    res = run_analysis("mean_rf", options={"points": 3, "n": 8, "rho": "0.8"})
    curve = res.data["curves"][0]
    for d, v in zip(res.data["kr_fo"], curve["mean_rf"]):
        mech = load_mechanism("planar_symmetric", **{**UNIT, "preload": 2.0, "stiffness": d * 2.0})
        assert v == pytest.approx(disk_average_rf(mech, 0.8, 0.0, None, "polar", 8), abs=1e-12)
    assert curve["mean_rf"][0] > curve["mean_rf"][-1]  # Fig. 5.7: negative stiffness is better


# ----------------------------------------------------------------------------- chapter 6
def test_bandwidth_points_are_the_slack_search_and_the_closed_forms():
    res = run_analysis("bandwidth_edge", options={"mpr": "2", "mass": "1", "points": 2})
    c = res.data["vs_preload"][0]
    for fo, w in zip(c["f_o_points"], c["slack_search"]):
        mech = load_mechanism("planar_symmetric", **{**UNIT, "preload": fo, "end_effector_mass": 2.0})
        assert w == pytest.approx(mech.max_trajectory_frequency([1.0, 0.0], 1.0), rel=1e-12)
        assert w == pytest.approx(cf.eq6_22_omega_max(fo, 2.0, 1.0), rel=1e-6)
    c = res.data["vs_d"][0]
    for d, w in zip(c["d_points"], c["slack_search"]):
        assert w == pytest.approx(cf.eq6_26_omega_max(1.0, 1.0, 1.0, d), rel=1e-6)


def test_trajectory_forces_touch_zero_at_omega_max():
    res = run_analysis("trajectory_forces", options={"d": "1", "k_diagonal": "-1.5", "samples": 721})
    for c in res.data["cases"]:
        assert -1e-9 < np.min(c["tensions"]) < 2e-3  # a cable just reaches zero at omega_max
        mech = load_mechanism("planar_symmetric", **{**UNIT, "preload": c["preload"],
                                                     "stiffness": c["value"] * (c["preload"] if c["kind"] == "edge" else 1.0)})
        th, w = c["theta"][100], c["omega"]
        d = np.array([1.0, 0.0]) if c["kind"] == "edge" else np.array([1.0, 1.0]) / SQ2
        dyn = mech.dynamics(np.sin(th) * d, w * np.cos(th) * d, -w * w * np.sin(th) * d)
        np.testing.assert_allclose(c["tensions"][100], dyn.tensions, atol=1e-12)


def test_natural_frequency_maps_are_the_library_eigenvalues(rng):
    res = run_analysis("natural_frequencies_planar", options={"grid": 9, "arrows": 3})
    mech = load_mechanism("planar_symmetric", **UNIT)
    grid = footprint_grid(mech, 9, margin=1e-3)
    X, Y = np.meshgrid(*grid.axes, indexing="ij")
    for i, j in sample(rng, np.isfinite(res.data["s1"]), 10):
        w2 = mech.natural_frequencies([X[i, j], Y[i, j]], include_inertia=False).omega2
        assert [res.data["s1"][i, j], res.data["s2"][i, j]] == pytest.approx(w2, rel=1e-10)
    assert res.summary["s at the centre (1/s^2)"] == pytest.approx(cf.eq6_58_omega2(1, 1, 1), abs=1e-6)


# ----------------------------------------------------------------------------- chapter 7
@pytest.mark.parametrize("figure", ["7.6", "7.8"])
def test_decoupled_motions_are_the_harmonic_solution(figure):
    res = run_analysis("decoupled_motions", options={"figures": figure, "samples": 11})
    t = res.data["t"]
    for model, d in res.data["figures"][figure].items():
        sol = CompliantAxis(THESIS_FIGURES[figure], model=model).harmonic(THESIS_OMEGA, 1.0)
        np.testing.assert_allclose(d["displacements"], sol.displacements(t), atol=1e-12)


def test_decoupled_actuator_force_and_stiffness_examples():
    res = run_analysis("decoupled_actuator_force", options={"figures": "7.7", "samples": 11})
    for model, d in res.data["figures"]["7.7"].items():
        sol = CompliantAxis(THESIS_FIGURES["7.7"], model=model).harmonic(THESIS_OMEGA, 1.0)
        np.testing.assert_allclose(d["force"], sol.actuator_force(res.data["t"]), atol=1e-9)
    st = run_analysis("decoupled_stiffness", options={"l12": "0.5"})
    assert st.data["example_as_printed"] == pytest.approx(140350.88, abs=0.01)
    assert st.data["example_corrected"] == pytest.approx(125279.64, abs=0.01)
    assert st.data["eq7_39_example"] == pytest.approx(8e5)


# ----------------------------------------------------------------------------- chapter 2
def test_three_loop_figures_are_the_library(rng):
    mech = load_mechanism("planar_three_loop")
    sing = run_analysis("singularity_loci", options={"grid": 11})
    grid = footprint_grid(mech, 11)
    for i, j in sample(rng, grid.reshape(grid.inside), 10):
        p = grid.points[np.ravel_multi_index((i, j), grid.shape)]
        D = mech.singularity(p).pair_determinants
        assert [sing.data["eq2.10"][i, j], sing.data["eq2.11"][i, j], sing.data["eq2.12"][i, j]] == pytest.approx(D)
    fc = run_analysis("force_closure", options={"grid": 11})
    X, Y = np.meshgrid(fc.data["x"], fc.data["y"], indexing="ij")
    P = np.column_stack([X.ravel(), Y.ravel()])
    assert np.array_equal(fc.data["closed"].ravel(), mech.force_closure(P))
    modes = run_analysis("assembly_modes")
    counts = [len(c["modes"]) for c in modes.data["cases"]]
    assert counts == [1, 1, 2]  # tangent, force-closed, two modes (Fig. 2.5 a, b, c)
    for c in modes.data["cases"][:2]:
        assert np.min(np.linalg.norm(np.asarray(c["modes"]) - c["pose"], axis=1)) < 1e-7
    sets = run_analysis("force_sets_three_loop")
    thesis = load_any("planar_three_loop_thesis")
    for s in sets.data["sets"]:
        np.testing.assert_allclose(s["vertices"], thesis.slider_force_set(s["pose"], 1.0, 10.0).vertices()[0], atol=1e-12)
