"""The reference the kinematics node tracks: goals, velocity teleop, payload, and for each cycle
the set-points and model estimates that follow from it. No ROS here; the node is plumbing.

Each cycle gives the target (p, v, a), the actuator set-points (IK position, J v velocity and the
feed-forward force of ``mech.dynamics``), and the model's cable tensions and spring forces. With a
:class:`~cableloop_sim.compensation.StretchCompensation` (``compensation``), the position set-points
and spring estimates include every cable's elastic stretch at its planned tension, so that the
end-effector ends at the target rather than off it by the stretch.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from ._arrays import as_batch
from .braking import brake_to_rest
from .compensation import StretchCompensation
from .mechanism import Mechanism
from .path_timing import PathRejection, TimedPath, plan_path
from .trajectory import Limits, Move, Rejection, VelocityTeleop, _braking, clamp_goal, explain, plan_move, quintic


@dataclass(frozen=True)
class Setpoint:
    """One cycle's output, arrays in the mechanism's name orders."""

    time: float
    position: np.ndarray  # target p
    velocity: np.ndarray
    acceleration: np.ndarray
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray
    actuator_forces: np.ndarray  # feed-forward
    cable_lengths: np.ndarray
    tensions: np.ndarray
    spring_deformations: np.ndarray  # empty for spring-less mechanisms
    spring_forces: np.ndarray
    feasible: bool


@dataclass(frozen=True)
class GoalResult:
    """What became of a goal: ``accepted`` (maybe ``clamped`` to ``goal``) or rejected with a reason."""

    accepted: bool
    goal: np.ndarray
    message: str
    clamped: bool = False
    rejection: Rejection | None = None  # why the goal itself could not be followed (also when clamped)


class ReferenceGenerator:
    """Holds the present reference and turns goals, twists and the payload into set-points."""

    def __init__(self, mech: Mechanism, limits: Limits, out_of_workspace: str = "reject",
                 teleop_timeout: float = 0.1, start=None, compensation: StretchCompensation | None = None):
        if out_of_workspace not in ("reject", "clamp"):
            from .errors import InputError
            raise InputError(f"out_of_workspace must be 'reject' or 'clamp', got {out_of_workspace!r}")
        self.mech = mech
        self.limits = limits
        self.out_of_workspace = out_of_workspace
        self.payload = np.zeros(mech.dof)
        self._last_eval: tuple | None = None
        self._compensation = compensation
        #: the outer loop's offset of the commanded pose (m, (dof,)): position set-points are
        #: those of p + correction (tensions and feed-forward stay those of p), see
        #: :class:`cableloop_sim.estimation.OuterLoop`
        self.correction = np.zeros(mech.dof)
        p = mech.home.copy() if start is None else as_batch(start, mech.dof, "start")[0][0]
        self.p, self.v, self.a = p, np.zeros(mech.dof), np.zeros(mech.dof)
        self.t: float | None = None  # time of (p, v, a)
        self.move: Move | None = None
        self._segments: deque[Move] = deque()  # the rest of a path after ``move``
        self.teleop = VelocityTeleop(mech, limits, timeout=teleop_timeout, p=p.copy())
        self.mode = "hold"  # hold | move | teleop
        self.last_valid_goal = p.copy()

    @property
    def compensation(self) -> StretchCompensation | None:
        """The stretch compensation of the set-points (None: rigid inverse kinematics)."""
        return self._compensation

    @compensation.setter
    def compensation(self, value: StretchCompensation | None) -> None:
        self._compensation = value
        self._last_eval = None  # the next cycle evaluates the set-points anew

    # -- inputs --------------------------------------------------------------------
    def set_payload(self, f_ext) -> None:
        self.payload = as_batch(f_ext, self.mech.dof, "payload")[0][0]

    def set_goal(self, goal, t: float) -> GoalResult:
        """Plan a move to ``goal`` from the reference state *at t* (the reference is brought to t
        first), so the plan depends on the goal and its time only, not on whether a cycle already
        ran at that stamp (a goal answered at once after the regular cycle): a lock-step re-drive
        of a recorded run then reproduces its set-points. Keep the old move if rejected."""
        goal = as_batch(goal, self.mech.dof, "goal")[0][0]
        self._advance(t)
        plan = plan_move(self.mech, self.p, self.v, self.a, goal, self.limits, t0=t, f_ext=self.payload)
        if isinstance(plan, Rejection) and self.out_of_workspace == "clamp":
            target = clamp_goal(self.mech, self.p, goal, self.payload, self.limits.f_min)
            plan2 = plan_move(self.mech, self.p, self.v, self.a, target, self.limits, t0=t, f_ext=self.payload)
            if isinstance(plan2, Move):
                self._start(plan2)
                return GoalResult(True, target, f"goal {_fmt(goal)} clamped to {_fmt(target)}, the nearest feasible "
                                  f"point along the path ({plan.message})", True, plan)
        if isinstance(plan, Rejection):
            now = "holding" if self.mode == "hold" else "continuing the present motion"
            return GoalResult(False, goal, f"goal {_fmt(goal)} rejected: {plan.message}; {now} "
                              f"(last valid goal {_fmt(self.last_valid_goal)})", False, plan)
        self._start(plan)
        return GoalResult(True, goal, f"following goal {_fmt(goal)} (arrives in {plan.duration:.3g} s)")

    def _start(self, plan: Move, rest: tuple[Move, ...] = ()) -> None:
        self.move = plan
        self._segments = deque(rest)
        self.mode = "move"
        self.last_valid_goal = (rest[-1] if rest else plan).goal.copy()

    def set_path(self, waypoints, t: float, stamps=None) -> TimedPath | PathRejection:
        """Follow ``waypoints`` in order from the reference state at t
        (:func:`~cableloop_sim.path_timing.plan_path`; ``stamps``: arrival times, s); a rejected
        path leaves the present motion as it is."""
        self._advance(t)
        plan = plan_path(self.mech, self.p, self.v, self.a, waypoints, self.limits, t0=t, stamps=stamps,
                         f_ext=self.payload)
        if isinstance(plan, TimedPath):
            self._start(plan.segments[0], plan.segments[1:])
        return plan

    def stop(self, t: float) -> str:
        """Brake to rest from the reference state at t, within the acceleration limit and
        feasibly (the braking of :func:`plan_move`), and hold there; returns what happened."""
        self._advance(t)
        self.teleop.command, self.teleop.command_time = np.zeros(self.mech.dof), -np.inf
        speed = float(np.linalg.norm(self.v))
        if speed == 0.0 and not np.any(self.a):
            self.mode, self.move, self._segments = "hold", None, deque()
            return f"already at rest at {_fmt(self.p)}; holding"
        move = brake_to_rest(self.mech, self.p, self.v, self.a, self.limits, t, self.payload)
        if move is None:
            stop = _braking(self.mech, self.p, self.v, self.a, self.limits, self.payload)
            if stop is not None:
                move = Move(t, stop[0], quintic(self.p, self.v, self.a, stop[1], stop[0]), stop[1])
        if move is None:  # no admissible braking quintic: hold the present pose at once
            self.mode, self.move, self._segments = "hold", None, deque()
            self.v, self.a = np.zeros_like(self.v), np.zeros_like(self.a)
            return f"holding at {_fmt(self.p)} at once (no admissible braking from {speed:.3g} m/s)"
        self._start(move)
        return f"braking from {speed:.3g} m/s to rest at {_fmt(move.goal)} in {move.duration:.3g} s; holding there"

    def set_twist(self, velocity, t: float) -> None:
        """A teleop velocity command: the reference switches to teleop from its present state
        (the next update integrates the new command from there)."""
        if self.mode != "teleop":
            self.teleop.p, self.teleop.v = self.p.copy(), self.v.copy()
            self.mode = "teleop"
            self.move, self._segments = None, deque()
        self.teleop.set_command(velocity, t)

    # -- cycle ---------------------------------------------------------------------
    def update(self, t: float, dt: float | None = None) -> Setpoint:
        """Advance the reference to time t and evaluate the model there. ``dt`` is the step of
        the first update only (later ones step from the previous time); a repeated t does not
        advance the reference again."""
        self._advance(t, dt)
        return self.evaluate(t)

    def _advance(self, t: float, first_dt: float | None = None) -> None:
        """Bring (p, v, a) to time t; idempotent for a repeated t."""
        t = float(t)
        if self.t is None:
            dt = float(first_dt or 0.0)
        else:
            dt = t - self.t
            if dt <= 0.0:
                return
        self.t = t
        if self.mode == "move" and self.move is not None:
            while self._segments and self.move.finished(t):  # the next segment of a path
                self.move = self._segments.popleft()
            self.p, self.v, self.a = self.move.sample(t)
            if self.move.finished(t) and not self._segments:
                self.p, self.v, self.a = self.move.goal.copy(), np.zeros_like(self.v), np.zeros_like(self.a)
                self.mode = "hold"
        elif self.mode == "teleop" and dt > 0.0:
            self.p, self.v, self.a = self.teleop.step(t, dt, self.payload)
            if not self.teleop.active(t):
                self.mode = "hold"
                self.v, self.a = np.zeros_like(self.v), np.zeros_like(self.a)

    def evaluate(self, t: float) -> Setpoint:
        """The model at the present reference. The state is kept valid by construction (goals and
        teleop are checked), so the families' batch hooks are called directly: this runs every cycle.
        An unchanged state (holding, or the first cycle of a new move, whose quintic starts
        exactly at the present p, v, a) reuses the last evaluation."""
        key = (self.p.tobytes(), self.v.tobytes(), self.a.tobytes(), self.payload.tobytes(), self.limits.f_min,
               self.correction.tobytes())
        if self._last_eval is not None and self._last_eval[0] == key:
            return replace(self._last_eval[1], time=t)
        sp = self._evaluate(t)
        self._last_eval = (key, sp)
        return sp

    def _evaluate(self, t: float) -> Setpoint:
        m = self.mech
        P, V, A = self.p[None], self.v[None], self.a[None]
        q, delta, lengths = m._ik(P)
        out = m._dynamics(P, V, A, m._forces(self.payload, 1), self.limits.f_min)
        tensions, f_m, f_s = out[0][0], out[1][0], out[2]
        if not (np.all(np.isfinite(tensions)) and np.all(np.isfinite(q))):
            from .errors import SolverError
            raise SolverError(f"the model is not finite at the reference {_fmt(self.p)}")
        if m.frictional:  # at rest, every way the pulleys may have last slipped
            feasible = bool(m._motion_feasible(P, V, A, m._forces(self.payload, 1), self.limits.f_min)[0])
        else:
            feasible = bool(m._feasible(P, out, self.limits.f_min)[0])  # the feasibility rule
        Pc = P
        if np.any(self.correction):  # the outer loop moves the commanded geometry, not the plan
            Pc = P + self.correction
            if m.footprint.contains(Pc)[0]:
                q, delta, _ = m._ik(Pc)
            else:
                Pc = P
        if self._compensation is not None:  # the cables' stretch at their planned tensions
            q, comp_delta = self._compensation.routed(Pc, lengths if Pc is P else m._ik(Pc)[2], out[0])
            delta = delta if comp_delta is None else comp_delta
        qdot = m._jacobian(P)[0] @ self.v
        empty = np.zeros(0)
        return Setpoint(t, self.p.copy(), self.v.copy(), self.a.copy(), q[0], qdot, f_m, lengths[0], tensions,
                        empty if delta is None else delta[0], empty if f_s is None else f_s[0], feasible)

    def explain(self, p) -> Rejection:
        return explain(self.mech, np.asarray(p, float), self.payload, self.limits.f_min)


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in p) + ")"
