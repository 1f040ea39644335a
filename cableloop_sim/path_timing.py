"""Time-parametrisation of a path of waypoints (the suite's ``/cableloop/path``), no ROS here.

The reference passes through the waypoints in order along quintic segments (the
:class:`~cableloop_sim.trajectory.Move` of single goals), continuous in position, velocity and
acceleration, and comes to rest at the last one:

* segment i goes from (p_{i-1}, v_{i-1}, 0) to (p_i, v_i, 0) (the first from the present state
  of the reference, the last to rest); the via velocities v_i point along the bisector of the
  incoming and outgoing directions, at most VIA_SPEED x max_velocity and sqrt(a_max R), R the
  radius of the turn over the shorter neighbouring segment (its centripetal acceleration half
  the limit); zero for a turn of 90 degrees or more (such a corner is taken at rest);
* without stamps each segment takes the shortest admissible duration (a geometric grid, as
  :func:`~cableloop_sim.trajectory.plan_move`); with stamps (absolute arrival times, the node's
  clock) the durations are the differences of the stamps, and the via velocities those of a
  Catmull-Rom spline through the timed waypoints;
* admissible means the speed and acceleration limits on every sample (with the sampling margin
  of :data:`~cableloop_sim.trajectory.MARGIN`), and every sample inside the footprint and
  feasible by the one feasibility rule for the dynamics (ch. 6) with the payload; every waypoint
  is checked statically first, by the same rule;
* where a segment is not admissible its via velocities are halved (down to zero, i.e. rest at
  the waypoint) before the path is given up; a path that cannot be followed even at rest at each
  waypoint is rejected whole, naming the first waypoint that cannot be reached and why.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._arrays import as_batch
from .mechanism import Mechanism
from .trajectory import (MARGIN, Limits, Move, Rejection, _basis, _fmt, _path_verdict, _rejection, _why_not, explain,
                         first_admissible_samples)

#: Candidate durations of a free segment, in units of its lower bound: 12 per octave up to 256x.
GRID = np.geomspace(1.0, 256.0, 97)
#: Via speeds at most this fraction of ``max_velocity`` (room for the curve between waypoints).
VIA_SPEED = 0.9
#: Back-off of the via speeds of a segment that is not admissible: halved, then zero below this.
MIN_SCALE = 1.0 / 8.0


@dataclass(frozen=True)
class TimedPath:
    """An admissible time-parametrisation: ``segments[i]`` ends at ``waypoints[i]`` at ``arrivals[i]``
    (absolute times, s)."""

    segments: tuple[Move, ...]
    waypoints: np.ndarray  # (n, dof)
    arrivals: np.ndarray  # (n,)

    @property
    def end(self) -> float:
        return float(self.arrivals[-1])

    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, v, a) at time(s) t, (len(t), dof) each (at rest at the last waypoint after it)."""
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.searchsorted(self.arrivals, ts, side="right"), 0, len(self.segments) - 1)
        out = [np.empty((len(ts), self.waypoints.shape[1])) for _ in range(3)]
        for i in np.unique(k):
            sel = k == i
            for o, x in zip(out, self.segments[i].sample(ts[sel])):
                o[sel] = x
        return out[0], out[1], out[2]


@dataclass(frozen=True)
class PathRejection:
    """Why a path cannot be followed: a one-line ``message`` naming the first waypoint that
    cannot be reached (``index``, 0-based as ``poses[index]``) and the feasibility details."""

    message: str
    index: int
    rejection: Rejection | None = None

    @property
    def limit(self) -> str:
        return "" if self.rejection is None else self.rejection.limit


def quintic_between(p0, v0, a0, p1, v1, a1, T: float) -> np.ndarray:
    """Coefficients (6, dof) of the quintic from (p0, v0, a0) at 0 to (p1, v1, a1) at T."""
    C = _scaled_coeffs(*(np.asarray(x, float) for x in (p0, v0, a0, p1, v1, a1)), np.array([float(T)]))[0]
    return C / (float(T) ** np.arange(6))[:, None]


