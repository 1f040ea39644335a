"""Campaigns in this process (serial engine): the probability maps against independent truth (the
nominal feasibility for zero variance, the closed-form probability of a preload-only
distribution), resuming from finished tasks, the files and the spec's errors."""
from __future__ import annotations

import copy
import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.stats import norm

from campaign_helpers import MIXED, assert_same_results, tables, write_spec
from cableloop_sim import load_mechanism
from cableloop_sim.analysis import footprint_grid
from cableloop_sim.campaign import SpecError, load_spec, run_campaign


def run(tmp_path, spec, out="out", figures=False, **kw):
    return run_campaign(write_spec(tmp_path, spec), tmp_path / out, workers=0, progress=None, figures=figures, **kw)


def test_zero_variance_gives_the_nominal_feasibility_everywhere(tmp_path):
    """Every variable with zero width: each sample is the nominal robot, so the probability map is
    the nominal workspace (0 or 1 at every point, by in_workspace over the payload box), and the
    r_f quantiles are the nominal r_f."""
    spec = {"mechanism": "planar_symmetric", "seed": 1, "samples": 6, "chunk": 4,
            "variables": {"preload": {"dist": "normal", "std": 0.0},
                          "cable_stiffness": {"dist": "uniform", "half_width": 0.0},
                          "pulley_offsets": {"*": {"dist": "normal", "std": 0.0}}},
            "maps": {"grid": 15, "payload": [6.0, 3.0], "probability": 0.99}}
    res = run(tmp_path, spec).results
    mech = load_mechanism("planar_symmetric")
    grid = footprint_grid(mech, 15)
    expected = mech.in_workspace(grid.points[grid.inside], [6.0, 3.0])
    assert 0.1 < expected.mean() < 0.9  # a map with both answers
    np.testing.assert_array_equal(res.maps.probability, expected.astype(float))
    np.testing.assert_array_equal(res.maps.feasible_at_p, expected)
    rf = mech.max_isotropic_force(grid.points[grid.inside], float(mech.config["min_tension"]))
    for q in (0.05, 0.5):
        np.testing.assert_allclose(res.maps.rf_quantiles[q], rf, rtol=0, atol=1e-12)
    assert res.summary["maps"]["workspace_at_p_fraction"] == pytest.approx(expected.mean())


@pytest.mark.parametrize("mu, sigma", [(7.5, 2.5), (200.0, 60.0)])  # the lower, then the upper threshold binds
def test_a_preload_only_distribution_gives_the_closed_form_probability(tmp_path, mu, sigma):
    """planar_symmetric with k = 0 and no payload: the springs carry f_o everywhere, the statics
    are linear in f_o, so every tension is f_o a_j(p) and every actuator force f_o c_j(p) (a, c:
    the model at any one preload). Feasibility at p is then the threshold
    f_lo(p) = f_min / min_j a_j <= f_o <= f_hi(p) = min(f_max / max_j a_j, F / max_j |c_j|),
    and for f_o ~ N(mu, sigma) P(p) = Phi((f_hi - mu)/sigma) - Phi((f_lo - mu)/sigma). The campaign
    must give exactly the fraction of its drawn preloads inside [f_lo, f_hi], and that fraction
    must agree with P to within the sampling error."""
    n = 400
    spec = {"mechanism": "planar_symmetric", "overrides": {"stiffness": 0.0}, "seed": 5, "samples": n, "chunk": 100,
            "variables": {"preload": {"dist": "normal", "mean": mu, "std": sigma}},
            "maps": {"grid": 9, "probability": 0.5}}
    run_ = run(tmp_path, spec)
    res = run_.results
    mech = load_mechanism("planar_symmetric", stiffness=0.0)
    P = footprint_grid(mech, 9)
    P = P.points[P.inside]
    st = mech.statics(P)
    a, c = st.tensions / mech.config["preload"], st.actuator_forces / mech.config["preload"]
    f_min, f_max, F = (float(mech.config[k]) for k in ("min_tension", "max_tension", "max_actuator_force"))
    with np.errstate(divide="ignore"):
        lo = np.where(a.min(axis=1) > 0, f_min / a.min(axis=1), np.inf)
        hi = np.minimum(f_max / a.max(axis=1), F / np.abs(c).max(axis=1))
    preloads = pq.read_table(run_.out / "samples.parquet").column("preload").to_numpy()
    assert preloads.shape == (n,)
    inside = (preloads[None, :] >= lo[:, None]) & (preloads[None, :] <= hi[:, None])
    np.testing.assert_array_equal(res.maps.probability, inside.mean(axis=1))
    exact = np.clip(norm.cdf((hi - mu) / sigma) - norm.cdf((lo - mu) / sigma), 0.0, 1.0)  # 0 where hi < lo
    between = (exact > 0.05) & (exact < 0.95)
    assert between.sum() >= 8  # the test looks where the probability is neither 0 nor 1
    tol = 4 * np.sqrt(exact * (1 - exact) / n) + 1.0 / n
    assert np.all(np.abs(res.maps.probability - exact) <= tol)


