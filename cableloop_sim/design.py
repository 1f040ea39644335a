"""Spring design for the symmetric spring-loaded mechanisms (ch. 3-5): choose the preload f_o, the
stiffness k and, for a planar rectangle, its aspect ratio, so that the usable workspace is as
large as possible (or the mean force capability r_f as high as possible) for a payload and a
maximum actuator force.

The usable workspace of a design is the set of poses that the feasibility rule
(:mod:`cableloop_sim.feasibility`) accepts for every external force in the payload box
``|f_ext_j| <= payload_j`` (its corners suffice, the statics being affine in the force, App. A):
every cable tension in [min_tension, max_tension], every spring pulling and within its stroke,
every slider within its travel, and every actuator force of the statics (Eq. 3.43/4.12) within
``|f_m| <= max_actuator_force`` (the design's value); only its connected part around the
reference pose counts. The aspect ratio gamma = y_b2/x_b2 keeps the
footprint's area (x_b2 y_b2 = r^2 of the configured rectangle), so that a rectangle is compared
with the square of the same size.

The search is global over the small parameter space (scipy's differential evolution, seeded,
with the thesis's example as one member of the first population) on a coarse grid, then the best
candidates and the example are re-ranked on a finer grid: the design returned is never worse than
the thesis's example under the same constraints. The thesis's example is f_o = 2 f_m,max (Sec.
5.3.1), k = 0, the square.

Robust design (objective ``robust-area``, :class:`Robustness`): the workspace counted is where
the robots as built drawn from a campaign spec's random variables are feasible with probability
>= p. Each generation's population can be evaluated at once on a Dask cluster (``mapper``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np
from scipy import ndimage
from scipy.optimize import differential_evolution

from ._arrays import finite_scalar
from .analysis.cables import safe_in_workspace, worst_case
from .analysis.grids import Grid, footprint_grid
from .errors import CableloopError, InputError
from .mechanism import Mechanism
from .registry import load_mechanism
from .zonotope import Zonotopes

MECHANISMS = ("planar_symmetric", "spatial_symmetric")
OBJECTIVES = ("area", "mean-rf", "robust-area")


@dataclass(frozen=True)
class Robustness:
    """Robust design (issue 16): the workspace counted is where the robot *as built* is feasible
    with probability >= ``probability`` over ``samples`` robots drawn from a campaign spec's
    random variables (:mod:`cableloop_sim.campaign`: the same seeded draws for every candidate,
    applied on top of the candidate, so a variable centred on the nominal value is centred on the
    candidate's)."""

    spec: Any  # cableloop_sim.campaign.CampaignSpec
    probability: float = 0.99
    samples: int = 20


@dataclass(frozen=True)
class DesignProblem:
    """What to design for. ``payload`` holds the half-widths of the external-force box (N, one per
    axis); bounds are on f_o (as multiples of the actuator force), on kr/f_o and on gamma."""

    mechanism: str = "planar_symmetric"
    payload: tuple[float, ...] = (0.0, 0.0)
    max_actuator_force: float = 1.0
    objective: str = "area"
    aspect: bool = False
    min_tension: float | None = None
    overrides: dict[str, Any] = field(default_factory=dict)
    grid: int | None = None
    final_grid: int | None = None
    preload_bounds: tuple[float, float] = (0.05, 10.0)
    ratio_bounds: tuple[float, float] = (-4.0, 4.0)
    aspect_bounds: tuple[float, float] = (0.25, 4.0)
    seed: int = 0
    maxiter: int = 30
    popsize: int = 10
    robust: Robustness | None = None

    def check(self) -> "DesignProblem":
        if self.mechanism not in MECHANISMS:
            raise InputError(f"design works on {', '.join(MECHANISMS)}, not {self.mechanism!r}")
        if self.objective not in OBJECTIVES:
            raise InputError(f"objective must be one of {', '.join(OBJECTIVES)}, got {self.objective!r}")
        dof = 2 if self.mechanism.startswith("planar") else 3
        if len(self.payload) != dof:
            raise InputError(f"{self.mechanism} needs a payload of {dof} components (FX FY{' FZ' if dof == 3 else ''}), "
                             f"got {len(self.payload)}")
        payload = tuple(abs(finite_scalar(v, f"payload[{i}]")) for i, v in enumerate(self.payload))
        F = finite_scalar(self.max_actuator_force, "max actuator force")
        if F <= 0:
            raise InputError(f"max actuator force must be > 0, got {F}")
        if self.aspect and dof != 2:
            raise InputError("the aspect ratio is a design variable of the planar rectangle only")
        for name in ("preload_bounds", "ratio_bounds", "aspect_bounds"):
            lo, hi = (finite_scalar(v, name) for v in getattr(self, name))
            if not lo < hi:
                raise InputError(f"{name} must be (low, high) with low < high, got {getattr(self, name)}")
        if self.preload_bounds[0] <= 0 or self.aspect_bounds[0] <= 0:
            raise InputError("preload and aspect bounds must be positive")
        for key in ("preload", "stiffness") + (("half_width", "half_height", "half_side") if self.aspect else ()):
            if key in self.overrides:
                raise InputError(f"override {key!r} is a design variable; leave it out")
        if (self.objective == "robust-area") != (self.robust is not None):
            raise InputError("the robust-area objective needs a campaign spec (its random variables), and a campaign "
                             "spec goes with the robust-area objective")
        if "max_actuator_force" in self.overrides:
            raise InputError("override 'max_actuator_force' is the design's own limit; give it as max_actuator_force")
        return replace(self, payload=payload, max_actuator_force=F)

    @property
    def dof(self) -> int:
        return 2 if self.mechanism.startswith("planar") else 3


@dataclass
class Evaluation:
    """One candidate on one grid."""

    preload: float
    stiffness: float
    aspect: float
    mechanism: Mechanism
    grid: Grid
    workspace: np.ndarray  # bool, shaped like the grid
    measure: float  # area (m^2) or volume (m^3)
    fraction: float  # of the footprint
    mean_rf: float  # over the footprint, r_f = 0 outside the usable workspace
    max_actuator_force: float  # largest |f_m| over the workspace and the payload corners

    @property
    def ratio(self) -> float:
        return self.stiffness * float(self.mechanism.size) / self.preload if self.preload else math.nan

    def objective(self, kind: str) -> float:
        return self.mean_rf if kind == "mean-rf" else self.measure

    def summary(self) -> dict[str, Any]:
        m = self.mechanism
        out = {"preload_N": self.preload, "stiffness_N_per_m": self.stiffness, "kr_over_fo": self.ratio,
               "workspace_fraction": self.fraction, "mean_rf_N": self.mean_rf,
               "max_actuator_force_in_workspace_N": self.max_actuator_force}
        if m.dof == 2:
            out.update(aspect=self.aspect, half_width_m=float(m.half_width), half_height_m=float(m.half_height),
                       workspace_area_m2=self.measure)
        else:
            out.update(circumradius_m=float(m.circumradius), workspace_volume_m3=self.measure)
        return out


@dataclass
class DesignResult:
    problem: DesignProblem
    best: Evaluation
    baseline: Evaluation
    evaluations: int

    def text(self) -> str:
        p, b, t = self.problem, self.best, self.baseline
        unit = "m^2" if p.dof == 2 else "m^3"
        what = "area" if p.dof == 2 else "volume"

        def line(e: Evaluation) -> str:
            geo = (f", rectangle {2 * e.mechanism.half_width:.4g} x {2 * e.mechanism.half_height:.4g} m (gamma = "
                   f"{e.aspect:.4g})" if p.dof == 2 else f", octahedron a = {e.mechanism.circumradius:.4g} m")
            return (f"f_o = {e.preload:.5g} N, k = {e.stiffness:.5g} N/m (kr/f_o = {e.ratio:.4g}){geo}: workspace "
                    f"{what} {e.measure:.5g} {unit} ({e.fraction:.1%} of the footprint), mean r_f {e.mean_rf:.4g} N, "
                    f"max |f_m| {e.max_actuator_force:.4g} N")

        gain = (b.objective(p.objective) / t.objective(p.objective) - 1) if t.objective(p.objective) > 0 else math.inf
        return "\n".join([
            f"cableloop design: {p.mechanism}, payload |f_ext| <= ({', '.join(f'{v:g}' for v in p.payload)}) N, "
            f"|f_m| <= {p.max_actuator_force:g} N, min tension {self.min_tension:g} N, objective {p.objective}"
            + (", aspect free" if p.aspect else ""),
            f"  design:          {line(b)}",
            f"  thesis example:  {line(t)}  [f_o = 2 f_m,max, k = 0{', square' if p.dof == 2 else ''}]",
            f"  {p.objective} gain over the example: {gain:+.1%} ({self.evaluations} evaluations, seed {p.seed})",
        ])

    @property
    def min_tension(self) -> float:
        return _min_tension(self.problem, self.best.mechanism)

    def to_dict(self) -> dict[str, Any]:
        p = self.problem
        return {"problem": {"mechanism": p.mechanism, "payload_N": list(p.payload),
                            "max_actuator_force_N": p.max_actuator_force, "objective": p.objective,
                            "aspect": p.aspect, "min_tension_N": self.min_tension, "overrides": p.overrides,
                            "seed": p.seed}, "design": self.best.summary(), "thesis_example": self.baseline.summary(),
                "evaluations": self.evaluations}


def _min_tension(problem: DesignProblem, mech: Mechanism) -> float:
    return float(mech.config["min_tension"]) if problem.min_tension is None else float(problem.min_tension)


def _base(problem: DesignProblem) -> Mechanism:
    return load_mechanism(problem.mechanism, **problem.overrides)


def build(problem: DesignProblem, preload: float, stiffness: float, aspect: float = 1.0) -> Mechanism:
    """The mechanism of a candidate (aspect: gamma = y_b2/x_b2 at the configured footprint area)."""
    kw = dict(problem.overrides)
    kw.update(preload=float(preload), stiffness=float(stiffness), max_actuator_force=float(problem.max_actuator_force))
    if problem.min_tension is not None:
        kw["min_tension"] = float(problem.min_tension)
    if problem.aspect:
        base = _base(problem)
        r = math.sqrt(float(base.half_width) * float(base.half_height))
        kw.update(half_width=r / math.sqrt(aspect), half_height=r * math.sqrt(aspect))
    return load_mechanism(problem.mechanism, **kw)


def actuator_limited_rf(mech: Mechanism, P: np.ndarray, f_min: float, f_act: float) -> np.ndarray:
    """r_f with the cables in [f_min, f_s/2 - f_min] (5.1) *and* |f_m| <= f_act: for the symmetric
    routing f_m = f_a - f_b = 2 f_a - f_s/2 (3.42/3.43), so f_a in [f_s/4 - f_act/2, f_s/4 + f_act/2]."""
    c, G, lo, hi = mech._force_box(P, f_min, None)
    f_s = mech.statics(P).spring_forces
    lo = np.maximum(lo, f_s / 4 - f_act / 2)
    hi = np.minimum(hi, f_s / 4 + f_act / 2)
    return Zonotopes.from_box(c, G, lo, hi).inradius()


def evaluate(problem: DesignProblem, preload: float, stiffness: float, aspect: float = 1.0,
             n: int | None = None, rf: bool | None = None) -> Evaluation:
    """The usable workspace of one candidate on an n-grid (see the module docstring); ``rf``
    (default: when the objective needs it) also computes the mean actuator-limited r_f."""
    mech = build(problem, preload, stiffness, aspect)
    dof = mech.dof
    n = n or (41 if dof == 2 else 21)
    grid = footprint_grid(mech, n)
    inside = grid.inside & (mech.footprint.margin(grid.points) > 1e-9 * mech.footprint.scale)
    P = grid.points[inside]
    f_min = _min_tension(problem, mech)
    F = problem.max_actuator_force
    wc = worst_case(mech, P, np.asarray(problem.payload))
    if problem.robust is None:
        ok = safe_in_workspace(mech, P, np.asarray(problem.payload), f_min)  # the feasibility rule, all limits
    else:
        ok = robust_workspace(problem, mech, P, f_min)
    mask = np.zeros(grid.points.shape[0], dtype=bool)
    mask[np.nonzero(inside)[0]] = ok
    mask = grid.reshape(mask)
    labels, _ = ndimage.label(mask)
    home_idx = np.unravel_index(np.argmin(np.linalg.norm(grid.points - mech.home, axis=1)), grid.shape)
    keep = labels == labels[home_idx] if mask[home_idx] else np.zeros_like(mask)
    n_in = max(int(np.count_nonzero(inside)), 1)
    frac = float(np.count_nonzero(keep) / n_in)
    if dof == 2:
        total = 4.0 * float(mech.half_width) * float(mech.half_height)
    else:
        total = 4.0 / 3.0 * float(mech.circumradius) ** 3
    flat = keep.ravel()
    sel = flat[np.nonzero(inside)[0]]
    fm = float(wc.actuator_forces[sel].max()) if np.any(sel) else 0.0
    mean_rf = 0.0
    if (problem.objective == "mean-rf" if rf is None else rf) and np.any(sel):
        rf = actuator_limited_rf(mech, P[sel], f_min, F)
        mean_rf = float(rf.sum() / n_in)
    return Evaluation(float(preload), float(stiffness), float(aspect), mech, grid, keep, frac * total, frac, mean_rf, fm)


def robust_workspace(problem: DesignProblem, mech: Mechanism, P: np.ndarray, f_min: float) -> np.ndarray:
    """Per pose: feasible (the feasibility rule over the payload box) with probability >= p over the
    robustness samples of the candidate ``mech`` as built."""
    from .as_built import as_built_mechanism
    from .campaign.sampling import sample_as_built
    r = problem.robust
    hits = np.zeros(P.shape[0])
    for i in range(r.samples):
        try:
            robot = as_built_mechanism(mech, sample_as_built(r.spec, mech, i))
        except CableloopError:
            continue  # a sample the model cannot build counts as infeasible everywhere
        hits += safe_in_workspace(robot, P, np.asarray(problem.payload), f_min)
    return hits / r.samples >= r.probability


class Cost:
    """The search's cost of a point x (log f_o, kr/f_o[, log gamma]): minus the objective on the
    search grid. A picklable callable, so a cluster's workers can evaluate it."""

    def __init__(self, problem: DesignProblem, size: float):
        self.problem, self.size = problem, size

    def decode(self, x: Sequence[float]) -> tuple[float, float, float]:
        fo = math.exp(x[0])
        return fo, x[1] * fo / self.size, (math.exp(x[2]) if self.problem.aspect else 1.0)

    def __call__(self, x: Sequence[float]) -> float:
        p = self.problem
        return -evaluate(p, *self.decode(x), n=p.grid).objective(p.objective)


def thesis_example(problem: DesignProblem) -> tuple[float, float, float]:
    """(f_o, k, gamma) of the thesis's example: f_o = 2 f_m,max (Sec. 5.3.1), k = 0, the square."""
    return 2.0 * problem.max_actuator_force, 0.0, 1.0


def design(problem: DesignProblem, progress: Any = None, mapper: Any = None) -> DesignResult:
    """Optimise the spring (and aspect) for ``problem``; see the module docstring.

    ``mapper``: evaluate each generation's population at once with ``mapper(Cost, points) ->
    costs`` (e.g. on a Dask cluster, :func:`dask_mapper`); the search then updates its
    population once per generation (scipy's ``updating="deferred"``), so the result depends on
    the problem only, not on where or in which order the costs were computed. Without one the
    population is updated after each evaluation, in this process (the search of earlier releases)."""
    problem = problem.check()
    base = _base(problem)
    size = float(base.size) if not problem.aspect else math.sqrt(float(base.half_width) * float(base.half_height))
    F = problem.max_actuator_force
    lo_f, hi_f = (math.log(v * F) for v in problem.preload_bounds)
    bounds = [(lo_f, hi_f), problem.ratio_bounds]
    if problem.aspect:
        bounds.append(tuple(math.log(v) for v in problem.aspect_bounds))
    fo0, k0, g0 = thesis_example(problem)
    x0 = [min(max(math.log(fo0), lo_f), hi_f), 0.0] + ([0.0] if problem.aspect else [])
    seen: dict[tuple[float, ...], float] = {}
    cost_of = Cost(problem, size)
    decode = cost_of.decode

    def cost(x: np.ndarray) -> float:
        key = tuple(np.round(x, 12))
        if key not in seen:
            seen[key] = -cost_of(x)
            if progress is not None:
                progress.update()
        return -seen[key]

    def population(_fn: Any, xs: Any) -> list[float]:
        """A generation at once: the points not seen yet go to ``mapper``, once each."""
        xs = [np.asarray(x, dtype=float) for x in xs]
        keys = [tuple(np.round(x, 12)) for x in xs]
        todo = list(dict.fromkeys(k for k in keys if k not in seen))
        if todo:
            first = {k: x for k, x in zip(keys, xs)}
            for k, c in zip(todo, mapper(cost_of, [first[k] for k in todo])):
                seen[k] = -float(c)
            if progress is not None:
                progress.update(len(todo))
        return [-seen[k] for k in keys]

    if progress is not None:
        progress.total = (problem.maxiter + 1) * problem.popsize * len(bounds)
    parallel = {} if mapper is None else {"workers": population, "updating": "deferred"}
    differential_evolution(cost, bounds, maxiter=problem.maxiter, popsize=problem.popsize, tol=1e-8,
                           rng=np.random.default_rng(problem.seed), polish=False, x0=x0, init="latinhypercube",
                           **parallel)
    # re-rank the best coarse candidates and the thesis's example on the final grid
    final_n = problem.final_grid or (101 if problem.dof == 2 else 31)
    ranked = sorted(seen.items(), key=lambda kv: -kv[1])[:6]
    baseline = evaluate(problem, fo0, k0, g0, n=final_n, rf=True)
    best = baseline
    for x, _ in ranked:
        e = evaluate(problem, *decode(x), n=final_n, rf=True)
        if e.objective(problem.objective) > best.objective(problem.objective):
            best = e
    return DesignResult(problem, best, baseline, len(seen))


def dask_mapper(client: Any) -> Any:
    """A ``mapper`` for :func:`design` that evaluates a population on a Dask cluster (one task
    per candidate; results in the population's order)."""
    def mapper(fn: Any, xs: list[np.ndarray]) -> list[float]:
        return client.gather(client.map(fn, xs, pure=False))
    return mapper


def design_figure(result: DesignResult) -> Any:
    """Workspaces of the design and of the thesis's example (planar maps, or the z = 0 section)."""
    from .report.core import describe, draw_footprint, draw_section, new_figure, suptitle
    from .report.maps import shade
    p = result.problem
    fig, axes = new_figure(2, 1, size=(4.8, 4.6))
    for ax, e, label in ((axes[0], result.baseline, "thesis example (f_o = 2 f_m,max, k = 0)"),
                         (axes[1], result.best, "design")):
        m = e.mechanism
        if m.dof == 2:
            X, Y = np.meshgrid(*e.grid.axes, indexing="ij")
            shade(ax, X, Y, e.workspace)
            draw_footprint(ax, m)
            ax.set_title(f"{label}\n{describe(m)}\narea {e.measure:.4g} m^2 ({e.fraction:.1%}), max |f_m| "
                         f"{e.max_actuator_force:.3g} N", fontsize=8)
        else:
            k = int(np.argmin(np.abs(e.grid.axes[2])))
            X, Y = np.meshgrid(e.grid.axes[0], e.grid.axes[1], indexing="ij")
            shade(ax, X, Y, e.workspace[:, :, k])
            draw_section(ax, m, 2, float(e.grid.axes[2][k]))
            ax.set_title(f"{label}, section z = {e.grid.axes[2][k]:.3g} m\n{describe(m)}\nvolume {e.measure:.4g} m^3 "
                         f"({e.fraction:.1%}), max |f_m| {e.max_actuator_force:.3g} N", fontsize=8)
    suptitle(fig, f"Spring design, {p.mechanism}: payload |f_ext| <= ({', '.join(f'{v:g}' for v in p.payload)}) N, "
                 f"|f_m| <= {p.max_actuator_force:g} N, min tension {result.min_tension:g} N; shaded: usable workspace")
    return fig