def _scaled_coeffs(p0, v0, a0, p1, v1, a1, Ts: np.ndarray) -> np.ndarray:
    """c_j T^j of the quintics of durations Ts, (k, 6, dof): in tau = t/T the polynomial is
    sum_j (c_j T^j) tau^j, from the six boundary conditions."""
    T = Ts[:, None]
    h = p1 - p0
    C = np.empty((len(Ts), 6, len(p0)))
    C[:, 0], C[:, 1], C[:, 2] = p0, v0 * T, a0 / 2 * T**2
    C[:, 3] = (20 * h - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / 2
    C[:, 4] = (-30 * h + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / 2
    C[:, 5] = (12 * h - 6 * (v1 + v0) * T + (a1 - a0) * T**2) / 2
    return C


def _samples(start, end, Ts: np.ndarray, tau: np.ndarray):
    """(p, v, a), (k, s, dof) each, of the segments start -> end of durations Ts at fractions tau."""
    C = _scaled_coeffs(*start, *end, Ts)
    pw, d1, d2 = _basis(tau)
    Tk = Ts[:, None, None]
    return pw @ C, (d1 @ C) / Tk, (d2 @ C) / Tk**2


def _caps(start, limits: Limits) -> tuple[float, float]:
    """Speed and acceleration allowed on the samples: the limits less the sampling margin; a
    start state already beyond them (limits lowered meanwhile) is tolerated as it is."""
    v_cap = max(limits.max_velocity * MARGIN, float(np.linalg.norm(start[1])) * (1 + 1e-9))
    a_cap = max(limits.max_acceleration * MARGIN, float(np.linalg.norm(start[2])) * (1 + 1e-9))
    return v_cap * (1 + 1e-9), a_cap * (1 + 1e-9)


def _first_admissible(mech, start, end, Ts: np.ndarray, tau, f, limits: Limits, chunk: int = 12) -> int | None:
    """Index of the first duration of Ts whose segment is admissible, or None (the planner's
    search, :func:`.trajectory.first_admissible_samples`)."""
    P, V, A = _samples(start, end, Ts, tau)
    return first_admissible_samples(mech, P, V, A, start[1], start[2], f, limits, chunk)


def _lower_bound(start, end, limits: Limits) -> float:
    """No segment is shorter: its mean speed is at most max_velocity, and a distance d from and
    to rest takes at least 2 sqrt(d / a_max) (bang-bang)."""
    d = float(np.linalg.norm(end[0] - start[0]))
    dv = float(np.linalg.norm(end[1] - start[1]))
    at_rest = not (np.any(start[1]) or np.any(end[1]))
    return max(d / limits.max_velocity, 2 * np.sqrt(d / limits.max_acceleration) if at_rest else 0.0,
               dv / limits.max_acceleration, 1e-3)


def _durations(start, end, limits: Limits) -> np.ndarray:
    """Candidate durations of a free segment, ascending: the grid from the lower bound and, with
    a via velocity at either end, durations near the natural one (the distance at the mean of
    the end speeds): away from it a segment between fixed velocities has to brake and speed up
    again, with accelerations that grow as the mismatch does."""
    T_lo = _lower_bound(start, end, limits)
    Ts = T_lo * GRID
    mean_speed = (float(np.linalg.norm(start[1])) + float(np.linalg.norm(end[1]))) / 2
    if mean_speed > 0:
        natural = float(np.linalg.norm(end[0] - start[0])) / mean_speed
        near = natural * np.geomspace(0.8, 1.25, 9)
        Ts = np.unique(np.concatenate([Ts, near[near >= T_lo]]))
    return Ts


def _why(mech, start, end, T: float, tau, f, limits: Limits) -> Rejection:
    """What breaks on the segment start -> end of duration T: a kinematic limit (with the
    largest value reached), else the first sample out of the footprint or infeasible by the rule."""
    P, V, A = (x[0] for x in _samples(start, end, np.array([T]), tau))
    v_cap, a_cap = _caps(start, limits)
    speed, acc = np.linalg.norm(V, axis=1), np.linalg.norm(A, axis=1)
    if speed.max() > v_cap:
        return Rejection(f"the speed would reach {speed.max():.3g} m/s (max_velocity {limits.max_velocity:g} m/s)")
    if acc.max() > a_cap:
        return Rejection(f"the acceleration would reach {acc.max():.3g} m/s^2 "
                         f"(max_acceleration {limits.max_acceleration:g} m/s^2)")
    inside = mech.footprint.contains(P)
    if not inside.all():
        return explain(mech, P[int(np.argmin(inside))], f, limits.f_min)
    verdict = _path_verdict(mech, P, V, A, f, limits)
    i = int(np.argmin(verdict.feasible))
    return _rejection(mech, P[i], verdict, " (while moving)", i)


def _via_velocities(points: np.ndarray, p0: np.ndarray, limits: Limits) -> np.ndarray:
    """Velocities through the waypoints without stamps (see the module doc); zero at the last."""
    prev = np.vstack([p0[None], points[:-1]])
    d_in = points - prev
    n = len(points)
    v = np.zeros_like(points)
    for i in range(n - 1):
        a, b = d_in[i], d_in[i + 1]
        la, lb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
        if la < 1e-12 or lb < 1e-12:
            continue
        ua, ub = a / la, b / lb
        cos = float(ua @ ub)
        if cos <= 0.0:
            continue
        u = (ua + ub) / np.linalg.norm(ua + ub)
        # the turn as an arc of radius R = L / (2 sin(theta/2)) over the shorter segment L:
        # its centripetal acceleration v^2 / R within max_acceleration
        sin_half = np.sqrt(max(0.0, (1.0 - cos) / 2.0))
        radius = min(la, lb) / (2.0 * sin_half) if sin_half > 1e-12 else np.inf
        v[i] = min(VIA_SPEED * limits.max_velocity, np.sqrt(limits.max_acceleration * radius / 2)) * u
    return v


def _timed_via_velocities(points: np.ndarray, p0: np.ndarray, times: np.ndarray, t0: float,
                          limits: Limits) -> np.ndarray:
    """Catmull-Rom velocities through timed waypoints, (p_{i+1} - p_{i-1}) / (t_{i+1} - t_{i-1}),
    capped at VIA_SPEED max_velocity; zero at the last."""
    P = np.vstack([p0[None], points])
    t = np.concatenate([[t0], times])
    v = np.zeros_like(points)
    for i in range(len(points) - 1):
        vi = (P[i + 2] - P[i]) / (t[i + 2] - t[i])
        speed = float(np.linalg.norm(vi))
        cap = VIA_SPEED * limits.max_velocity
        v[i] = vi if speed <= cap else vi * (cap / speed)
    return v


def plan_path(mech: Mechanism, p0, v0, a0, waypoints, limits: Limits, t0: float = 0.0,
              stamps=None, f_ext=None) -> TimedPath | PathRejection:
    """The time-parametrised path from the present reference state (p0, v0, a0) at ``t0``
    through ``waypoints`` (n, dof) in order, at rest at the last (see the module doc).
    ``stamps``: arrival times (s, absolute, the clock of t0) of every waypoint, or None (as fast
    as the limits allow); a waypoint may not be stamped at or before the one before it (or t0)."""
    dof = mech.dof
    p0, v0, a0 = (as_batch(x, dof, name)[0][0] for x, name in ((p0, "p0"), (v0, "v0"), (a0, "a0")))
    W = np.asarray(waypoints, dtype=float)
    if W.ndim != 2 or W.shape[1] != dof or len(W) == 0:
        from .errors import InputError
        raise InputError(f"waypoints: expected an (n, {dof}) array with n >= 1, got shape {W.shape}")
    f = None if f_ext is None else as_batch(f_ext, dof, "f_ext")[0][0]
    n = len(W)
    box = None if f is None else np.stack([f, f])
    static = mech.in_workspace(W, box, limits.f_min)  # the feasibility rule, statically
    if not static.all():
        k = int(np.argmin(static))
        why = explain(mech, W[k], f, limits.f_min)
        return PathRejection(f"poses[{k}] {_fmt(W[k])} of {n} cannot be reached: {why.message}", k, why)
    times = None
    if stamps is not None:
        times = np.asarray(stamps, dtype=float)
        prev = np.concatenate([[t0], times[:-1]])
        bad = np.flatnonzero(times <= prev)
        if bad.size:
            k = int(bad[0])
            before = f"poses[{k - 1}]'s {prev[k]:.6g} s" if k else f"the present time {t0:.6g} s"
            return PathRejection(f"poses[{k}] {_fmt(W[k])} of {n} is stamped {times[k]:.6g} s, not after "
                                 f"{before} (stamps are arrival times on the node's clock)", k)
        via = _timed_via_velocities(W, p0, times, t0, limits)
    else:
        via = _via_velocities(W, p0, limits)
    tau = np.linspace(0.0, 1.0, limits.samples)
    zero = np.zeros(dof)
    scale = np.ones(n)
    durations = np.zeros(n)
    i = 0
    while i < n:
        start = (p0, v0, a0) if i == 0 else (W[i - 1], via[i - 1] * scale[i - 1], zero)
        end = (W[i], via[i] * scale[i], zero)
        if times is None:
            Ts = _durations(start, end, limits)
        else:
            Ts = np.array([times[i] - (t0 if i == 0 else times[i - 1])])
        j = _first_admissible(mech, start, end, Ts, tau, f, limits)
        if j is not None:
            durations[i] = Ts[j]
            i += 1
            continue
        if scale[i] > 0 and np.any(via[i]):  # slow down through the end first
            scale[i] = scale[i] / 2 if scale[i] > MIN_SCALE else 0.0
        elif i > 0 and scale[i - 1] > 0 and np.any(via[i - 1]):  # then through the start
            scale[i - 1] = scale[i - 1] / 2 if scale[i - 1] > MIN_SCALE else 0.0
            i -= 1
        else:
            if times is None:
                why = _why_not(mech, *start, W[i], limits, f)
            else:
                why = _why(mech, start, end, float(Ts[0]), tau, f, limits)
            stamp = "" if times is None else f" by its stamp {times[i]:.6g} s"
            return PathRejection(f"poses[{i}] {_fmt(W[i])} of {n} cannot be reached{stamp}: {why.message}", i, why)
    arrivals = t0 + np.cumsum(durations) if times is None else times.copy()
    segments = []
    for i in range(n):
        start = (p0, v0, a0) if i == 0 else (W[i - 1], via[i - 1] * scale[i - 1], zero)
        T = float(durations[i])
        t_start = t0 if i == 0 else float(arrivals[i - 1])
        coeffs = quintic_between(*start, W[i], via[i] * scale[i], zero, T)
        segments.append(Move(t_start, T, coeffs, W[i].copy()))
    return TimedPath(tuple(segments), W.copy(), arrivals)


__all__ = ["TimedPath", "PathRejection", "plan_path", "quintic_between"]