def test_a_campaign_resumes_from_its_finished_tasks(tmp_path):
    """Remove some finished tasks (a campaign stopped there): running again computes those only
    and gives the same results; another spec in the same directory is refused."""
    first = run(tmp_path, MIXED)
    assert first.computed == len(list((first.out / "tasks").iterdir())) and first.reused == 0
    before = {k: v for k, v in tables(first.out).items()}
    import shutil
    shutil.copytree(first.out, tmp_path / "reference")
    removed = sorted((first.out / "tasks").iterdir())[::3]
    for p in removed:
        p.unlink()
    # what a crash mid-write leaves: a partial temporary file, which is not a finished task
    (first.out / "tasks" / f".{removed[0].name.split('.')[0]}.999.tmp.npz").write_bytes(b"partial")
    (first.out / "maps.parquet").unlink()
    again = run(tmp_path, MIXED)
    assert again.computed == len(removed) and again.reused == first.computed - len(removed)
    (again.out / "tasks" / f".{removed[0].name.split('.')[0]}.999.tmp.npz").unlink()
    assert_same_results(tmp_path / "reference", again.out)
    assert tables(again.out)["maps"].equals(before["maps"])
    other = copy.deepcopy(MIXED)
    other["seed"] = 12
    with pytest.raises(SpecError, match="holds another campaign"):
        run(tmp_path, other)


def test_the_files_carry_the_spec_and_the_versions(tmp_path):
    r = run(tmp_path, MIXED, figures=True)
    names = {p.name for p in r.files}
    assert {"maps.parquet", "samples.parquet", "trajectories.parquet", "probability.png", "rf_quantiles.png",
            "trajectories.png", "index.html"} <= names
    for name in ("maps", "samples", "trajectories"):
        meta = pq.read_schema(r.out / f"{name}.parquet").metadata
        assert json.loads(meta[b"cableloop.spec"])["seed"] == 11
        assert json.loads(meta[b"cableloop.versions"])["cableloop"]
    manifest = json.loads((r.out / "campaign.json").read_text())
    assert manifest["status"] == "finished" and manifest["versions"]["dask"]
    assert (r.out / "spec.yaml").read_text() == (tmp_path / "spec.yaml").read_text()
    traj = pq.read_table(r.out / "trajectories.parquet").to_pylist()
    # one nominal-robot row and one per sample, each a real run
    assert [t["sample"] for t in traj] == [-1, 0, 1]
    assert all(t["error"] == "" and t["cycles"] == 125 and 0 < t["tracking_rms"] < 1e-2 for t in traj)
    html = (r.out / "index.html").read_text()
    assert "probability.png" in html and "maps.parquet" in html
    # the drawn samples are what the spec asks: the A1 offset uniform in x, zero in y
    s = pq.read_table(r.out / "samples.parquet").to_pydict()
    assert all(abs(v) <= 0.003 for v in s["offset_A1_x"]) and set(s["offset_A1_y"]) == {0.0}
    assert np.std(s["preload"]) == pytest.approx(4.0, rel=0.5) and not any(s["failed"])


