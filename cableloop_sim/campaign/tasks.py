"""A campaign's work as tasks of bounded size, each a pure function of the :class:`Plan` and its
own description (so a task computes the same wherever and however often it runs):

* :class:`MapTask`: a chunk of samples, each an as-built robot evaluated on the grid by the one
  feasibility rule (:meth:`Mechanism.feasibility`: every limit, over the payload box) and r_f
  (:meth:`Mechanism.max_isotropic_force` with the tension floor ``min_tension``);
* :class:`TrajectoryTask`: one MuJoCo run of one sampled robot along one trajectory driven by the
  nominal (or the calibrated) model (:func:`cableloop_sim.closed_loop.run_closed_loop`). Sample
  -1 is the nominal robot itself (the reference row).

The plan carries everything a worker needs (the nominal mechanism, the goal schedules, the
calibrated model) so a worker reads no file of the client's.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..analysis.grids import Grid, footprint_grid
from ..as_built import AsBuilt, as_built_mechanism
from ..errors import CableloopError
from ..feasibility import KINDS
from ..goal_sources import CircleSource, ScheduleSource, from_csv, square
from ..mechanism import Mechanism
from .sampling import nominal_mechanism, sample_as_built
from .spec import CampaignSpec

#: The goal speed of circle and square runs unless the spec says (as ``cableloop run``: 60 % of
#: the reference's max_velocity).
DEFAULT_SPEED = 0.12
MODELS = ("nominal", "calibrated")


@dataclass
class Plan:
    """What every task of one campaign shares."""

    spec: CampaignSpec
    nominal: Mechanism
    grid: Grid | None = None
    points: np.ndarray | None = None  # grid points inside the footprint (M, dof)
    payload: Any = None
    calibrated: AsBuilt | None = None
    schedules: dict[int, list] = field(default_factory=dict)  # goal-file runs: parsed on the client

    @classmethod
    def make(cls, spec: CampaignSpec) -> "Plan":
        from ..as_built import load_as_built
        nominal = nominal_mechanism(spec)
        plan = cls(spec, nominal)
        if spec.maps is not None:
            plan.grid = footprint_grid(nominal, spec.maps["grid"])
            plan.points = plan.grid.points[plan.grid.inside]
            payload = spec.maps["payload"]
            plan.payload = None if not np.any(np.asarray(payload, float)) else np.asarray(payload, float)
            if plan.payload is not None and plan.payload.ndim == 1 and plan.payload.size != nominal.dof:
                from .spec import SpecError
                raise SpecError(f"{spec.source}: maps.payload: {nominal.name} needs {nominal.dof} half-widths, got "
                                f"{plan.payload.size}")
        if spec.trajectories is not None:
            if spec.trajectories.get("calibrated"):
                plan.calibrated = load_as_built(spec.trajectories["calibrated"])
                as_built_mechanism(nominal, plan.calibrated)  # fails here, once, if it does not apply
            for r, run in enumerate(spec.runs):
                if run.kind == "goals":
                    plan.schedules[r] = from_csv(nominal, run.options["file"])
        # a bad variable fails here, once, before any task: first its name, then a drawn sample
        from ..as_built import AsBuiltError, apply_as_built, parse_as_built
        from .spec import SpecError
        where = f"{spec.source}: variables"
        try:
            apply_as_built(nominal.config, parse_as_built({k: nominal.config.get(k) for k in spec.variables}, where))
            as_built_mechanism(nominal, sample_as_built(spec, nominal, 0))
        except AsBuiltError as exc:
            raise SpecError(str(exc)) from None
        return plan

    def models(self) -> tuple[str, ...]:
        return MODELS if self.calibrated is not None else MODELS[:1]

    def tasks(self) -> list["MapTask | TrajectoryTask"]:
        spec = self.spec
        out: list[MapTask | TrajectoryTask] = []
        if spec.maps is not None:
            out += [MapTask(s, min(s + spec.chunk, spec.samples)) for s in range(0, spec.samples, spec.chunk)]
        if spec.trajectories is not None:
            out += [TrajectoryTask(r, model, s) for r in range(len(spec.runs)) for model in self.models()
                    for s in range(-1, spec.trajectory_samples)]
        return out

    def source(self, r: int) -> tuple[Any, float]:
        """A fresh goal source of run r and its duration (s)."""
        run = self.spec.runs[r]
        m, o = self.nominal, run.options
        if run.kind == "circle":
            src: Any = CircleSource(m, o.get("speed", DEFAULT_SPEED), o.get("fraction", 0.5), o.get("laps", 2.0))
        elif run.kind == "square":
            src = ScheduleSource(square(m, o.get("speed", DEFAULT_SPEED), o.get("fraction", 0.6), o.get("dwell", 0.5)))
        else:
            src = ScheduleSource([(t, np.array(g, dtype=float)) for t, g in self.schedules[r]])
        return src, (run.duration if run.duration is not None else float(src.end) + 2.0)


@dataclass(frozen=True)
class MapTask:
    start: int
    stop: int

    @property
    def key(self) -> str:
        return f"maps-{self.start:06d}-{self.stop:06d}"

    def run(self, plan: Plan) -> dict[str, np.ndarray]:
        n, M = self.stop - self.start, plan.points.shape[0]
        feasible = np.zeros((n, M), dtype=bool)
        violated = np.zeros((n, len(KINDS), M), dtype=bool)
        rf = np.zeros((n, M))
        failed = np.zeros(n, dtype=bool)
        f_min = float(plan.nominal.config["min_tension"])
        for k, i in enumerate(range(self.start, self.stop)):
            try:
                robot = as_built_mechanism(plan.nominal, sample_as_built(plan.spec, plan.nominal, i))
                feasible[k], violated[k] = verdicts(robot, plan.points, plan.payload)
                rf[k] = force_capability(robot, plan.points, f_min)
            except CableloopError:
                failed[k] = True  # a sample the model cannot build: counted, not guessed
        return {"samples": np.arange(self.start, self.stop), "feasible": feasible, "violated": violated, "rf": rf,
                "failed": failed}


def verdicts(robot: Mechanism, P: np.ndarray, payload: Any) -> tuple[np.ndarray, np.ndarray]:
    """The feasibility rule at poses P: (N,) feasible and (len(KINDS), N) which limit is broken.
    A pose where the model has no answer (singular, out of reach) is infeasible with no limit
    named; the batch is split around it."""
    feasible = np.zeros(P.shape[0], dtype=bool)
    violated = np.zeros((len(KINDS), P.shape[0]), dtype=bool)
    inside = robot.footprint.contains(P)

    def fill(idx: np.ndarray) -> None:
        try:
            with np.errstate(all="ignore"):
                v = robot.feasibility(P[idx], payload)
        except CableloopError:
            if idx.size > 1:
                fill(idx[: idx.size // 2])
                fill(idx[idx.size // 2:])
            return
        feasible[idx] = v.feasible
        for j, kind in enumerate(KINDS):
            violated[j, idx] = v.violated(kind)

    idx = np.flatnonzero(inside)
    if idx.size:
        fill(idx)
    return feasible, violated


def force_capability(robot: Mechanism, P: np.ndarray, f_min: float) -> np.ndarray:
    """r_f at poses P (0 where the model has no answer)."""
    out = np.zeros(P.shape[0])

    def fill(idx: np.ndarray) -> None:
        try:
            with np.errstate(all="ignore"):
                out[idx] = robot.max_isotropic_force(P[idx], f_min)
        except CableloopError:
            if idx.size > 1:
                fill(idx[: idx.size // 2])
                fill(idx[idx.size // 2:])

    idx = np.flatnonzero(robot.footprint.contains(P))
    if idx.size:
        fill(idx)
    return out


@dataclass(frozen=True)
class TrajectoryTask:
    run_index: int
    model: str
    sample: int  # -1: the nominal robot

    @property
    def key(self) -> str:
        return f"traj-{self.run_index:03d}-{self.model}-{self.sample + 1:06d}"

    def run(self, plan: Plan) -> dict[str, Any]:
        from ..closed_loop import run_closed_loop
        nominal = plan.nominal
        out: dict[str, Any] = {"run": self.run_index, "model": self.model, "sample": self.sample, "error": ""}
        try:
            robot = nominal if self.sample < 0 else as_built_mechanism(
                nominal, sample_as_built(plan.spec, nominal, self.sample))
            controller = nominal if self.model == "nominal" else as_built_mechanism(nominal, plan.calibrated)
            source, duration = plan.source(self.run_index)
            res = run_closed_loop(controller, robot, source, duration,
                                  compensation=bool(plan.spec.trajectories.get("compensation", True)))
        except CableloopError as exc:
            out.update(error=str(exc))
            return out
        first = res.slack_events[0] if res.slack_events else None
        out.update(duration=res.duration, tracking_rms=res.tracking_rms, tracking_max=res.tracking_max,
                   final_error=res.final_error, min_tension=res.min_tension, min_tension_cable=res.min_tension_cable,
                   slack=res.slack, slack_events=len(res.slack_events),
                   first_slack_cable=first.cable if first else "", first_slack_time=first.start if first else None,
                   diverged_at=res.diverged_at, cycles=res.cycles)
        return out


def run_task(plan: Plan, task: MapTask | TrajectoryTask) -> tuple[str, Any]:
    """What a worker runs: ``(task key, result)``."""
    return task.key, task.run(plan)
