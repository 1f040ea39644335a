"""Campaigns under uncertainty (issue 16): where a robot built with tolerances is feasible with a
given probability, its force capability's quantiles, and which trajectories stay taut, from
samples of the robot as built (:mod:`cableloop_sim.as_built`) evaluated by the one feasibility
rule, r_f, and MuJoCo runs driven by the nominal model; the work split into tasks of bounded size
and run in this process or on Dask (a LocalCluster or an existing cluster).

``run_campaign(spec, out, scheduler=None, workers=None)``: the spec (:mod:`.spec`), sampling
(:mod:`.sampling`), the tasks (:mod:`.tasks`), where they run (:mod:`.engine`), finished tasks
under ``out`` (:mod:`.store`; a campaign is resumed from them), the results' files
(:mod:`.results`) and the figures and page (:mod:`.report`).
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..report.progress import Progress
from .engine import Engine, EngineError, default_workers
from .results import Results, collect, versions, write
from .spec import CampaignSpec, SpecError, load_spec, parse_spec
from .store import TaskStore
from .tasks import Plan


@dataclass
class CampaignRun:
    results: Results
    out: Path
    files: list[Path]
    computed: int  # tasks computed by this run
    reused: int  # tasks found finished under out
    seconds: float
    engine: str


def run_campaign(spec: CampaignSpec | str | os.PathLike[str], out: str | os.PathLike[str], *,
                 scheduler: str | None = None, workers: int | None = None, progress: Any = "stderr",
                 figures: bool = True, on_result: Any = None, engine: Engine | None = None) -> CampaignRun:
    """Run (or resume) a campaign; see the package docstring. ``workers=0`` without a scheduler
    runs serially in this process; ``engine``: an :class:`Engine` already entered (its cluster
    is kept for the next campaign; ``scheduler`` and ``workers`` are then ignored);
    ``progress=None`` draws no bar (else a stream, or "stderr")."""
    if not isinstance(spec, CampaignSpec):
        spec = load_spec(spec)
    if workers is not None and workers < 0:
        raise SpecError(f"--workers must be >= 0, got {workers}")
    plan = Plan.make(spec)
    fingerprint = spec.fingerprint()
    out = Path(out)
    store = TaskStore(out)
    store.open(fingerprint, spec.text or "", {"spec": spec.to_dict(), "versions": versions(), "status": "running"})
    tasks = plan.tasks()
    done = store.finished()
    todo = [t for t in tasks if t.key not in done]
    t0 = time.monotonic()
    bar = None if progress is None else Progress(len(tasks), f"campaign tasks ({len(tasks) - len(todo)} reused)",
                                                 None if progress == "stderr" else progress)
    if bar is not None:
        bar.count = len(tasks) - len(todo)

    def finished(key: str, result: Any) -> None:
        store.put(key, result)
        if bar is not None:
            bar.update()
        if on_result is not None:
            on_result(key)

    own = engine is None
    engine = Engine(scheduler, workers) if own else engine
    try:
        if own:
            engine.__enter__()
        described = engine.describe()
        if todo:
            engine.map(plan, todo, finished, name=f"cableloop-{fingerprint}")
    finally:
        if own:
            engine.__exit__(None, None, None)
    if bar is not None:
        bar.close()
    missing = [t.key for t in tasks if t.key not in store.finished()]
    if missing:  # pragma: no cover - the engine raises first
        raise EngineError(f"{len(missing)} tasks did not finish (first: {missing[0]})")
    results = collect(plan, store)
    files = write(results, out, fingerprint)
    if figures:
        from .report import figures as draw, page
        pictures = draw(results, out)
        files += pictures
        files.append(page(results, out, pictures, files, described))
    seconds = time.monotonic() - t0
    store.update_manifest(status="finished", summary=results.summary, tasks=len(tasks), computed=len(todo),
                          engine=described)
    return CampaignRun(results, out, files, len(todo), len(tasks) - len(todo), seconds, described)


__all__ = ["CampaignRun", "CampaignSpec", "Engine", "EngineError", "Plan", "Progress", "Results", "SpecError",
           "default_workers", "load_spec", "parse_spec", "run_campaign"]
