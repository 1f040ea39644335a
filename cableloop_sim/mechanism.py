"""The mechanism model every family shares (contract section 2).

Conventions, the same for every mechanism:

* ``f_ext`` is the force the environment applies to the end-effector (a payload's weight is
  ``(0, -m g)``). The cables balance it: ``sum_j f_j s_j + f_ext = 0``. Chapters 3 and 4 write
  ``sum_j f_j s_j = f_e`` (Eq. 3.6, 4.5), i.e. their f_e is ``-f_ext``; ch. 2 (2.13) and ch. 7
  (7.41) use the physical force, as here. With ``gravity: true`` the end-effector's weight is added.
* Each actuator has a position q (slider displacement, or cable reeled in by a winch) and a
  force f_m that does work ``f_m q_dot``; each spring a deformation delta and a force f_s, so that
  virtual work reads ``f_m . q_dot - f_s . delta_dot + f_ext . p_dot = 0``.
* Every method takes one pose (dof,) or a batch (N, dof) and answers with the same leading shape.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ._arrays import as_batch, broadcast_rows, finite_scalar, require_finite, unbatch
from .config import COMMON_SCHEMA, MechanismConfig, Schema, merge_schema
from .errors import ConfigError, InputError, NotApplicableError, SolverError
from .feasibility import Bounds, Loads, Verdict, all_of, feasible, judge
from .friction import slip_of, slip_patterns
from .geometry import Footprint
from .zonotope import Zonotopes

GRAVITY = 9.80665


class _Result:
    """Base of the result records: arrays by name, springs guarded for spring-less mechanisms."""

    _mechanism: str

    def _springs(self, value: np.ndarray | None, what: str) -> np.ndarray:
        if value is None:
            raise NotApplicableError(f"{self._mechanism} has no springs, so it has no {what}")
        return value


@dataclass(frozen=True)
class Kinematics(_Result):
    """Inverse kinematics: ``actuators`` q, ``springs`` delta, ``cable_lengths`` |PA_i|, |PB_i|..."""

    actuators: np.ndarray
    cable_lengths: np.ndarray
    spring_deformations: np.ndarray | None
    _mechanism: str

    @property
    def springs(self) -> np.ndarray:
        return self._springs(self.spring_deformations, "spring deformations")


@dataclass(frozen=True)
class Forces(_Result):
    """Statics or dynamics: tensions by cable, actuator forces, spring forces, feasibility."""

    tensions: np.ndarray
    actuator_forces: np.ndarray
    _spring_forces: np.ndarray | None
    feasible: np.ndarray  # every limit of the feasibility rule satisfied (``verdict``)
    slack: np.ndarray  # per cable: tension below f_min
    _mechanism: str
    verdict: Verdict | None = None  # the rule's answer, batched (length 1 for one pose)
    #: with pulley friction: the tension of each cable beyond its frame pulley, (..., n_cables, k)
    loop_tensions: np.ndarray | None = None

    @property
    def spring_forces(self) -> np.ndarray:
        return self._springs(self._spring_forces, "spring forces")

    @property
    def lowest_tensions(self) -> np.ndarray:
        """The lowest tension anywhere along each cable (the span's without friction)."""
        if self.loop_tensions is None:
            return self.tensions
        return np.minimum(self.tensions, self.loop_tensions.min(axis=-1))


    def reason(self, i: int = 0) -> str:
        """The limits broken at pose i in words ('' if feasible), e.g. ``cable a1 would need
        446 N (max 100 N)``."""
        return "" if self.verdict is None else self.verdict.reason(i)


@dataclass(frozen=True)
class TensionBounds:
    """The lowest and highest tension anywhere along each cable over both directions of a motion
    (or, for a pose at rest, over every way its pulleys may have last slipped), (..., n_cables)."""

    low: np.ndarray
    high: np.ndarray
    #: the largest |actuator force| over the same directions, (..., n_act)
    actuator_force: np.ndarray | None = None


@dataclass(frozen=True)
class Modes:
    """Small oscillations: squared angular frequencies (ascending) and unit mode directions (columns)."""

    omega2: np.ndarray
    modes: np.ndarray

    def __iter__(self):  # allows ``omega2, modes = mech.natural_frequencies(p)``
        return iter((self.omega2, self.modes))


class Mechanism:
    """A cable mechanism loaded from its config. Families override the underscored hooks,
    which work on validated batches (N, dof) and physical external forces (N, dof)."""

    family: ClassVar[str] = ""
    schema: ClassVar[Schema] = {}
    dof: int
    actuator_names: list[str]
    cable_names: list[str]
    spring_names: list[str] = []
    footprint: Footprint

    def __init__(self, config: MechanismConfig):
        self.config = config
        self.name = config.name
        self._setup()
        self.home = np.zeros(self.dof) if not hasattr(self, "home") else self.home
        self.bounds = np.stack([self.footprint.lower, self.footprint.upper])
        self.limits = self._make_limits()

    @classmethod
    def full_schema(cls) -> dict[str, dict[str, Any]]:
        return merge_schema(COMMON_SCHEMA, cls.schema)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} ({self.dof}-DOF, {len(self.actuator_names)} actuators, cables {' '.join(self.cable_names)})>"

    # ----------------------------------------------------------------- family hooks
    def _setup(self) -> None:
        raise NotImplementedError

    def _ik(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """(actuators (N, n_act), spring deformations (N, n_spring) or None, cable lengths (N, n_cable))."""
        raise NotImplementedError

    def _routing(self, P: np.ndarray, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The routing: (actuator positions (N, n_act), spring deformations (N, n_spring) or None)
        at which cables whose rigid lengths are ``lengths`` (N, n_cable; the ``cable_lengths`` of
        :meth:`_ik`) hold P at P. :meth:`_ik` is this at the cables' geometric lengths; the
        stretch compensation (:mod:`cableloop_sim.compensation`) calls it at the lengths less
        each cable's elastic stretch. Families whose routing is not a function of these lengths
        alone leave it undefined."""
        raise NotApplicableError(f"{self.name}: its routing (cable lengths -> actuator positions) is not "
                                 f"available to the stretch compensation")

    def _jacobian(self, P: np.ndarray) -> np.ndarray:
        """dq/dp, (N, n_act, dof)."""
        raise NotImplementedError

    def _spring_jacobian(self, P: np.ndarray) -> np.ndarray:
        """d delta/dp, (N, n_spring, dof)."""
        raise NotApplicableError(f"{self.name} has no springs")

    def _statics(self, P: np.ndarray, F: np.ndarray, floor: float | None = None) -> tuple:
        """(tensions, actuator forces, spring forces or None[, distribution found or None[,
        (actuator positions, spring deformations or None) if computed on the way]]) for physical
        external forces F. ``floor`` (redundant families): the lower end of the tension window
        their distribution works in, if not the config's ``min_tension``."""
        raise NotImplementedError

    def _dynamics(self, P: np.ndarray, V: np.ndarray, A: np.ndarray, F: np.ndarray,
                  floor: float | None = None) -> tuple:
        raise NotImplementedError

    def _force_box(self, P: np.ndarray, f_min: float, f_max: float | None, **options: Any) -> tuple[np.ndarray, ...]:
        """The cable force set as ``c + G lam``, ``lo <= lam <= hi``: (c, G, lo, hi)."""
        raise NotImplementedError

    def _mass_matrix(self, P: np.ndarray, include_inertia: bool) -> np.ndarray:
        """Effective mass seen at the end-effector, m_p I + J^T M_m J + J_delta^T M_c J_delta."""
        N = P.shape[0]
        M = np.broadcast_to(self.end_effector_mass * np.eye(self.dof), (N, self.dof, self.dof)).copy()
        if include_inertia:
            J = self._jacobian(P)
            M += self.actuator_mass * np.einsum("nai,naj->nij", J, J)
            if self.spring_names and self.carriage_mass > 0:
                Jd = self._spring_jacobian(P)
                M += self.carriage_mass * np.einsum("nai,naj->nij", Jd, Jd)
        return M

    # ----------------------------------------------------------------- helpers
    @property
    def end_effector_mass(self) -> float:
        return float(self.config["end_effector_mass"])

    @property
    def actuator_mass(self) -> float:
        return float(self.config["actuator_mass"])

    @property
    def carriage_mass(self) -> float:
        return float(self.config.get("carriage_mass", 0.0))

    @property
    def gravity_vector(self) -> np.ndarray:
        g = np.zeros(self.dof)
        if self.config.get("gravity", False):
            g[-1] = -GRAVITY
        return g

    def _poses(self, p: Any, name: str = "p") -> tuple[np.ndarray, bool]:
        P, single = as_batch(p, self.dof, name)
        self.footprint.check(P, self.name)
        return P, single

    def _forces(self, f_ext: Any, n: int) -> np.ndarray:
        """Physical external force per pose, with the end-effector's weight if gravity is on."""
        F = np.zeros((n, self.dof)) if f_ext is None else broadcast_rows(f_ext, n, self.dof, "f_ext")
        return F + self.end_effector_mass * self.gravity_vector

    def _floor(self, f_min: Any) -> float:
        """The tension floor of a call: ``f_min`` if given, else the config's ``min_tension``."""
        return self.limits.min_tension if f_min is None else finite_scalar(f_min, "f_min", minimum=0.0)

    def _loads(self, P: np.ndarray, out: tuple) -> Loads:
        """The rule's input from a statics/dynamics hook's output at poses P (positions by IK)."""
        q = delta = None
        if self.limits.travel is not None or self.limits.stroke is not None:
            q, delta = out[4] if len(out) > 4 and out[4] is not None else self._ik(P)[:2]
        return Loads(out[0], out[1], out[2], q, delta, out[3] if len(out) > 3 else None,
                     out[5] if len(out) > 5 else None)

    def _verdict(self, P: np.ndarray, out: tuple, f_min: float) -> Verdict:
        """The feasibility rule (:func:`cableloop_sim.feasibility.judge`) on a hook's output."""
        return judge(self._loads(P, out), self.limits.with_floor(f_min))

    def _feasible(self, P: np.ndarray, out: tuple, f_min: float) -> np.ndarray:
        """Only ``_verdict(...).feasible`` (:func:`cableloop_sim.feasibility.feasible`), faster."""
        return feasible(self._loads(P, out), self.limits.with_floor(f_min))

    def _package(self, P: np.ndarray, out: tuple, single: bool, f_min: float,
                 verdict: Verdict | None = None) -> Forces:
        """Results of ``_statics``/``_dynamics``: (tensions, actuator forces, spring forces or None
        [, distribution found[, positions[, loop tensions]]]), judged by the feasibility rule
        (``verdict``: already judged, e.g. over the slip patterns of friction)."""
        tensions, actuator_forces, spring_forces = out[:3]
        require_finite(tensions, f"{self.name} cable tensions")
        if verdict is None:
            verdict = self._verdict(P, out, f_min)
        loop = out[5] if len(out) > 5 else None
        lowest = tensions if loop is None else np.minimum(tensions, loop.min(axis=-1))
        slack = lowest < f_min - 1e-9 * (1.0 + np.abs(lowest))
        if spring_forces is not None:
            spring_forces = unbatch(spring_forces, single)
        return Forces(unbatch(tensions, single), unbatch(actuator_forces, single), spring_forces,
                      unbatch(verdict.feasible, single), unbatch(slack, single), self.name, verdict,
                      None if loop is None else unbatch(loop, single))

    # ----------------------------------------------------------------- friction (issue 13)
    @property
    def frictional(self) -> bool:
        """Whether any frame pulley has friction (config ``pulleys.friction_*``)."""
        layout = getattr(self, "layout", None)
        return layout is not None and not layout.frictionless

    def _span_rates(self, P: np.ndarray, V: np.ndarray) -> np.ndarray:
        """L_dot_j = -s_j . v of every span (the length's gradient is -s_j, round pulleys too)."""
        return -np.einsum("nkd,nd->nk", self.layout.spans(P).unit, V)

    def _slip(self, P: np.ndarray, V: np.ndarray) -> np.ndarray:
        """Which way each frame pulley slips under end-effector velocity V (+1: the span
        lengthens, the cable leaves towards P; 0: at rest)."""
        return slip_of(self._span_rates(P, V), np.linalg.norm(V, axis=1)[:, None])

    def _slips(self, P: np.ndarray, V: np.ndarray | None = None) -> list[np.ndarray | None]:
        """The slip states to judge at poses P moving at V (None: at rest): [None] without
        friction (today's code path); the slip of the motion where a pose moves, and every corner
        of the stuck pulleys' ratio box where it rests (static friction holds any ratio between
        the two directions', :func:`cableloop_sim.friction.slip_patterns`)."""
        if not self.frictional:
            return [None]
        N, m = P.shape[0], len(self.layout.names)
        s = np.zeros((N, m)) if V is None else self._slip(P, V)
        rest = ~np.any(s != 0, axis=1)
        if not np.any(rest):
            return [s]
        return [np.where(rest[:, None], pattern[None], s) for pattern in slip_patterns(m)]

    @staticmethod
    def _with_slip(slip: np.ndarray | None) -> dict[str, Any]:
        return {} if slip is None else {"slip": slip}

    def _static_checks(self, P: np.ndarray, F: np.ndarray, floor: float) -> list[tuple]:
        """The statics hook's outputs the rule judges a pose at rest by (one without friction)."""
        return [self._statics(P, F, floor, **self._with_slip(s)) for s in self._slips(P)]

    def _motion_checks(self, P: np.ndarray, V: np.ndarray, A: np.ndarray, F: np.ndarray,
                       floor: float | None) -> list[tuple]:
        """The dynamics hook's outputs the rule judges motion samples by (one without friction,
        or when every sample moves)."""
        return [self._dynamics(P, V, A, F, floor, **self._with_slip(s)) for s in self._slips(P, V)]

    def _motion_verdict(self, P: np.ndarray, V: np.ndarray, A: np.ndarray, F: np.ndarray, floor: float) -> Verdict:
        """The feasibility rule on motion samples (the planner's), friction included."""
        return all_of([self._verdict(P, out, floor) for out in self._motion_checks(P, V, A, F, floor)])

    def _motion_feasible(self, P: np.ndarray, V: np.ndarray, A: np.ndarray, F: np.ndarray, floor: float) -> np.ndarray:
        """Only ``_motion_verdict(...).feasible``, faster."""
        return np.logical_and.reduce([self._feasible(P, out, floor) for out in self._motion_checks(P, V, A, F, floor)])

    def tension_bounds(self, p: Any, f_ext: Any = None, motion: Any = None) -> TensionBounds:
        """The lowest and highest tension anywhere along each cable at pose p when it moves one
        way along ``motion`` (a velocity direction) and then the other: the quasi-static
        hysteresis band of pulley friction. ``motion`` None: at rest after any motion (every
        corner of the stuck pulleys' ratio box). Without friction both are the statics' tensions."""
        P, single = self._poses(p)
        F = self._forces(f_ext, P.shape[0])
        floor = self._floor(None)
        if motion is None or not self.frictional:
            outs = self._static_checks(P, F, floor)
        else:
            V = broadcast_rows(motion, P.shape[0], self.dof, "motion")
            s = self._slip(P, V)
            outs = [self._statics(P, F, floor, slip=s), self._statics(P, F, floor, slip=-s)]
        loads = [self._loads(P, out).tension_extremes() for out in outs]
        low = np.min([lo for lo, _ in loads], axis=0)
        high = np.max([hi for _, hi in loads], axis=0)
        f_m = np.max([np.abs(out[1]) for out in outs], axis=0)
        return TensionBounds(unbatch(low, single), unbatch(high, single), unbatch(f_m, single))

    # ----------------------------------------------------------------- limits
    def _make_limits(self) -> Bounds:
        """The bounds of the feasibility rule from the config: tension window, actuator force,
        and, where the family has them, slider ``travel`` and spring ``stroke`` (defaults: what
        the geometry needs over the whole footprint, see :meth:`_default_travel`)."""
        cfg = self.config
        lo, hi = float(cfg["min_tension"]), float(cfg["max_tension"])  # lo <= hi: checked on load
        q0, d0, _ = self._ik(self.home[None])
        travel = stroke = None
        if self._has_key("travel"):
            travel = self._motion_range("travel", self.actuator_names, q0[0], self._default_travel, "position")
        if self._has_key("stroke") and self.spring_names:
            stroke = self._motion_range("stroke", self.spring_names, d0[0], self._default_stroke, "deformation")
        return Bounds(lo, hi, float(cfg["max_actuator_force"]), travel, stroke, tuple(self.cable_names),
                      tuple(self.actuator_names), tuple(self.spring_names))

    def _has_key(self, key: str) -> bool:
        return any(key in values for values in self.config.sections.values())

    def _motion_range(self, key: str, names: list[str], home: np.ndarray, default, what: str) -> np.ndarray:
        cfg = self.config
        section = next(sec for sec, values in cfg.sections.items() if key in values)
        value = cfg[key]
        if value is None:
            return np.asarray(default(), dtype=float).reshape(len(names), 2)
        arr = np.asarray(value, dtype=float)
        where = f"{cfg.source}: '{section}.{key}'"
        if arr.shape == (2,):
            arr = np.tile(arr, (len(names), 1))
        elif arr.shape != (len(names), 2):
            raise ConfigError(f"{where} must be one [low, high] range or {len(names)} of them "
                              f"({', '.join(names)}), got {value!r}")
        for name, (a, b), h in zip(names, arr, home):
            if not a - 1e-12 <= h <= b + 1e-12:
                raise ConfigError(f"{where}: [{a:g}, {b:g}] m does not contain the {what} of {name} at the home "
                                  f"pose ({h:.6g} m)")
        return arr

    def _footprint_samples(self, n: int | None = None) -> np.ndarray:
        """Poses covering the footprint for the default ranges: a grid, and the pulleys approached
        to 0.1 %."""
        lo, hi = self.footprint.lower, self.footprint.upper
        n = n or (41 if self.dof == 2 else 17)
        axes = [np.linspace(l, h, n) for l, h in zip(lo, hi)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, self.dof)
        grid = np.concatenate([grid, self.home + 0.999 * (self.footprint.vertices - self.home)])
        return grid[self.footprint.contains(grid)]

    def _sampled_range(self, values: np.ndarray) -> np.ndarray:
        """[min, max] per column of samples, widened by 2 % of the span at both ends (the
        extremes may fall between samples; a guide's hard stop in the simulator must leave room
        for the cables' stretch where the rigid model reaches the extreme), (n, 2)."""
        lo, hi = values.min(axis=0), values.max(axis=0)
        pad = 0.02 * (hi - lo) + 1e-9 * self.footprint.scale
        return np.stack([lo - pad, hi + pad], axis=1)

    def _default_travel(self) -> np.ndarray:
        """Default slider travel: the range of q over the footprint (sampled, widened 2 %), so that
        it removes no pose of the footprint; families whose extremes are known exactly override it."""
        return self._sampled_range(self._ik(self._footprint_samples())[0])

    def _default_stroke(self) -> np.ndarray:
        """Default spring stroke: the range of delta over the footprint (as :meth:`_default_travel`)."""
        return self._sampled_range(self._ik(self._footprint_samples())[1])

    # ----------------------------------------------------------------- public API
    def inverse_kinematics(self, p: Any) -> Kinematics:
        """Actuator positions, spring deformations and cable span lengths at pose(s) p."""
        P, single = self._poses(p)
        q, delta, lengths = self._ik(P)
        return Kinematics(unbatch(q, single), unbatch(lengths, single),
                          None if delta is None else unbatch(delta, single), self.name)

    def forward_kinematics(self, q: Any) -> np.ndarray | list[np.ndarray]:
        """Every pose inside the footprint whose inverse kinematics gives actuator positions q.

        One q (n_act,) gives an array (k, dof) of assembly modes; a batch gives a list of them.
        """
        Q, single = as_batch(q, len(self.actuator_names), "q")
        sols = self._fk(Q)
        return sols[0] if single else sols

    def _fk(self, Q: np.ndarray) -> list[np.ndarray]:
        """Default FK: multi-start Gauss-Newton on ik(p) = q from a grid of seeds over the footprint."""
        seeds = self._fk_seeds()
        N, S = Q.shape[0], seeds.shape[0]
        P = np.tile(seeds, (N, 1))
        target = np.repeat(Q, S, axis=0)
        scale = self.footprint.scale
        for _ in range(80):
            P = self._pull_inside(P)
            step = _batched_lstsq(self._jacobian(P), self._ik(P)[0] - target)
            size = np.linalg.norm(step, axis=1)
            step *= np.minimum(1.0, 0.1 * scale / np.maximum(size, 1e-300))[:, None]  # trust region
            P = P - step
            if np.all(size < 1e-13 * scale):
                break
        P = self._pull_inside(P)
        resid = np.linalg.norm(self._ik(P)[0] - target, axis=1)
        ok = (resid < 1e-9 * (1.0 + np.abs(target).max(axis=1))) & self.footprint.contains(P)
        return [unique_rows(P[i * S:(i + 1) * S][ok[i * S:(i + 1) * S]], 1e-7 * scale) for i in range(N)]

    def _fk_seeds(self) -> np.ndarray:
        lo, hi = self.footprint.lower, self.footprint.upper
        axes = [np.linspace(l + 0.05 * (h - l), h - 0.05 * (h - l), 7 if self.dof == 2 else 5) for l, h in zip(lo, hi)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, self.dof)
        return grid[self.footprint.margin(grid) > 0]

    def _pull_inside(self, P: np.ndarray) -> np.ndarray:
        """Iterates that left the footprint are pulled half-way back to the home pose (keeps spans defined)."""
        bad = self.footprint.margin(P) < 0
        if np.any(bad):
            P = P.copy()
            P[bad] = self.home + 0.5 * (P[bad] - self.home)
        return P

    def jacobian(self, p: Any) -> np.ndarray:
        """dq/dp at p, (n_act, dof) or (N, n_act, dof): q_dot = J p_dot."""
        P, single = self._poses(p)
        return unbatch(require_finite(self._jacobian(P), f"{self.name} Jacobian"), single)

    def spring_jacobian(self, p: Any) -> np.ndarray:
        """d delta/dp at p: delta_dot = J_delta p_dot (Eq. 6.7)."""
        P, single = self._poses(p)
        return unbatch(self._spring_jacobian(P), single)

    def statics(self, p: Any, f_ext: Any = None, f_min: float | None = None, motion: Any = None) -> Forces:
        """Cable tensions, actuator and spring forces holding pose p against f_ext.

        ``feasible`` is the feasibility rule (:mod:`cableloop_sim.feasibility`): every tension in
        [f_min, max_tension], every actuator force within +-max_actuator_force, every spring
        within its stroke and slider within its travel; ``verdict`` says which limit binds and
        :meth:`Forces.reason` puts it in words. ``f_min`` defaults to the config's
        ``min_tension`` (for the redundant mechanisms it is also the floor of the tension
        distribution); ``slack`` marks the cables below it (by position in ``cable_names``).

        With pulley friction (:mod:`cableloop_sim.friction`) the statics depend on which way the
        cables last slipped: ``motion`` (a velocity direction, (dof,) or per pose) gives the
        quasi-static tensions while moving that way, the actuator forces including the friction
        they overcome, and ``loop_tensions`` those beyond each frame pulley. Without ``motion``
        the pose is at rest: the reported tensions are those of stuck pulleys at ratio 1 and the
        rule judges every way they may have last slipped (:meth:`tension_bounds`).
        """
        P, single = self._poses(p)
        floor = self._floor(f_min)
        F = self._forces(f_ext, P.shape[0])
        if not self.frictional:
            return self._package(P, self._statics(P, F, floor), single, floor)
        if motion is not None:
            V = broadcast_rows(motion, P.shape[0], self.dof, "motion")
            slips = self._slips(P, V)  # a pose given no motion (v = 0) rests: every slip corner
            verdict = None if len(slips) == 1 else all_of(
                [self._verdict(P, self._statics(P, F, floor, slip=s), floor) for s in slips])
            return self._package(P, self._statics(P, F, floor, slip=self._slip(P, V)), single, floor, verdict)
        verdict = all_of([self._verdict(P, out, floor) for out in self._static_checks(P, F, floor)])
        return self._package(P, self._statics(P, F, floor, slip=np.zeros((P.shape[0], len(self.layout.names)))),
                             single, floor, verdict)

    def dynamics(self, p: Any, v: Any, a: Any, f_ext: Any = None, f_min: float | None = None) -> Forces:
        """Tensions and actuator forces along a trajectory (p, p_dot, p_ddot) (Eqs. 6.13-6.14),
        judged by the feasibility rule as :meth:`statics` (actuator forces include inertia)."""
        P, single = self._poses(p)
        V = broadcast_rows(v, P.shape[0], self.dof, "v")
        A = broadcast_rows(a, P.shape[0], self.dof, "a")
        floor = self._floor(f_min)
        F = self._forces(f_ext, P.shape[0])
        out = self._dynamics(P, V, A, F, floor)  # with friction: each sample's slip from V (0 at rest)
        verdict = self._motion_verdict(P, V, A, F, floor) if self.frictional else None
        return self._package(P, out, single, floor, verdict)

    def held_response(self, p: Any) -> np.ndarray:
        """Change of the cable tensions per newton of unexpected external force, actuators held,
        (..., n_cables, dof). Non-redundant mechanisms: a held transmission is rigid (the sliders fix
        the pose, Sec. 3.2), so it is the statics' own dependence on the force, exact since the
        statics are affine in it. Redundant families override it with the cables' stretch
        (:func:`cableloop_sim.tension.held_response`)."""
        P, single = self._poses(p)
        n = P.shape[0]
        base = self._statics(P, self._forces(None, n))[0]
        cols = []
        for i in range(self.dof):
            e = np.zeros(self.dof)
            e[i] = 1.0
            cols.append(self._statics(P, self._forces(e, n))[0] - base)
        return unbatch(np.stack(cols, axis=-1), single)

    def force_set(self, p: Any, f_min: float = 0.0, f_max: float | None = None, **options: Any) -> Zonotopes:
        """The zonotopes of cable forces available at p (the thesis's sets A, B, C, D);
        ``options`` are family-specific (e.g. ``actuator_bounds`` of the three-loop mechanism)."""
        P, _ = self._poses(p)
        f_min = finite_scalar(f_min, "f_min", minimum=0.0)
        if f_max is not None:
            f_max = finite_scalar(f_max, "f_max")
            if f_max < f_min:
                raise InputError(f"f_max ({f_max}) must be >= f_min ({f_min})")
        return Zonotopes.from_box(*self._force_box(P, f_min, f_max, **options))

    def available_force_set(self, p: Any, f_min: float = 0.0, f_max: float | None = None,
                            **options: Any) -> np.ndarray | list[np.ndarray]:
        """Vertices of the set of forces the cables can exert on P (an external force f_ext is
        sustainable iff -f_ext is in it). Planar vertices are in counter-clockwise order."""
        _, single = as_batch(p, self.dof, "p")
        verts = self.force_set(p, f_min, f_max, **options).vertices()
        return verts[0] if single else verts

    def max_isotropic_force(self, p: Any, f_min: float = 0.0, f_max: float | None = None,
                            **options: Any) -> np.ndarray | float:
        """r_f: the largest force magnitude available in every direction at p (0 outside)."""
        _, single = as_batch(p, self.dof, "p")
        r = self.force_set(p, f_min, f_max, **options).inradius()
        return float(r[0]) if single else r

    def in_workspace(self, p: Any, f_ext_box: Any = None, f_min: float | None = None) -> np.ndarray | bool:
        """Static workspace membership by the feasibility rule (:meth:`feasibility`): feasible for
        zero external force, or for every corner of the box ``|f_ext_j| <= f_ext_box_j`` (the
        statics are affine in the force, so the corners suffice, App. A). ``f_min`` defaults to
        the config's ``min_tension``. Poses outside the footprint are simply not in it."""
        P, single = as_batch(p, self.dof, "p")
        floor = self._floor(f_min)
        corners = self.box_corners(f_ext_box)
        inside = self.footprint.contains(P)
        out = np.zeros(P.shape[0], dtype=bool)
        if np.any(inside):
            out[inside] = self._in_workspace(P[inside], corners, floor)
        return bool(out[0]) if single else out

    def feasibility(self, p: Any, f_ext_box: Any = None, f_min: float | None = None) -> Verdict:
        """The feasibility rule's verdict at poses p (all inside the footprint) over the corners of
        the force box (each limit at its worst corner): which limit binds, for which cable,
        actuator or spring, by how much (``Verdict.reason(i)``)."""
        P, _ = self._poses(p)
        return self._box_verdict(P, self.box_corners(f_ext_box), self._floor(f_min))

    def _box_verdict(self, P: np.ndarray, corners: np.ndarray, floor: float) -> Verdict:
        n = P.shape[0]
        return all_of([self._verdict(P, out, floor) for c in corners
                       for out in self._static_checks(P, self._forces(c, n), floor)])

    def box_corners(self, f_ext_box: Any) -> np.ndarray:
        """The corners of an external-force box (scalar, (dof,) half-widths or (2, dof) corners), unique."""
        if f_ext_box is None:
            return np.zeros((1, self.dof))
        box = np.asarray(f_ext_box, dtype=float)
        if box.ndim == 0:
            box = np.full(self.dof, float(box))
        if box.shape == (2, self.dof):
            lo, hi = box
        elif box.shape == (self.dof,):
            lo, hi = -np.abs(box), np.abs(box)
        else:
            raise InputError(f"f_ext_box must be a scalar, ({self.dof},) half-widths or (2, {self.dof}) corners, got shape {box.shape}")
        if not np.all(np.isfinite(box)):
            raise InputError("f_ext_box is not finite")
        if np.array_equal(lo, hi):
            return np.array(lo, dtype=float)[None]  # one force (every goal the node plans)
        grid = np.stack(np.meshgrid(*zip(lo, hi), indexing="ij"), axis=-1).reshape(-1, self.dof)
        return np.unique(grid, axis=0)  # a single force (lo = hi) is one corner, not 2^dof

    def _in_workspace(self, P: np.ndarray, corners: np.ndarray, f_min: float) -> np.ndarray:
        """The rule at every corner of the force box (poses inside the footprint)."""
        n = P.shape[0]
        ok = np.ones(n, dtype=bool)
        for c in corners:
            for out in self._static_checks(P, self._forces(c, n), f_min):
                ok &= self._feasible(P, out, f_min)
        return ok

    def natural_frequencies(self, p: Any, include_inertia: bool = True) -> Modes:
        """Squared angular frequencies and mode directions of small oscillations about p, with the
        actuators in force mode and constant-force springs, i.e. the cable tensions frozen at their
        static values (Sec. 6.5; Eq. 6.58 at the centre). The stiffness is -dQ/dp of the
        generalised force Q(p) = J(p)^T f_m - J_delta(p)^T f_s; ``include_inertia`` adds the actuator
        and carriage masses to m_p through the Jacobians."""
        P, single = self._poses(p)
        st = self._statics(P, self._forces(None, P.shape[0]))
        f_m, f_s = st[1], st[2]
        h = 1e-6 * self.footprint.scale
        K = np.empty((P.shape[0], self.dof, self.dof))
        for j in range(self.dof):
            dp = np.zeros(self.dof)
            dp[j] = h
            K[:, :, j] = -(self._generalised_force(P + dp, f_m, f_s) - self._generalised_force(P - dp, f_m, f_s)) / (2 * h)
        K = 0.5 * (K + K.transpose(0, 2, 1))
        M = self._mass_matrix(P, include_inertia)
        L = np.linalg.cholesky(M)
        Linv = np.linalg.inv(L)
        w2, y = np.linalg.eigh(Linv @ K @ Linv.transpose(0, 2, 1))
        modes = Linv.transpose(0, 2, 1) @ y
        modes /= np.linalg.norm(modes, axis=1, keepdims=True)
        return Modes(unbatch(w2, single), unbatch(modes, single))

    def _generalised_force(self, P: np.ndarray, f_m: np.ndarray, f_s: np.ndarray | None) -> np.ndarray:
        Q = np.einsum("nai,na->ni", self._jacobian(P), f_m)
        if f_s is not None:
            Q -= np.einsum("nai,na->ni", self._spring_jacobian(P), f_s)
        return Q

    def span_points(self, p: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The free cable spans at one pose, for drawing: (starts, ends, cable index of each span).

        Default: every span runs from P to a fixed pulley in ``self.anchors``, span j belonging to
        cable ``self.span_cables[j]`` (one span per cable unless a family says otherwise).
        Defined for any finite pose, outside the footprint too: a robot pushed off its frame is
        still drawn where it is."""
        P, _ = as_batch(p, self.dof, "p")
        ends = self._span_anchors(P[0])
        cables = np.asarray(getattr(self, "span_cables", np.arange(len(ends))), dtype=int)
        return np.broadcast_to(P[0], ends.shape).copy(), ends, cables

    def _span_anchors(self, p: np.ndarray) -> np.ndarray:
        layout = getattr(self, "layout", None)
        if layout is not None:  # tangent points of round pulleys, else the pulleys themselves
            return layout.span_ends(p)
        return np.asarray(self.anchors, dtype=float)

    def max_trajectory_frequency(self, direction: Any, amplitude: float, center: Any = None,
                                 f_min: float = 0.0, samples: int = 720) -> float:
        """omega_max before a cable goes slack on p(t) = center + amplitude sin(omega t) direction
        (ch. 6), in the periodic steady state, found numerically: a geometric sweep brackets the
        first slack frequency, bisection refines it. ``inf`` if no frequency slackens a cable."""
        d, _ = as_batch(direction, self.dof, "direction")
        d = d[0]
        norm = np.linalg.norm(d)
        if norm == 0:
            raise InputError("direction must be non-zero")
        d = d / norm
        amplitude = finite_scalar(amplitude, "amplitude", minimum=0.0)
        c = self.home if center is None else as_batch(center, self.dof, "center")[0][0]
        f_min = finite_scalar(f_min, "f_min")
        if int(samples) < 8:
            raise InputError(f"samples must be >= 8 phases per period, got {samples}")
        samples = int(samples)
        theta = np.linspace(0.0, 2 * np.pi, samples + 1)[:-1]
        s, co = np.sin(theta), np.cos(theta)
        P = c + amplitude * s[:, None] * d
        self.footprint.check(P, self.name)

        def margin(omega: np.ndarray) -> np.ndarray:
            om = np.asarray(omega, dtype=float).reshape(-1)
            Pk = np.tile(P, (om.size, 1))
            V = (amplitude * om[:, None] * co[None, :]).reshape(-1, 1) * d
            A = (-amplitude * om[:, None] ** 2 * s[None, :]).reshape(-1, 1) * d
            t = self._dynamics(Pk, V, A, self._forces(None, Pk.shape[0]))[0]
            slack_tol = 1e-9 * (1.0 + np.abs(t).max())  # a cable exactly at f_min is not slack
            return (t.min(axis=1) - f_min + slack_tol).reshape(om.size, samples).min(axis=1)

        if margin(np.array([0.0]))[0] < 0:
            return 0.0
        w2 = self.natural_frequencies(c).omega2
        ref = float(np.sqrt(max(np.max(w2), 1e-12))) if np.isfinite(np.max(w2)) else 1.0
        grid = ref * np.logspace(-3, 3, 121)
        m = margin(grid)
        bad = np.nonzero(m < 0)[0]
        if bad.size == 0:
            return float("inf")
        hi = grid[bad[0]]
        lo = grid[bad[0] - 1] if bad[0] > 0 else 0.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if margin(np.array([mid]))[0] < 0:
                hi = mid
            else:
                lo = mid
            if hi - lo <= 1e-12 * hi:
                break
        return float(0.5 * (lo + hi))


def unique_rows(X: np.ndarray, tol: float) -> np.ndarray:
    """The rows of X that are further than ``tol`` from every earlier kept row (FK dedupe)."""
    out: list[np.ndarray] = []
    for x in X:
        if all(np.linalg.norm(x - u) > tol for u in out):
            out.append(x)
    return np.array(out).reshape(-1, X.shape[1])


def _batched_lstsq(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Least-squares steps J dx = r for a batch (square J: a solve; tall J: normal equations)."""
    JtJ = J.transpose(0, 2, 1) @ J
    Jtr = np.einsum("nai,na->ni", J, r)
    reg = 1e-12 * np.trace(JtJ, axis1=1, axis2=2)[:, None, None] * np.eye(J.shape[2])[None]
    try:
        return np.linalg.solve(JtJ + reg, Jtr[..., None])[..., 0]
    except np.linalg.LinAlgError as exc:
        raise SolverError(f"forward kinematics: singular Jacobian ({exc})") from exc
