"""``cableloop_sim.design``: the designed spring gives at least the workspace of the thesis's example
under the same payload and actuator limit, and the workspace it reports honours the limits."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import InputError
from cableloop_sim.design import DesignProblem, design, evaluate, thesis_example

FAST = dict(grid=21, final_grid=41, maxiter=6, popsize=6)


def check_limits(result, rng, problem):
    """Recompute the statics at workspace poses and every payload corner, through the public API."""
    e = result.best
    m = e.mechanism
    pts = e.grid.points[e.workspace.ravel()]
    pts = pts[rng.choice(len(pts), size=min(40, len(pts)), replace=False)]
    box = np.array(problem.payload)
    corners = np.array(np.meshgrid(*[[-b, b] for b in box], indexing="ij")).reshape(len(box), -1).T
    f_min, f_max = float(m.config["min_tension"]), float(m.config["max_tension"])
    for f in corners:
        st = m.statics(pts, f)
        assert np.all(st.tensions >= f_min - 1e-9) and np.all(st.tensions <= f_max + 1e-9)
        assert np.all(np.abs(st.actuator_forces) <= problem.max_actuator_force + 1e-9)
        assert np.all(st.spring_forces >= 0)
        delta = m.inverse_kinematics(pts).springs
        assert np.all(delta >= m.limits.stroke[:, 0] - 1e-12) and np.all(delta <= m.limits.stroke[:, 1] + 1e-12)


@pytest.mark.parametrize("problem", [
    DesignProblem("planar_symmetric", (5.0, 5.0), 40.0, **FAST),
    DesignProblem("planar_symmetric", (10.0, 2.0), 30.0, aspect=True, **FAST),
    DesignProblem("planar_symmetric", (5.0, 5.0), 40.0, objective="mean-rf", **FAST),
    DesignProblem("spatial_symmetric", (3.0, 3.0, 3.0), 40.0, grid=13, final_grid=17, maxiter=4, popsize=5),
], ids=["area", "aspect", "mean-rf", "spatial"])
def test_design_beats_the_thesis_example(problem, rng):
    result = design(problem)
    example = evaluate(problem.check(), *thesis_example(problem.check()), n=problem.final_grid, rf=True)
    kind = problem.objective
    assert result.best.objective(kind) >= example.objective(kind) - 1e-12
    assert result.baseline.objective(kind) == pytest.approx(example.objective(kind))
    assert result.best.measure > 0 and 0 < result.best.fraction <= 1
    assert result.best.max_actuator_force <= problem.max_actuator_force + 1e-9
    check_limits(result, rng, problem.check())
    assert "thesis example" in result.text() and result.to_dict()["design"]["preload_N"] == result.best.preload


def test_the_design_honours_every_limit_of_the_feasibility_rule(rng):
    """Optimised under all limits: with a 40 N cable rating and a 30 mm carriage stroke the design's
    workspace holds no pose where a cable would exceed 40 N or a carriage leave its stroke (the
    design used to check the lower tension bound and the actuator force only)."""
    p = DesignProblem("planar_symmetric", (5.0, 5.0), 40.0, overrides={"max_tension": 40.0, "stroke": [0.0, 0.03]},
                      **FAST)
    result = design(p)
    check_limits(result, rng, p.check())
    free = evaluate(DesignProblem("planar_symmetric", (5.0, 5.0), 40.0).check(), result.best.preload,
                    result.best.stiffness, n=p.final_grid)
    assert result.best.measure < free.measure  # the two limits did remove poses


def test_design_finds_a_strictly_better_spatial_spring():
    """With a payload the thesis's k = 0 is far from optimal for the octahedron (negative stiffness helps, ch. 4)."""
    p = DesignProblem("spatial_symmetric", (3.0, 3.0, 3.0), 40.0, grid=13, final_grid=17, maxiter=8, popsize=6)
    r = design(p)
    assert r.best.measure > 1.2 * r.baseline.measure
    assert r.best.stiffness < 0


def test_the_usable_workspace_shrinks_with_the_actuator_limit():
    p = DesignProblem("planar_symmetric", (5.0, 5.0), 40.0).check()
    big = evaluate(p, 80.0, 0.0, n=31)
    small = evaluate(DesignProblem("planar_symmetric", (5.0, 5.0), 20.0).check(), 80.0, 0.0, n=31)
    assert small.measure < big.measure
    assert np.all(big.workspace[small.workspace])  # a subset


@pytest.mark.parametrize("kw, words", [
    (dict(mechanism="planar_four_spool"), "design works on"),
    (dict(payload=(1.0,)), "payload of 2"),
    (dict(payload=(1.0, float("nan"))), "finite"),
    (dict(max_actuator_force=0.0), "> 0"),
    (dict(objective="volume"), "objective"),
    (dict(mechanism="spatial_symmetric", payload=(1.0, 1.0, 1.0), aspect=True), "planar rectangle"),
    (dict(overrides={"preload": 3.0}), "design variable"),
])
def test_bad_design_input_is_a_clear_error(kw, words):
    base = dict(mechanism="planar_symmetric", payload=(1.0, 1.0), max_actuator_force=10.0)
    base.update(kw)
    with pytest.raises(InputError, match=words):
        design(DesignProblem(**base))
