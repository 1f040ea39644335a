"""Smooth, time-parametrised reference motion for the kinematics node, checked with the model.

* :func:`plan_move`: a quintic from the present state (p, v, a) to a goal at rest, with the shortest
  duration (on a geometric grid refined by bisection) that keeps the speed and acceleration within
  their limits, the goal feasible statically for the expected payload, and every sample of the path
  feasible for ``mech.dynamics`` (ch. 6), both by the one feasibility rule
  (:mod:`cableloop_sim.feasibility`: tensions in [f_min, max_tension], actuator forces, stroke,
  travel).
* :class:`VelocityTeleop`: integrates a commanded velocity with an acceleration limit, brakes in
  time before the workspace boundary, and stops when commands stop arriving.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._arrays import as_batch, finite_scalar
from .errors import CableloopError
from .feasibility import Verdict, Violation
from .mechanism import Mechanism


@dataclass(frozen=True)
class Move:
    """p(t) = sum_k c_k (t - t0)^k for t in [t0, t0 + duration], then ``then`` (the next segment)
    if there is one, else at rest at the goal."""

    t0: float
    duration: float
    coeffs: np.ndarray  # (6, dof)
    goal: np.ndarray
    then: "Move | None" = None

    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, v, a) at time(s) t; shape (dof,) for a scalar t, else (len(t), dof)."""
        if np.ndim(t) == 0:
            return self._sample_one(float(t))
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        tau = np.clip(ts - self.t0, 0.0, self.duration)[:, None]
        c = self.coeffs
        p = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))))
        v = c[1] + tau * (2 * c[2] + tau * (3 * c[3] + tau * (4 * c[4] + tau * 5 * c[5])))
        a = 2 * c[2] + tau * (6 * c[3] + tau * (12 * c[4] + tau * 20 * c[5]))
        done = (ts - self.t0 >= self.duration)[:, None]
        v, a = np.where(done, 0.0, v), np.where(done, 0.0, a)
        if self.then is not None and np.any(done):
            p2, v2, a2 = self.then.sample(ts)
            p, v, a = np.where(done, p2, p), np.where(done, v2, v), np.where(done, a2, a)
        return p, v, a

    def _sample_one(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`sample` at one time, by Horner (it runs every cycle of the kinematics node)."""
        if t - self.t0 >= self.duration and self.then is not None:
            return self.then._sample_one(t)
        tau = min(max(t - self.t0, 0.0), self.duration)
        c0, c1, c2, c3, c4, c5 = self.coeffs
        p = c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5))))
        if t - self.t0 >= self.duration:
            zero = np.zeros_like(p)
            return p, zero, zero.copy()
        v = c1 + tau * (2 * c2 + tau * (3 * c3 + tau * (4 * c4 + tau * 5 * c5)))
        a = 2 * c2 + tau * (6 * c3 + tau * (12 * c4 + tau * 20 * c5))
        return p, v, a

    @property
    def end(self) -> float:
        """When the whole move (all its segments) ends."""
        return self.then.end if self.then is not None else self.t0 + self.duration

    def finished(self, t: float) -> bool:
        return t >= self.end


def quintic(p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, goal: np.ndarray, T: float) -> np.ndarray:
    """Coefficients of the quintic from (p0, v0, a0) to (goal, 0, 0) in time T, (6, dof)."""
    h = goal - p0
    c3 = (20 * h - 12 * v0 * T - 3 * a0 * T**2) / (2 * T**3)
    c4 = (-30 * h + 16 * v0 * T + 3 * a0 * T**2) / (2 * T**4)
    c5 = (12 * h - 6 * v0 * T - a0 * T**2) / (2 * T**5)
    return np.stack([p0, v0, a0 / 2, c3, c4, c5])


@dataclass(frozen=True)
class Rejection:
    """Why a goal cannot be followed: a message, the first bad pose, the cables that go slack and
    every limit of the feasibility rule broken there (``violations``; ``limit`` names the first)."""

    message: str
    where: np.ndarray | None = None
    slack_cables: tuple[str, ...] = ()
    violations: tuple[Violation, ...] = ()

    @property
    def limit(self) -> str:
        """The first limit broken ('footprint' outside it, '' if none)."""
        if self.violations:
            return self.violations[0].kind
        return "footprint" if self.where is not None else ""


def explain(mech: Mechanism, p: np.ndarray, f_ext: np.ndarray | None, f_min: float) -> Rejection:
    """Which limits a pose breaks statically, in words (the footprint, or the feasibility rule)."""
    if not mech.footprint.contains(p[None])[0]:
        lo, hi = mech.footprint.lower, mech.footprint.upper
        return Rejection(f"{_fmt(p)} is outside the footprint of {mech.name} (bounds {_fmt(lo)} to {_fmt(hi)})", p)
    try:
        verdict = mech.feasibility(p, None if f_ext is None else np.stack([f_ext, f_ext]), f_min)
    except CableloopError as exc:  # e.g. out of reach of a loop (ch. 2)
        return Rejection(f"at {_fmt(p)}: {exc}", p)
    return _rejection(mech, p, verdict, "")


def _rejection(mech: Mechanism, p: np.ndarray, verdict: Verdict, when: str, i: int = 0) -> Rejection:
    found = tuple(verdict.violations(i))
    if not found:
        return Rejection(f"{_fmt(p)} is in the workspace", None)
    slack = tuple(v.name for v in found if v.kind == "min_tension")
    return Rejection(f"at {_fmt(p)}{when} {'; '.join(v.message() for v in found)}", p, slack, found)


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in np.asarray(p, dtype=float)) + ")"


@dataclass
class Limits:
    """Motion limits of the reference: speed (m/s), acceleration (m/s^2), and the tension floor."""

    max_velocity: float = 0.2
    max_acceleration: float = 1.0
    f_min: float = 0.0
    samples: int = 32  # poses checked along each candidate path

    def __post_init__(self) -> None:
        self.max_velocity = finite_scalar(self.max_velocity, "max_velocity", minimum=1e-9)
        self.max_acceleration = finite_scalar(self.max_acceleration, "max_acceleration", minimum=1e-9)
        self.f_min = finite_scalar(self.f_min, "f_min", minimum=0.0)


def _path_verdict(mech: Mechanism, P: np.ndarray, V: np.ndarray, A: np.ndarray, f_ext: np.ndarray | None,
                  limits: Limits) -> Verdict:
    """The feasibility rule on the dynamics (ch. 6) of every sample (inside the footprint) of the
    motion with the payload (the goal itself is checked statically by the caller). Calls the
    family's batch hook directly: the samples are already validated, and this runs on every goal."""
    return mech._motion_verdict(P, V, A, mech._forces(f_ext, P.shape[0]), limits.f_min)  # friction included


def _path_ok(mech: Mechanism, P: np.ndarray, V: np.ndarray, A: np.ndarray, f_ext: np.ndarray | None,
             limits: Limits) -> np.ndarray:
    """Per sample: feasible along the motion (as :func:`_path_verdict`, without its details)."""
    return mech._motion_feasible(P, V, A, mech._forces(f_ext, P.shape[0]), limits.f_min)


def plan_move(mech: Mechanism, p0, v0, a0, goal, limits: Limits, t0: float = 0.0,
              f_ext=None) -> Move | Rejection:
    """The fastest admissible quintic to ``goal`` (see module doc), or why there is none. When no
    single quintic from the present (moving) state is admissible, the reference first brakes to
    rest along its present velocity, then moves from rest."""
    p0, v0, a0, goal = (as_batch(x, mech.dof, name)[0][0] for x, name in
                        ((p0, "p0"), (v0, "v0"), (a0, "a0"), (goal, "goal")))
    f = None if f_ext is None else as_batch(f_ext, mech.dof, "f_ext")[0][0]
    here = mech.in_workspace(goal, None if f is None else np.stack([f, f]), limits.f_min)
    if not here:
        return explain(mech, goal, f, limits.f_min)
    moving = float(np.linalg.norm(v0)) > 1e-12 or float(np.linalg.norm(a0)) > 1e-12
    if float(np.linalg.norm(goal - p0)) < 1e-12 and not moving:
        return Move(t0, 0.0, quintic(p0, v0, a0, goal, 1.0) * np.array([1, 0, 0, 0, 0, 0])[:, None], goal)
    T = _fastest(mech, p0, v0, a0, goal, limits, f)
    if T is not None:
        return Move(t0, T, quintic(p0, v0, a0, goal, T), goal)
    if moving:
        stop = _braking(mech, p0, v0, a0, limits, f)
        if stop is not None:
            T_stop, p_stop = stop
            rest = np.zeros_like(v0)
            T2 = _fastest(mech, p_stop, rest, rest, goal, limits, f)
            if T2 is not None:
                then = Move(t0 + T_stop, T2, quintic(p_stop, rest, rest, goal, T2), goal)
                return Move(t0, T_stop, quintic(p0, v0, a0, p_stop, T_stop), goal, then)
            p0, v0, a0 = p_stop, rest, rest  # explain from where the reference would stop
    return _why_not(mech, p0, v0, a0, goal, limits, f)


MARGIN = 0.995  # the limits are checked on samples: 0.5 % is kept for the peaks between them


def _lower_bound(p0, v0, a0, goal, limits: Limits) -> float:
    """Shortest conceivable duration, from the rest-to-rest quintic's peaks (15/8 d/T, 5.77 d/T^2)
    against the limits less the sampling margin, so that from rest it is the answer itself."""
    dist = float(np.linalg.norm(goal - p0))
    return max(1.875 * dist / (MARGIN * limits.max_velocity),
               np.sqrt(5.7735 * dist / (MARGIN * limits.max_acceleration)),
               float(np.linalg.norm(v0)) / limits.max_acceleration, 1e-3)


GRID = np.concatenate([[1.0], (2.0 ** np.arange(6))[:, None] * np.geomspace(1.0, 2.0, 13)[None, :-1]], axis=None)
"""Candidate durations in units of the lower bound: the bound, then 12 per octave up to 64x."""


def _fastest(mech, p0, v0, a0, goal, limits: Limits, f) -> float | None:
    """The shortest admissible duration of the grid :data:`GRID` times the lower bound. All
    candidates are checked against the limits at once (cheap); the model then only on the
    shortest within them, and on the next ones in chunks only if it fails (from rest the bound
    itself usually is the answer)."""
    T_lo = _lower_bound(p0, v0, a0, goal, limits)
    grid = T_lo * GRID
    i = _first_admissible(mech, p0, v0, a0, goal, grid, np.linspace(0.0, 1.0, limits.samples), f, limits)
    return None if i is None else float(grid[i])


def _braking(mech, p0, v0, a0, limits: Limits, f) -> tuple[float, np.ndarray] | None:
    """The shortest admissible stop: a quintic to rest at p0 + v0 T/2 (the distance of a constant
    deceleration over T), T from |v0|/a_max up."""
    speed = float(np.linalg.norm(v0))
    T_lo = max(1.5 * speed / limits.max_acceleration, np.sqrt(float(np.linalg.norm(a0)) / limits.max_acceleration), 1e-3)
    tau = np.linspace(0.0, 1.0, limits.samples)
    for T in T_lo * np.geomspace(1.0, 16.0, 25):
        p_stop = p0 + v0 * T / 2
        if not mech.footprint.contains(p_stop[None])[0]:
            continue
        if _first_admissible(mech, p0, v0, a0, p_stop, np.array([T]), tau, f, limits) is not None:
            return float(T), p_stop
    return None


def _why_not(mech, p0, v0, a0, goal, limits: Limits, f) -> Rejection:
    """The first sample that fails on the slowest candidate path (a real pose, not an overshoot),
    with the limits it breaks there while moving."""
    T = 8 * _lower_bound(p0, v0, a0, goal, limits)
    tau = np.linspace(0.0, 1.0, limits.samples)
    bad = _first_bad(mech, p0, v0, a0, goal, T, tau, f, limits)
    if bad is None:
        return Rejection(f"no path to {_fmt(goal)} within the speed and acceleration limits")
    p, why = bad
    return Rejection(f"no admissible path to {_fmt(goal)}: {why.message}", p, why.slack_cables, why.violations)


def _first_admissible(mech, p0, v0, a0, goal, Ts: np.ndarray, tau, f, limits, chunk: int = 12) -> int | None:
    """Index of the first of the ascending durations Ts whose path is admissible (limits,
    footprint, workspace, taut cables), or None."""
    P, V, A = _samples_batch(p0, v0, a0, goal, np.asarray(Ts, float), tau)  # (k, s, dof)
    return first_admissible_samples(mech, P, V, A, v0, a0, f, limits, chunk)


def first_admissible_samples(mech, P: np.ndarray, V: np.ndarray, A: np.ndarray, v0, a0, f, limits: Limits,
                             chunk: int = 12) -> int | None:
    """Index of the first of k candidate paths, sampled as (k, s, dof) arrays P, V, A and
    starting at velocity v0 and acceleration a0, that is admissible, or None. The kinematic
    limits are checked for all at once; the model, which costs far more, on the first candidate
    within them, then in chunks (moves here, path segments in :mod:`.path_timing`)."""
    _, s, d = P.shape
    # the limits are strict (checked on samples, so with a margin for the peaks between them);
    # only a state already beyond them (limits changed) is tolerated as it is
    v_cap = max(limits.max_velocity * MARGIN, float(np.linalg.norm(v0)) * (1 + 1e-9))
    a_cap = max(limits.max_acceleration * MARGIN, float(np.linalg.norm(a0)) * (1 + 1e-9))
    # (1 + 1e-9): a sample exactly at a peak, e.g. tau = 1/2 from rest, meets it up to rounding
    ok = np.einsum("ksd,ksd->ks", V, V).max(axis=1) <= (v_cap * (1 + 1e-9))**2
    ok &= np.einsum("ksd,ksd->ks", A, A).max(axis=1) <= (a_cap * (1 + 1e-9))**2
    cand = np.flatnonzero(ok)
    for lo, hi in [(0, 1)] + [(j, j + chunk) for j in range(1, len(cand), chunk)]:
        sel = cand[lo:hi]
        if sel.size == 0:
            break
        good = _model_ok(mech, P[sel].reshape(-1, d), V[sel].reshape(-1, d), A[sel].reshape(-1, d), f, limits)
        good = good.reshape(len(sel), s).all(axis=1)
        if good.any():
            return int(sel[int(np.argmax(good))])
    return None


def _model_ok(mech, P, V, A, f, limits) -> np.ndarray:
    """Per sample: inside the footprint and admissible for the model."""
    inside = mech.footprint.contains(P)
    good = np.zeros(P.shape[0], dtype=bool)
    if inside.any():
        good[inside] = _path_ok(mech, P[inside], V[inside], A[inside], f, limits)
    return good


_TAU_CACHE: dict = {}


def _basis(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """tau^j, j tau^(j-1), j (j-1) tau^(j-2) for j = 0..5, each (s, 6); cached per tau grid."""
    key = tau.tobytes()
    hit = _TAU_CACHE.get(key)
    if hit is None:
        j = np.arange(6)
        pw = tau[:, None] ** j
        d1 = np.zeros_like(pw)
        d1[:, 1:] = j[1:] * pw[:, :5]
        d2 = np.zeros_like(pw)
        d2[:, 2:] = j[2:] * (j[2:] - 1) * pw[:, :4]
        hit = _TAU_CACHE[key] = (pw, d1, d2)
    return hit


def _samples_batch(p0, v0, a0, goal, Ts: np.ndarray, tau: np.ndarray):
    """(p, v, a) of the quintics of durations Ts at fractions tau of each, (k, s, dof) each.
    With t = T tau: p = sum_j (c_j T^j) tau^j, v = sum_j (c_j T^(j-1)) j tau^(j-1), and so on."""
    T = Ts[:, None]
    h = goal - p0
    c = np.empty((len(Ts), 6, len(p0)))
    c[:, 0], c[:, 1], c[:, 2] = p0, v0 * T, a0 / 2 * T**2  # c_j T^j
    c[:, 3] = (20 * h - 12 * v0 * T - 3 * a0 * T**2) / 2
    c[:, 4] = (-30 * h + 16 * v0 * T + 3 * a0 * T**2) / 2
    c[:, 5] = (12 * h - 6 * v0 * T - a0 * T**2) / 2
    pw, d1, d2 = _basis(tau)
    Tk = Ts[:, None, None]
    return pw @ c, (d1 @ c) / Tk, (d2 @ c) / Tk**2


def _samples(p0, v0, a0, goal, T, tau):
    move = Move(0.0, T, quintic(p0, v0, a0, goal, T), goal)
    return move.sample(tau * T)


def _first_bad(mech, p0, v0, a0, goal, T, tau, f, limits) -> tuple[np.ndarray, Rejection] | None:
    """The first sample of the path that is not feasible, and why (None if all are)."""
    P, V, A = _samples(p0, v0, a0, goal, T, tau)
    inside = mech.footprint.contains(P)
    if not np.all(inside):
        p = P[int(np.argmin(inside))]
        return p, explain(mech, p, f, limits.f_min)
    verdict = _path_verdict(mech, P, V, A, f, limits)
    if np.all(verdict.feasible):
        return None
    i = int(np.argmin(verdict.feasible))
    moving = float(np.linalg.norm(V[i])) > 0 or float(np.linalg.norm(A[i])) > 0
    return P[i], _rejection(mech, P[i], verdict, " (while moving)" if moving else "", i)


def clamp_goal(mech: Mechanism, start, goal, f_ext=None, f_min: float | None = None) -> np.ndarray:
    """The last pose of the segment start -> goal still in the static workspace, i.e. feasible by
    the rule for the payload (the nearest feasible point along the path, for 'clamp' mode)."""
    from .analysis.workspace import boundary_along
    start, goal = (as_batch(x, mech.dof, n)[0][0] for x, n in ((start, "start"), (goal, "goal")))
    d = goal - start
    length = float(np.linalg.norm(d))
    if length == 0:
        return start
    f = None if f_ext is None else np.stack([f_ext, f_ext])
    reach = boundary_along(mech, d, origin=start, f_ext_box=f, f_min=f_min)
    return start + d / length * min(length, reach * (1 - 1e-6))


@dataclass
class VelocityTeleop:
    """Integrates a commanded end-effector velocity (``/cableloop/goal_twist``).

    The reference velocity follows the command within the acceleration limit; commands older than
    ``timeout`` count as zero; the reference brakes so as to stop inside the workspace.
    """

    mech: Mechanism
    limits: Limits
    timeout: float = 0.1
    p: np.ndarray = field(default=None)  # type: ignore[assignment]
    v: np.ndarray = field(default=None)  # type: ignore[assignment]
    command: np.ndarray = field(default=None)  # type: ignore[assignment]
    command_time: float = -np.inf
    stopped_at_boundary: bool = False  # the workspace (static or dynamic) held the command back

    def __post_init__(self) -> None:
        dof = self.mech.dof
        self.p = self.mech.home.copy() if self.p is None else np.asarray(self.p, dtype=float)
        self.v = np.zeros(dof) if self.v is None else np.asarray(self.v, dtype=float)
        self.command = np.zeros(dof)

    def set_command(self, velocity, t: float) -> None:
        v, _ = as_batch(velocity, self.mech.dof, "velocity")
        self.command = v[0]
        self.command_time = float(t)

    def active(self, t: float) -> bool:
        """Whether a command is fresh or the reference is still moving."""
        return (t - self.command_time <= self.timeout) or bool(np.linalg.norm(self.v) > 0)

    def step(self, t: float, dt: float, f_ext=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance by dt; returns the new (p, v, a)."""
        lim = self.limits
        box = None if f_ext is None else np.stack([np.asarray(f_ext, float)] * 2)
        want = self.command if t - self.command_time <= self.timeout else np.zeros_like(self.v)
        want = _clip_norm(want, lim.max_velocity)
        self.stopped_at_boundary = False
        for braking in (False, True):
            if braking:
                want = np.zeros_like(want)
            dv = _clip_norm(want - self.v, lim.max_acceleration * dt)
            v_next = self.v + dv
            p_next = self.p + (self.v + 0.5 * dv) * dt
            speed = float(np.linalg.norm(v_next))
            # where the reference would stop if it braked from here at the acceleration limit
            ahead = p_next + (v_next / speed * (speed**2 / (2 * lim.max_acceleration) + speed * dt)
                              if speed > 0 else 0.0)
            if self.mech.in_workspace(np.stack([p_next, ahead]), box, lim.f_min).all():
                break
            self.stopped_at_boundary = True
        else:  # even braking leaves the workspace: hold the last pose
            self.v = np.zeros_like(self.v)
            return self.p.copy(), self.v.copy(), np.zeros_like(self.v)
        a = dv / dt
        if not bool(self.mech.dynamics(p_next, v_next, a, f_ext, f_min=lim.f_min).feasible):
            # an acceleration that would slacken a cable: coast at the present velocity instead
            a, v_next, p_next = np.zeros_like(a), self.v.copy(), self.p + self.v * dt
            self.stopped_at_boundary = bool(np.linalg.norm(want) > 0)
        self.p, self.v = p_next, v_next
        if np.linalg.norm(self.v) < 1e-12:
            self.v = np.zeros_like(self.v)
        return self.p.copy(), self.v.copy(), a


def _clip_norm(x: np.ndarray, limit: float) -> np.ndarray:
    n = float(np.linalg.norm(x))
    return x if n <= limit or n == 0 else x * (limit / n)


__all__ = ["Move", "Limits", "Rejection", "plan_move", "clamp_goal", "explain", "quintic", "VelocityTeleop"]