@pytest.mark.parametrize("change, words", [
    ({"samples": 0}, "samples: expected a whole number >= 1"),
    ({"variables": {"preload": {"dist": "gamma"}}}, "unknown distribution 'gamma'"),
    ({"variables": {"preload": {"dist": "normal", "sd": 1}}}, "unknown key 'sd'"),
    ({"variables": {"preloda": {"dist": "normal", "std": 1}}}, "preloda"),
    ({"variables": {"min_tension": {"dist": "normal", "std": 1}}}, "min_tension"),
    ({"variables": {"pulley_offsets": {"Z9": {"dist": "normal", "std": 0.001}}}}, "no pulley 'Z9'"),
    ({"maps": {"grid": 11, "probability": 1.5}}, "probability: must be in"),
    ({"maps": {"gird": 11}}, "did you mean 'grid'"),
    ({"trajectories": {"runs": [{"goals": "missing.csv"}]}}, "does not exist"),
])
def test_a_bad_spec_is_one_line_naming_the_key(tmp_path, change, words):
    spec = copy.deepcopy(MIXED)
    spec.update(change)
    with pytest.raises(SpecError, match=words) as info:
        run(tmp_path, spec)
    assert "\n" not in str(info.value) and "spec.yaml" in str(info.value)
    assert not (tmp_path / "out").exists()  # nothing was started


def test_the_cli_runs_a_campaign_and_reports_a_bad_spec_in_one_line(tmp_path, capsys):
    from cableloop_ros.cli import main
    spec = copy.deepcopy(MIXED)
    spec.pop("trajectories")
    spec["samples"] = 8
    path = write_spec(tmp_path, spec)
    assert main(["campaign", str(path), "--workers", "0", "--out", str(tmp_path / "o"), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "workspace feasible with probability >= 0.9" in text and "index.html" in text
    assert main(["campaign", str(path), "--workers", "0", "--out", str(tmp_path / "o"), "--quiet"]) == 0
    assert "0 tasks computed, 2 reused" in capsys.readouterr().out
    assert main(["campaign", str(tmp_path / "nope.yaml")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not exist" in err


def test_robust_design_with_zero_variance_is_the_nominal_design():
    """A robustness spec whose variables have zero width, at p = 1: every sampled robot is the
    candidate itself, so the robust design is the nominal one (same search, deferred updating);
    with tolerances the robust workspace of the chosen design is smaller than its nominal one."""
    from cableloop_sim.campaign import parse_spec
    from cableloop_sim.design import DesignProblem, Robustness, design, evaluate
    small = dict(mechanism="planar_symmetric", payload=(4.0, 4.0), max_actuator_force=30.0, grid=11, final_grid=15,
                 maxiter=2, popsize=3)
    serial = lambda fn, xs: list(map(fn, xs))  # noqa: E731
    nominal = design(DesignProblem(**small), mapper=serial)
    zero = parse_spec({"mechanism": "planar_symmetric", "samples": 3,
                       "variables": {"pulley_offsets": {"*": {"dist": "normal", "std": 0.0}}}, "maps": {}})
    robust = design(DesignProblem(**small, objective="robust-area", robust=Robustness(zero, 1.0, 3)), mapper=serial)
    assert (robust.best.preload, robust.best.stiffness) == (nominal.best.preload, nominal.best.stiffness)
    assert robust.best.measure == nominal.best.measure > 0
    loose = parse_spec({"mechanism": "planar_symmetric", "samples": 6, "seed": 2,
                        "variables": {"pulley_offsets": {"*": {"dist": "normal", "std": 0.01}}}, "maps": {}})
    problem = DesignProblem(**small, objective="robust-area", robust=Robustness(loose, 0.9, 6)).check()
    b = nominal.best
    assert evaluate(problem, b.preload, b.stiffness, n=15).measure < b.measure


def test_the_shipped_campaign_spec_is_valid():
    """The README's example: it parses, its variables apply to its mechanism, and it plans its tasks."""
    from cableloop_sim.campaign import Plan
    from cableloop_sim.shipped import CONFIG_DIR
    spec = load_spec(CONFIG_DIR / "campaigns" / "planar_symmetric_tolerances.yaml")
    tasks = Plan.make(spec).tasks()
    assert len(tasks) == 200 // 20 + 13 and spec.maps["probability"] == 0.95
