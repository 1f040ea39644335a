"""Calibration of the elasto-geometric parameters from what a robot measures (issue 12 §2).

A calibration run (:func:`excitation_schedule`, ``cableloop run --goals calibration``) holds the
robot at poses spread over its workspace; each dwell, once the robot has settled, gives one
static sample (:func:`dwell_samples`): the mean encoder readings (actuators q, spring carriages
delta), load-cell tensions T and, when the run has an external measurement (motion capture,
``/cableloop/ee_position``), the end-effector position.

The unknowns are the selected parameters theta (frame pulley positions, their radius, the cables'
EA, the spring's preload f_o and stiffness k, a load-cell bias, encoder zero offsets) and the
pose p_k of every sample. The residuals of sample k, each divided by its sensor group's standard
deviation, are the model's relations between what was measured:

* encoders (:mod:`cableloop_sim.estimation`): (q_k, delta_k) - R(p_k, L(p_k) - e(T_k)), the
  routing at the lengths less the stretch e_j = (T_j - T_oj) l_j / EA, the robot assembled at
  P_o (its encoders zeroed there, T_o its static tensions there);
* load cells, the end-effector's equilibrium: sum_j T_j s_j(p_k) + f_ext = 0 (Eq. 3.6);
* load cells and carriage encoders, each spring's: beta_a T_a + beta_b T_b = f_o + k delta
  (3.32 / 3.9);
* motion capture, when present: p_k - p_measured.

The candidate robot at theta is the nominal config with theta as an as-built description
(:func:`cableloop_sim.as_built.apply_as_built`, the one transformation): the model is the
family's own, nothing is re-derived here. ``scipy.optimize.least_squares`` (trust region, the
Jacobian by finite differences with its sparsity: a pose only moves its own sample's rows)
minimises the sum of squares; each group's standard deviation is then re-estimated from its
residuals and the fit repeated, so that the covariance s^2 (J^T J)^-1 (J at the solution, s^2
the residual variance) gives standard deviations in the units of each parameter. A parameter
along a direction the Jacobian does not see (normalised singular value below the
largest times :data:`RANK_TOLERANCE`, e.g. a rotation of the whole frame about P_o without motion capture) is flagged
unidentifiable, kept at its nominal value and the fit repeated without it; so is one whose
standard deviation exceeds its a-priori scale (1 mm for a pulley coordinate or radius, 10 % of
EA, 1 N of preload, 1 N/m of stiffness, 0.1 N of load-cell bias, 0.1 mm of encoder offset).

Only the families whose cables each make one span from the end-effector to a frame pulley are
covered (the spring-loaded loops of ch. 3-4 and the spools of ch. 5); the 3-loop (two spans
per loop) and ch. 7 raise NotApplicableError.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ._arrays import as_batch
from .errors import InputError, NotApplicableError, SolverError

#: What ``--estimate`` may name, in the order the parameters are listed.
GROUPS = ("pulleys", "pulley_radius", "cable_stiffness", "preload", "stiffness", "load_cell_bias", "offsets")
#: The default selection (every group the family has except the encoder offsets, which a robot
#: zeroed at P_o does not have)
DEFAULT = ("pulleys", "pulley_radius", "cable_stiffness", "preload", "stiffness", "load_cell_bias")
#: Prior standard deviations assumed before the fit re-estimates them from the residuals.
DEFAULT_STD = {"encoders": 1e-6, "load_cells": 0.05, "mocap": 1e-5}
#: the smallest standard deviation a group is given (an exact simulated sensor would otherwise
#: weigh without bound), m or N
STD_FLOOR = {"encoders": 1e-9, "force_balance": 1e-7, "springs": 1e-7, "mocap": 1e-9}
#: normalised singular value below which a direction of the Jacobian counts as not seen: a
#: condition number above 1e4 (an exact gauge such as the frame's rotation about P_o without
#: motion capture shows up at ~1e-5 through the finite-difference Jacobian; the shipped example
#: with motion capture is at ~1e2)
RANK_TOLERANCE = 1e-4


@dataclass(frozen=True)
class StaticSamples:
    """Static samples, one row per dwell: encoders (K, n_act), (K, n_spring) or None; tensions
    (K, m); ee_position (K, dof) or None (no external measurement); readings averaged per row."""

    actuator_positions: np.ndarray
    spring_deformations: np.ndarray | None
    tensions: np.ndarray
    ee_position: np.ndarray | None = None
    counts: np.ndarray | None = None
    targets: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.actuator_positions.shape[0])

    def without_ee(self) -> "StaticSamples":
        return StaticSamples(self.actuator_positions, self.spring_deformations, self.tensions, None, self.counts,
                             self.targets)


@dataclass(frozen=True)
class Parameter:
    """One estimated parameter: ``name`` (e.g. ``pulleys.A1.x``, ``cable_stiffness``), its
    nominal and estimated ``value`` and standard deviation ``std`` (SI units), and whether the
    data identify it."""

    name: str
    nominal: float
    value: float
    std: float
    identifiable: bool = True
    unit: str = ""


@dataclass
class CalibrationResult:
    """What :func:`calibrate` found (see the module doc)."""

    mechanism: Any  # the nominal mechanism
    parameters: list[Parameter]
    deviations: dict[str, Any]  # as an as-built description of the nominal config
    rms_before: dict[str, float]  # per residual group, in its unit (m, N), nominal parameters
    rms_after: dict[str, float]
    residuals_before: dict[str, np.ndarray]
    residuals_after: dict[str, np.ndarray]
    poses: np.ndarray  # the estimated p_k
    covariance: np.ndarray  # of the identifiable parameters, in SI units
    singular_values: np.ndarray  # of the normalised Jacobian of the parameters
    condition: float
    rank: int
    unidentifiable: list[str] = field(default_factory=list)
    group_std: dict[str, float] = field(default_factory=dict)  # sensor stds re-estimated from the residuals
    samples: int = 0
    extra: dict[str, float] = field(default_factory=dict)  # estimates that are not config keys (offsets)

    def parameter(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(name)

    def config(self):
        """The calibrated mechanism config (the nominal one with the estimated deviations)."""
        from .as_built import AsBuilt, apply_as_built
        return apply_as_built(self.mechanism.config, AsBuilt(copy.deepcopy(self.deviations), "<calibration>"))

    def calibrated_mechanism(self):
        from .registry import family_class
        config = self.config()
        return family_class(config.family)(config)

    def to_yaml(self, source: str = "") -> str:
        """A mechanism YAML ``load_mechanism`` / ``--mechanism`` accepts, with the estimates and
        their standard deviations as a comment header."""
        import yaml
        config = self.config()
        data = config.to_dict()
        data["mechanism"] = f"{self.mechanism.name}_calibrated"
        data["description"] = f"{self.mechanism.name} calibrated{(' from ' + source) if source else ''}"
        lines = [f"# {self.mechanism.name} calibrated by cableloop calibrate{(' from ' + source) if source else ''}",
                 f"# {self.samples} static samples; residual RMS before -> after: "
                 + ", ".join(f"{g} {self.rms_before[g]:.3g} -> {self.rms_after[g]:.3g}" for g in self.rms_after),
                 "# estimate (std) per parameter:"]
        for p in self.parameters:
            flag = "" if p.identifiable else "  UNIDENTIFIABLE: kept nominal"
            lines.append(f"#   {p.name:22s} {p.value:.6g} ({p.std:.2g}) {p.unit}, nominal {p.nominal:.6g}{flag}")
        for k, v in self.extra.items():
            lines.append(f"#   {k} = {v:.6g} (not a config key: apply it to the sensor)")
        return "\n".join(lines) + "\n" + yaml.safe_dump(data, sort_keys=False)

    def report(self) -> str:
        """A text table of the estimates (the CLI prints it)."""
        rows = [f"{'parameter':24s} {'nominal':>12s} {'estimate':>12s} {'std':>10s}  unit"]
        for p in self.parameters:
            rows.append(f"{p.name:24s} {p.nominal:12.6g} {p.value:12.6g} {p.std:10.2g}  {p.unit}"
                        + ("" if p.identifiable else "  unidentifiable (kept nominal)"))
        rows.append(f"residual RMS before -> after ({self.samples} static samples):")
        for g in self.rms_after:
            unit = "N" if g in ("force_balance", "springs") else "m"
            rows.append(f"  {g:14s} {self.rms_before[g]:.4g} -> {self.rms_after[g]:.4g} {unit}")
        rows.append(f"Jacobian of the parameters (poses eliminated): rank {self.rank} of {len(self.parameters)}, "
                    f"condition {self.condition:.3g} (of the {len(self.singular_values)} identified)")
        if self.unidentifiable:
            rows.append("unidentifiable from these data: " + ", ".join(self.unidentifiable))
        return "\n".join(rows)


# ---------------------------------------------------------------------------- excitation path
def excitation_poses(mech: Any, rings: Sequence[float] = (0.3, 0.6, 0.85), per_ring: int = 8) -> np.ndarray:
    """Poses spread over the static workspace for identifiability: the home pose, then rings (planar)
    or shells (spatial) at ``rings`` x the footprint's inscribed radius, ``per_ring`` directions
    each, every ring turned half a step from the last; poses the feasibility rule rejects (with a
    2 N disturbance box) are pulled in towards home until accepted."""
    r0 = float(np.min(-mech.footprint.offsets / np.linalg.norm(mech.footprint.normals, axis=1)))
    out = [mech.home.copy()]
    for i, frac in enumerate(rings):
        if mech.dof == 2:
            th = 2 * np.pi * (np.arange(per_ring) + 0.5 * (i % 2)) / per_ring
            dirs = np.stack([np.cos(th), np.sin(th)], axis=1)
        else:
            k = np.arange(per_ring) + 0.5
            z = 1 - 2 * k / per_ring
            phi = np.pi * (1 + 5 ** 0.5) * k + i
            dirs = np.stack([np.sqrt(1 - z ** 2) * np.cos(phi), np.sqrt(1 - z ** 2) * np.sin(phi), z], axis=1)
        for d in dirs:
            for shrink in (1.0, 0.85, 0.7, 0.55, 0.4):
                p = mech.home + shrink * frac * r0 * d
                if mech.footprint.contains(p[None])[0] and mech.in_workspace(p, f_ext_box=2.0):
                    out.append(p)
                    break
    return np.array(out)


def excitation_schedule(mech: Any, speed: float, dwell: float = 2.5, poses: np.ndarray | None = None
                        ) -> list[tuple[float, np.ndarray]]:
    """(time, goal) pairs visiting :func:`excitation_poses` with ``dwell`` s of rest at each
    after the move (planned at ``speed``), then home: the goal schedule of
    ``cableloop run --goals calibration``."""
    P = excitation_poses(mech) if poses is None else np.asarray(poses, float)
    out, t, here = [], 0.0, mech.home.copy()
    for p in [*P[1:], mech.home]:
        out.append((t, p.copy()))
        t += 1.5 * float(np.linalg.norm(p - here)) / speed + 0.3 + dwell
        here = p
    out.append((t, mech.home.copy()))  # the end: the last dwell is complete
    return out


def dwell_samples(times: Any, targets: Any, actuator_positions: Any, spring_deformations: Any, tensions: Any,
                  ee_position: Any = None, min_dwell: float = 1.5, average: float = 0.8) -> StaticSamples:
    """Static samples from time series (rows at ``times``, s): every interval of at least
    ``min_dwell`` s over which the target (the reference tracked, ``/cableloop/target``) stays
    put gives the mean of each reading over its last ``average`` s (the robot has settled)."""
    t = np.asarray(times, float)
    X = np.asarray(targets, float)
    if t.ndim != 1 or X.shape[0] != t.shape[0] or t.shape[0] < 2:
        raise InputError("dwell_samples: times and targets must have one row per sample (at least 2)")
    moved = np.r_[True, np.any(np.abs(np.diff(X, axis=0)) > 1e-9, axis=1)]
    starts = np.flatnonzero(moved)
    ends = np.r_[starts[1:], len(t)]
    rows: list[np.ndarray] = []
    for a, b in zip(starts, ends):
        if t[b - 1] - t[a] >= min_dwell:
            rows.append(np.flatnonzero((t >= t[b - 1] - average) & (np.arange(len(t)) >= a) & (np.arange(len(t)) < b)))
    if not rows:
        raise InputError(f"no dwell of at least {min_dwell:g} s in the run: record one with "
                         "`cableloop run --goals calibration`")

    def mean(values: Any) -> np.ndarray | None:
        if values is None:
            return None
        V = np.asarray(values, float)
        return np.array([V[r].mean(axis=0) for r in rows])
    return StaticSamples(mean(actuator_positions), mean(spring_deformations), mean(tensions), mean(ee_position),
                         np.array([len(r) for r in rows]), np.array([X[r[0]] for r in rows]))


# ---------------------------------------------------------------------------- the model
class _Model:
    """The residuals of the samples at parameters theta (see the module doc)."""

    def __init__(self, mech: Any, samples: StaticSamples, estimate: Sequence[str], elastic_lengths: Any):
        self.mech = mech
        self.samples = samples
        if not hasattr(mech, "layout") or getattr(mech, "family", "").startswith("planar_three_loop") \
                or len(mech.layout.names) != len(mech.cable_names):
            raise NotApplicableError(f"{mech.name}: calibration covers mechanisms whose cables each run from the "
                                     "end-effector to one frame pulley (spring-loaded loops, spools)")
        unknown = [g for g in estimate if g not in GROUPS]
        if unknown:
            raise InputError(f"unknown parameter group {unknown[0]!r} to estimate (known: {', '.join(GROUPS)})")
        cfg = mech.config
        self.spring = bool(mech.spring_names)
        self.params: list[tuple[str, str, Any, float, float, str]] = []  # (name, group, where, nominal, scale, unit)
        dof = mech.dof
        for g in GROUPS:
            if g not in estimate:
                continue
            if g == "pulleys":
                for j, name in enumerate(mech.layout.names):
                    for a, axis in enumerate("xyz"[:dof]):
                        self.params.append((f"pulleys.{name}.{axis}", g, (name, a), 0.0, 1e-3, "m (offset)"))
            elif g == "pulley_radius":
                if dof == 2 and _radius_modelled(mech):
                    self.params.append(("pulley_radius", g, None, float(cfg.get("pulley_radius", 0.0) or 0.0), 1e-3, "m"))
            elif g == "cable_stiffness":
                EA = float(cfg["cable_stiffness"])
                self.params.append(("cable_stiffness", g, None, EA, 0.1 * EA, "N"))
            elif g in ("preload", "stiffness"):
                if self.spring:
                    self.params.append((g, g, None, float(cfg[g]), 1.0, "N" if g == "preload" else "N/m"))
            elif g == "load_cell_bias":
                self.params.append(("load_cell_bias", g, None, 0.0, 0.1, "N"))
            elif g == "offsets":
                for k, name in enumerate([*mech.actuator_names, *mech.spring_names]):
                    self.params.append((f"offsets.{name}", g, k, 0.0, 1e-4, "m (encoder zero)"))
        self.fixed = np.zeros(len(self.params), dtype=bool)
        self.elastic_lengths = np.broadcast_to(np.asarray(elastic_lengths, float), (len(mech.cable_names),))
        self._cache: dict[bytes, Any] = {}
        self._limits: dict[str, Any] = {}
        if getattr(mech.limits, "travel", None) is not None:
            self._limits["travel"] = mech.limits.travel.tolist()
        if getattr(mech.limits, "stroke", None) is not None:
            self._limits["stroke"] = mech.limits.stroke.tolist()
        s = samples
        self.K = len(s)
        self.y = s.actuator_positions if s.spring_deformations is None or not self.spring else \
            np.concatenate([s.actuator_positions, s.spring_deformations], axis=1)
        self.groups = ["encoders", "force_balance"] + (["springs"] if self.spring else []) + \
            (["mocap"] if s.ee_position is not None else [])

    # -- parameters -> candidate robot ----------------------------------------------------
    def values(self, theta: np.ndarray) -> np.ndarray:
        return np.array([nom + sc * t for (_, _, _, nom, sc, _), t in zip(self.params, theta)])

    def deviations(self, values: np.ndarray) -> tuple[dict[str, Any], dict[str, float]]:
        """(as-built deviations of the nominal config, estimates that are not config keys)."""
        dev: dict[str, Any] = {}
        extra: dict[str, float] = {}
        offsets: dict[str, list[float]] = {}
        for (name, g, where, nom, _, _), v, fixed in zip(self.params, values, self.fixed):
            if fixed:
                continue
            if g == "pulleys":
                offsets.setdefault(where[0], [0.0] * self.mech.dof)[where[1]] = float(v)
            elif g in ("pulley_radius", "cable_stiffness", "preload", "stiffness"):
                dev[g] = float(v)
            else:
                extra[name] = float(v)
        if offsets:
            dev["pulley_offsets"] = offsets
        return dev, extra

    def candidate(self, values: np.ndarray) -> Any:
        key = np.asarray(values, float).tobytes() + self.fixed.tobytes()
        mech = self._cache.get(key)
        if mech is None:
            from .as_built import AsBuilt, apply_as_built
            from .registry import family_class
            dev, _ = self.deviations(values)
            config = apply_as_built(self.mech.config, AsBuilt({**dev, **self._limits}, "<calibration candidate>"))
            mech = family_class(config.family)(config)
            if len(self._cache) > 512:
                self._cache.clear()
            self._cache[key] = mech
        return mech

    def robot(self, values: np.ndarray) -> Any:
        """The candidate robot exactly as its as-built description gives it (no evaluation shortcuts)."""
        from .as_built import AsBuilt, apply_as_built
        from .registry import family_class
        config = apply_as_built(self.mech.config, AsBuilt(self.deviations(values)[0], "<calibration>"))
        return family_class(config.family)(config)

    # -- residuals --------------------------------------------------------------------------
    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = len(self.params)
        theta = np.zeros(n)
        free = ~self.fixed
        theta[free] = x[: free.sum()]
        P = self.p0 + 1e-3 * x[free.sum():].reshape(self.K, self.mech.dof)
        return theta, P

    def raw(self, values: np.ndarray, P: np.ndarray) -> dict[str, np.ndarray]:
        """Unweighted residuals per group, each (K, rows per sample)."""
        mech = self.candidate(values)
        s = self.samples
        named = {n: v for (n, *_), v in zip(self.params, values)}
        bias = named.get("load_cell_bias", 0.0)
        T = s.tensions - bias
        y = self.y.copy()
        for (name, g, where, *_), v in zip(self.params, values):
            if g == "offsets":
                y[:, where] -= v  # a reading = the true coordinate + the encoder's zero offset
        EA = float(mech.config["cable_stiffness"])
        T0 = np.maximum(np.nan_to_num(np.asarray(mech.statics(mech.home).tensions, float)), 0.0)
        stretch = (np.maximum(T, 0.0) - T0) * self.elastic_lengths / EA
        P = mech._pull_inside(P)
        q, delta = mech._routing(P, mech._ik(P)[2] - stretch)
        model_y = q if delta is None or not self.spring else np.concatenate([q, delta], axis=1)
        out = {"encoders": model_y - y}
        S = mech.layout.spans(P).unit  # (K, m, d)
        out["force_balance"] = np.einsum("kjd,kj->kd", S, T) + mech._forces(None, self.K)
        if self.spring:
            _, ba, _, bb = mech.routing
            carried = ba * T[:, 0::2] + bb * T[:, 1::2]
            out["springs"] = carried - mech.spring_force(y[:, q.shape[1]:])
        if s.ee_position is not None:
            out["mocap"] = P - s.ee_position
        return out

    def residuals(self, x: np.ndarray) -> np.ndarray:
        theta, P = self.split(x)
        r = self.raw(self.values(theta), P)
        return np.concatenate([r[g] / self.std[g] for g in self.groups], axis=1).reshape(-1)

    def sparsity(self) -> np.ndarray:
        rows_per = sum(self._width(g) for g in self.groups)
        n = int((~self.fixed).sum())
        A = np.zeros((self.K * rows_per, n + self.K * self.mech.dof), dtype=int)
        A[:, :n] = 1
        for k in range(self.K):
            A[k * rows_per:(k + 1) * rows_per, n + k * self.mech.dof:n + (k + 1) * self.mech.dof] = 1
        return A

    def _width(self, g: str) -> int:
        m = self.mech
        return {"encoders": self.y.shape[1], "force_balance": m.dof, "springs": len(m.spring_names),
                "mocap": m.dof}[g]


def _radius_modelled(mech: Any) -> bool:
    """Whether the family models round frame pulleys (the planar rectangle, fixed pulleys)."""
    from .as_built import AsBuilt, apply_as_built
    try:
        apply_as_built(mech.config, AsBuilt({"pulley_radius": 0.001}))
    except Exception:  # noqa: BLE001 - a family that refuses a radius says so in its own error
        return False
    return True


def calibrate(mech: Any, samples: StaticSamples, estimate: Sequence[str] = DEFAULT, *, elastic_lengths: Any = None,
              std: dict[str, float] | None = None, use_ee: bool = True, refresh_lengths: bool | None = None
              ) -> CalibrationResult:
    """Identify the parameters ``estimate`` (groups of :data:`GROUPS`) of ``mech`` (the nominal
    model) from static ``samples`` (see the module doc). ``elastic_lengths``: each cable's
    stretching length (default: the simulated routing's, :func:`~cableloop_sim.compensation.simulated_elastic_lengths`);
    ``std``: prior sensor standard deviations by group (``encoders`` m, ``load_cells`` N, ``mocap``
    m; re-estimated from the residuals); ``use_ee``: use the samples' ee_position when present;
    ``refresh_lengths`` (default: when ``elastic_lengths`` is not given): refit at the stretching
    lengths of the first fit's robot (a MuJoCo model of it), so that the estimated EA is the
    robot's own rather than one absorbing the change of its pieces' lengths."""
    from scipy.optimize import least_squares

    if refresh_lengths is None:
        refresh_lengths = elastic_lengths is None
    if elastic_lengths is None:
        from .compensation import simulated_elastic_lengths
        elastic_lengths = simulated_elastic_lengths(mech)
    if not use_ee:
        samples = samples.without_ee()
    if len(samples) < 2:
        raise InputError(f"calibration needs static samples at several poses, got {len(samples)}")
    model = _Model(mech, samples, list(estimate), elastic_lengths)
    if not model.params:
        raise InputError(f"{mech.name}: none of {', '.join(estimate)} applies to this mechanism")
    prior = {**DEFAULT_STD, **(std or {})}
    model.std = {"encoders": prior["encoders"], "force_balance": prior["load_cells"], "springs": prior["load_cells"],
                 "mocap": prior["mocap"]}
    # poses to start from: the measured ones, else the nominal estimate (rigid-enough) of each
    from .estimation import StateEstimator
    from .compensation import StretchCompensation
    if samples.ee_position is not None:
        model.p0 = samples.ee_position.copy()
    else:
        est = StateEstimator(mech, StretchCompensation(mech, elastic_lengths=elastic_lengths))
        model.p0 = est.estimate_batch(samples.actuator_positions, samples.spring_deformations, samples.tensions)[0]
    nominal = model.values(np.zeros(len(model.params)))

    def fit(x0: np.ndarray) -> Any:
        sol = least_squares(model.residuals, x0, jac_sparsity=model.sparsity(), method="trf", x_scale="jac",
                            xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
        if not np.all(np.isfinite(sol.x)):
            raise SolverError("calibration: the least-squares solution is not finite")
        return sol

    def pose_x(P: np.ndarray) -> np.ndarray:
        return ((P - model.p0) / 1e-3).reshape(-1)

    # the residuals of the nominal model at its best poses (the before figure)
    model.fixed[:] = True
    before_sol = fit(np.zeros(model.K * mech.dof))
    _, P_nom = model.split(before_sol.x)
    before = model.raw(nominal, P_nom)
    model.fixed[:] = False
    x = np.concatenate([np.zeros(len(model.params)), pose_x(P_nom)])
    unidentifiable: list[str] = []
    if refresh_lengths:
        # the stretching lengths l_j are the candidate robot's own pieces (pulleys moved, wrapped
        # arcs): a first fit at the nominal ones, then the fit at the lengths of its result
        sol = fit(x)
        theta, P = model.split(sol.x)
        from .compensation import simulated_elastic_lengths
        # (the robot as its config describes it: the evaluations' fixed travel and stroke would
        # change the simulated guides, and with them the pieces)
        model.elastic_lengths = simulated_elastic_lengths(model.robot(model.values(theta)))
        model._cache.clear()
        x = sol.x
    for _ in range(4):
        sol = fit(x)
        for _ in range(2):  # each group's standard deviation from its own residuals, then refit
            theta, P = model.split(sol.x)
            r = model.raw(model.values(theta), P)
            for g in model.groups:
                model.std[g] = max(float(np.sqrt(np.mean(r[g] ** 2))), STD_FLOOR[g])
            sol = fit(sol.x)
        J = np.asarray(sol.jac.todense() if hasattr(sol.jac, "todense") else sol.jac)
        n = int((~model.fixed).sum())
        s_vals, null = _identifiability(J, n)
        if not null:
            # a direction the data see, but less well than the parameter's a-priori scale (1 mm
            # for a pulley, 10 % of EA, 1 N of preload ...): not identified either
            cov_x = 2 * sol.cost / max(J.shape[0] - J.shape[1], 1) * np.linalg.pinv(J.T @ J)
            ratio = np.sqrt(np.clip(np.diag(cov_x)[:n], 0.0, None))  # x is in units of the scales
            if ratio.size and ratio.max() > 1.0:
                null = [int(np.argmax(ratio))]
        if not null:
            break
        free = np.flatnonzero(~model.fixed)
        theta, P = model.split(sol.x)
        for i in (free[j] for j in null):
            model.fixed[i] = True
            unidentifiable.append(model.params[i][0])
        x = np.concatenate([theta[~model.fixed], pose_x(P)])
    else:
        sol = fit(x)  # at most 4 rounds of flagging: the last mask's fit
    theta, P = model.split(sol.x)
    values = model.values(theta)
    values[model.fixed] = nominal[model.fixed]
    after = model.raw(values, P)
    J = np.asarray(sol.jac.todense() if hasattr(sol.jac, "todense") else sol.jac)
    n = int((~model.fixed).sum())
    dof_r = max(J.shape[0] - J.shape[1], 1)
    s2 = float(2 * sol.cost / dof_r)
    cov_x = s2 * np.linalg.pinv(J.T @ J)
    scales = np.array([p[4] for p in model.params])[~model.fixed]
    cov = cov_x[:n, :n] * np.outer(scales, scales)
    s_vals, _ = _identifiability(J, n)
    std_free = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    params, k = [], 0
    for i, (name, g, where, nom, sc, unit) in enumerate(model.params):
        if model.fixed[i]:
            params.append(Parameter(name, nom, nom, float("inf"), False, unit))
        else:
            params.append(Parameter(name, nom, float(values[i]), float(std_free[k]), True, unit))
            k += 1
    dev, extra = model.deviations(values)
    rms = lambda r: {g: float(np.sqrt(np.mean(r[g] ** 2))) for g in model.groups}  # noqa: E731
    smax = s_vals.max() if s_vals.size else 1.0
    return CalibrationResult(mech, params, dev, rms(before), rms(after), before, after, P, cov, s_vals,
                             float(smax / max(s_vals.min(), 1e-300)) if s_vals.size else 1.0,
                             int(np.sum(s_vals > RANK_TOLERANCE * smax)), unidentifiable,
                             dict(model.std), len(samples), extra)


def _identifiability(J: np.ndarray, n: int) -> tuple[np.ndarray, list[int]]:
    """Singular values of the parameters' Jacobian with the poses eliminated (Schur complement,
    columns normalised), and the parameters (indices among the free ones) that dominate each
    direction below :data:`RANK_TOLERANCE`."""
    if n == 0:
        return np.zeros(0), []
    A, B = J[:, :n], J[:, n:]
    if B.shape[1]:
        # project out what the poses can explain: the parameters' part the data see
        Q, _ = np.linalg.qr(B)
        A = A - Q @ (Q.T @ A)
    norms = np.linalg.norm(A, axis=0)
    An = A / np.where(norms > 0, norms, 1.0)
    _, s, Vt = np.linalg.svd(An, full_matrices=False)
    null: list[int] = [int(i) for i in np.flatnonzero(norms <= 1e-12 * max(norms.max(), 1e-300))]
    for sv, v in zip(s, Vt):
        if sv < RANK_TOLERANCE * s.max():
            i = int(np.argmax(np.abs(v)))
            if i not in null:
                null.append(i)
    return s, null


def samples_from_simulation(sim: Any, poses: Any, settle: float = 2.5, average: float = 0.8, period: float = 0.004,
                            sensors: Any = None, compensation: Any = None, controller: Any = None) -> StaticSamples:
    """Static samples of a simulated robot (no ROS), as a calibration run records them: at each
    pose the controller's model (``controller``, default the simulated one) commands its
    set-points (stretch-compensated if ``compensation``) with its static feed-forward, the robot
    settles for ``settle`` s, and the sensor readings (``sensors``: a
    :class:`~cableloop_sim.sensors.Sensors`, default exact) every ``period`` s over the next
    ``average`` s are averaged (a lightly damped mode still ringing averages out, as in a dwell)."""
    mech = sim.mech if controller is None else controller
    P, _ = as_batch(poses, mech.dof, "poses")
    rows: dict[str, list[np.ndarray]] = {k: [] for k in ("q", "d", "T", "p")}
    steps = max(1, int(round(period / sim.timestep)))
    for p in P:
        st = mech.statics(p)
        q = compensation.actuator_positions(p, st.tensions) if compensation is not None else mech.inverse_kinematics(p).actuators
        sim.set_configuration(p)
        sim.command(q, effort=np.nan_to_num(st.actuator_forces))
        sim.step(int(round(settle / sim.timestep)))
        acc: dict[str, list[np.ndarray]] = {k: [] for k in rows}
        for _ in range(max(1, int(round(average / period)))):
            sim.step(steps)
            s = sim.state()
            r = sensors.read(s) if sensors is not None else None
            acc["q"].append(s.actuator_positions if r is None else r.actuator_positions)
            acc["d"].append(s.spring_deformations if r is None else r.spring_deformations)
            acc["T"].append(np.array([s.cable_tensions[c] for c in sim.mech.cable_names]) if r is None else r.tensions)
            acc["p"].append(s.ee_position if r is None else r.ee_position)
        for k in rows:
            rows[k].append(np.mean(acc[k], axis=0))
    d = np.array(rows["d"]) if mech.spring_names else None
    n = max(1, int(round(average / period)))
    return StaticSamples(np.array(rows["q"]), d, np.array(rows["T"]), np.array(rows["p"]), np.full(len(P), n), P.copy())


def residual_as_built(model: Any, robot: Any) -> dict[str, Any]:
    """The as-built description of ``robot`` (a mechanism) relative to ``model`` (the config
    the controller runs, e.g. a calibrated one): every physical key whose value differs, with
    ``pulley_offsets`` as the differences of the two robots' offsets. ``cableloop run --mechanism
    MODEL --as-built FILE`` then simulates ``robot`` under the controller of ``model`` (how the
    benchmarks check a calibration against the truth)."""
    from .as_built import as_built_keys, config_differences
    from .registry import family_class
    a, b = model.config.to_dict(), robot.config.to_dict()
    allowed = set(as_built_keys(family_class(model.config.family).full_schema()))
    out: dict[str, Any] = {"mechanism": model.name}
    offsets: dict[str, list[float]] = {}
    for key, _, _ in config_differences(a, b):
        parts = key.split(".")
        name = parts[1] if len(parts) > 1 else parts[0]
        if name == "pulley_offsets" and len(parts) == 3:
            pa = np.asarray(a["pulleys"]["pulley_offsets"].get(parts[2], [0.0] * model.dof), float)
            pb = np.asarray(b["pulleys"]["pulley_offsets"].get(parts[2], [0.0] * model.dof), float)
            offsets[parts[2]] = (pb - pa).tolist()
        elif name in allowed and name != "pulley_offsets":
            out[name] = b[parts[0]][name]
    if offsets:
        out["pulley_offsets"] = offsets
    return out
