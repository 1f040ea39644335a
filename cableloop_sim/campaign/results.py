"""A campaign's results from its finished tasks, and their files (Apache Parquet, readable by
pyarrow, pandas, polars, DuckDB, R's arrow, Julia ...; each file carries the resolved spec and the
software versions in its schema metadata, keys ``cableloop.spec`` and ``cableloop.versions``, and
``campaign.json`` beside them holds the same):

* ``maps.parquet``: one row per grid point (``i``, ``j`` [, ``k``], ``x``, ``y`` [, ``z``],
  ``inside``): ``p_feasible`` (the probability, over the samples, that the robot as built can hold
  the pose for every payload of the box by the feasibility rule), ``p_<limit>`` for every limit
  of the rule (the probability that this limit is broken there), ``feasible_at_p`` (p_feasible
  >= the spec's probability), ``nominal_feasible``, ``nominal_rf`` and ``rf_q<NN>`` (the r_f
  quantiles over the samples, N);
* ``samples.parquet``: one row per sample: its drawn deviations (``offset_<pulley>_<axis>`` for the
  pulley offsets), ``failed`` (the model could not be built), its ``workspace_fraction`` and
  ``mean_rf`` (over the footprint);
* ``trajectories.parquet``: one row per trajectory, model and sample (sample -1: the nominal
  robot): tracking error (rms, max, final), lowest tension, slack (by the monitor's rule), the
  first slack cable and time, divergence, and an ``error`` where the run could not be set up.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..feasibility import KINDS
from .sampling import sample_deviations
from .store import TaskStore
from .tasks import MapTask, Plan, TrajectoryTask, force_capability, verdicts

AXES = ("x", "y", "z")


def versions() -> dict[str, str]:
    import importlib.metadata as md

    from .. import __version__
    out = {"cableloop": __version__}
    for name in ("numpy", "scipy", "mujoco", "dask", "distributed", "pyarrow"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = "-"
    return out


@dataclass
class MapResults:
    probability: np.ndarray  # (M,) over the grid points inside the footprint
    limits: dict[str, np.ndarray]  # kind -> (M,) probability that it is broken
    rf_quantiles: dict[float, np.ndarray]
    nominal_feasible: np.ndarray
    nominal_rf: np.ndarray
    sample_fraction: np.ndarray  # (S,) workspace fraction of each sample
    sample_mean_rf: np.ndarray
    failed: np.ndarray  # (S,)
    threshold: float

    @property
    def feasible_at_p(self) -> np.ndarray:
        return self.probability >= self.threshold


@dataclass
class Results:
    plan: Plan
    maps: MapResults | None = None
    trajectories: list[dict[str, Any]] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)


def collect(plan: Plan, store: TaskStore) -> Results:
    """Combine every finished task, in sample order (never completion order)."""
    res = Results(plan)
    tasks = plan.tasks()
    maps = sorted((t for t in tasks if isinstance(t, MapTask)), key=lambda t: t.start)
    if maps:
        parts = [store.get(t.key) for t in maps]
        feasible = np.concatenate([p["feasible"] for p in parts])
        violated = np.concatenate([p["violated"] for p in parts])
        rf = np.concatenate([p["rf"] for p in parts])
        failed = np.concatenate([p["failed"] for p in parts])
        good = ~failed
        S = int(good.sum())
        # a failed sample counts as infeasible everywhere: the probability is over all samples drawn
        prob = feasible.sum(axis=0) / feasible.shape[0]
        limits = {k: violated[:, j].sum(axis=0) / feasible.shape[0] for j, k in enumerate(KINDS)}
        qs = {q: (np.quantile(rf[good], q, axis=0) if S else np.full(rf.shape[1], np.nan))
              for q in plan.spec.maps["rf_quantiles"]}
        nom_f, _ = verdicts(plan.nominal, plan.points, plan.payload)
        nom_rf = force_capability(plan.nominal, plan.points, float(plan.nominal.config["min_tension"]))
        res.maps = MapResults(prob, limits, qs, nom_f, nom_rf, feasible.mean(axis=1), rf.mean(axis=1), failed,
                              float(plan.spec.maps["probability"]))
    trajs = sorted((t for t in tasks if isinstance(t, TrajectoryTask)), key=lambda t: (t.run_index, t.model, t.sample))
    res.trajectories = [dict(store.get(t.key), label=plan.spec.runs[t.run_index].label) for t in trajs]
    res.summary = summarise(res)
    return res


def _cell(plan: Plan) -> float:
    """Area (volume) of one grid cell, m^2 (m^3)."""
    return float(np.prod([(a[-1] - a[0]) / (len(a) - 1) for a in plan.grid.axes]))


def summarise(res: Results) -> dict[str, Any]:
    out: dict[str, Any] = {}
    plan = res.plan
    if res.maps is not None:
        m = res.maps
        cell, M = _cell(plan), len(m.probability)
        unit = "m^2" if plan.nominal.dof == 2 else "m^3"
        out["maps"] = {
            "grid_points_in_footprint": M, "samples": int(len(m.failed)), "failed_samples": int(m.failed.sum()),
            "probability": m.threshold,
            "workspace_at_p_fraction": float(m.feasible_at_p.mean()) if M else 0.0,
            f"workspace_at_p_{unit}": float(m.feasible_at_p.sum() * cell),
            "nominal_workspace_fraction": float(m.nominal_feasible.mean()) if M else 0.0,
            f"nominal_workspace_{unit}": float(m.nominal_feasible.sum() * cell),
            "mean_probability": float(m.probability.mean()) if M else 0.0,
            "binding_limits": {k: float(v.max()) for k, v in m.limits.items() if np.any(v > 0)},
            "rf_quantiles_mean_N": {f"{q:g}": float(np.nanmean(v)) for q, v in m.rf_quantiles.items()},
        }
    if res.trajectories:
        rows = []
        for r, run in enumerate(plan.spec.runs):
            for model in plan.models():
                sel = [t for t in res.trajectories if t["run"] == r and t["model"] == model and t["sample"] >= 0]
                ok = [t for t in sel if not t["error"]]
                nominal = next((t for t in res.trajectories if t["run"] == r and t["model"] == model and t["sample"] < 0), None)
                rms = np.array([t["tracking_rms"] for t in ok])
                rows.append({"label": run.label, "model": model, "runs": len(sel), "errors": len(sel) - len(ok),
                             "p_slack": float(np.mean([t["slack"] for t in ok])) if ok else float("nan"),
                             "tracking_rms_median_m": float(np.median(rms)) if ok else float("nan"),
                             "tracking_rms_p95_m": float(np.quantile(rms, 0.95)) if ok else float("nan"),
                             "tracking_max_m": float(max(t["tracking_max"] for t in ok)) if ok else float("nan"),
                             "nominal_robot_tracking_rms_m": None if nominal is None or nominal["error"] else
                             nominal["tracking_rms"], "simulated_s": float(sum(t.get("duration", 0.0) for t in ok))})
        out["trajectories"] = rows
    return out


# ----------------------------------------------------------------------------- files
def _metadata(plan: Plan, fingerprint: str) -> dict[bytes, bytes]:
    return {b"cableloop.spec": json.dumps(plan.spec.to_dict(), default=str).encode(),
            b"cableloop.spec_text": plan.spec.text.encode(),
            b"cableloop.fingerprint": fingerprint.encode(),
            b"cableloop.versions": json.dumps(versions()).encode()}


def _write(path: Path, columns: dict[str, Any], meta: dict[bytes, bytes]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.table(columns)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(table, tmp)
    tmp.replace(path)


def write(res: Results, out: Path, fingerprint: str) -> list[Path]:
    """Write the Parquet files (see the module docstring); returns their paths."""
    plan, written = res.plan, []
    meta = _metadata(plan, fingerprint)
    if res.maps is not None:
        m, g = res.maps, plan.grid
        inside = g.inside
        full = lambda v, fill=np.nan: _scatter(v, inside, fill)  # noqa: E731
        idx = np.stack(np.meshgrid(*[np.arange(n) for n in g.shape], indexing="ij"), axis=-1).reshape(-1, len(g.shape))
        cols: dict[str, Any] = {}
        for a in range(plan.nominal.dof):
            cols["ijk"[a]] = idx[:, a].astype(np.int32)
        for a in range(plan.nominal.dof):
            cols[AXES[a]] = g.points[:, a]
        cols["inside"] = inside
        cols["p_feasible"] = full(m.probability, 0.0)
        cols["feasible_at_p"] = full(m.feasible_at_p, False).astype(bool)
        for k, v in m.limits.items():
            cols[f"p_{k}"] = full(v, 0.0)
        cols["nominal_feasible"] = full(m.nominal_feasible, False).astype(bool)
        cols["nominal_rf"] = full(m.nominal_rf, 0.0)
        for q, v in m.rf_quantiles.items():
            cols[f"rf_q{q * 100:g}".replace(".", "_")] = full(v, 0.0)
        _write(out / "maps.parquet", cols, meta)
        written.append(out / "maps.parquet")
        # the samples' draws
        S = len(m.failed)
        draws = [sample_deviations(plan.spec, plan.nominal, i) for i in range(S)]
        scols: dict[str, Any] = {"sample": np.arange(S, dtype=np.int64)}
        for key in sorted(plan.spec.variables):
            scols[key] = np.array([d[key] for d in draws], dtype=float)
        for name in (draws[0].get("pulley_offsets", {}) if draws else {}):
            for a in range(plan.nominal.dof):
                scols[f"offset_{name}_{AXES[a]}"] = np.array([d["pulley_offsets"][name][a] for d in draws])
        scols["failed"] = m.failed.astype(bool)
        scols["workspace_fraction"] = m.sample_fraction
        scols["mean_rf"] = m.sample_mean_rf
        _write(out / "samples.parquet", scols, meta)
        written.append(out / "samples.parquet")
    if res.trajectories:
        names = ["label", "model", "sample", "run", "duration", "tracking_rms", "tracking_max", "final_error",
                 "min_tension", "min_tension_cable", "slack", "slack_events", "first_slack_cable", "first_slack_time",
                 "diverged_at", "cycles", "error"]
        # null where a value does not apply (no slack, no divergence, a run that could not be set up)
        tcols = {n: [t.get(n) for t in res.trajectories] for n in names}
        _write(out / "trajectories.parquet", tcols, meta)
        written.append(out / "trajectories.parquet")
    return written


def _scatter(values: np.ndarray, inside: np.ndarray, fill: Any) -> np.ndarray:
    out = np.full(inside.shape[0], fill, dtype=np.asarray(values).dtype if fill is not np.nan else float)
    out[inside] = values
    return out
