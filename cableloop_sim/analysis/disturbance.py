"""Robustness to an unexpected push (issue 10): the largest external force, in any direction, that
the robot holding a pose takes with every cable still in its tension window, its actuators held.

With the actuators held, the tensions respond to a push f affinely, t(f) = t_0 + T f: t_0 is the
statics of the pose (for a redundant mechanism, its configured tension distribution: the preload),
T the response of the held mechanism (``Mechanism.held_response``: the statics' own dependence
on the force for the spring-loaded and decoupled robots, whose held transmission is rigid; the
cables' stretch for the redundant ones). For |f| <= rho every cable j stays in [lo, hi] iff
t_0j +- rho |T_j| stays there, so the margin is exactly

    rho_max = min_j min(hi - t_0j, t_0j - lo) / |T_j|     (0 where t_0 is already outside).

It is the fair form of the ch. 5 comparison of loops and spools: a spool robot whose distribution
puts every cable on the floor (``minimum_norm``) has no margin at all, one held about the middle of
its window (``reference``, ``closed_form``) has the margin of a spring-loaded robot at its preload.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arrays import as_batch
from ..errors import CableloopError
from ..mechanism import Mechanism


@dataclass(frozen=True)
class PushMargin:
    """Per pose: ``margin`` rho_max (N), ``tensions`` t_0 (N, m), ``response`` T (N, m, d), the
    ``cable`` index that limits it and whether it hits the ``upper`` bound (else the lower)."""

    margin: np.ndarray
    tensions: np.ndarray
    response: np.ndarray
    cable: np.ndarray
    upper: np.ndarray


def push_margin(mech: Mechanism, p: Any, f_min: float | None = None, f_max: float | None = None) -> PushMargin:
    """rho_max at poses p (inside the footprint) for the window [f_min, f_max] (defaults: the
    config's min_tension and max_tension); see the module docstring."""
    P, _ = as_batch(p, mech.dof, "p")
    lo = mech.limits.min_tension if f_min is None else float(f_min)
    hi = mech.limits.max_tension if f_max is None else float(f_max)
    st = mech.statics(P, f_min=lo)
    t0 = np.atleast_2d(st.tensions)
    T = mech.held_response(P).reshape(P.shape[0], t0.shape[1], mech.dof)
    norm = np.linalg.norm(T, axis=2)
    room_hi, room_lo = hi - t0, t0 - lo
    with np.errstate(divide="ignore", invalid="ignore"):
        r_hi = np.where(norm > 0, room_hi / norm, np.where(room_hi >= 0, np.inf, 0.0))
        r_lo = np.where(norm > 0, room_lo / norm, np.where(room_lo >= 0, np.inf, 0.0))
    r = np.minimum(r_hi, r_lo)
    j = np.argmin(r, axis=1)
    rows = np.arange(P.shape[0])
    margin = np.maximum(r[rows, j], 0.0)
    margin = np.where(np.atleast_1d(st.feasible), margin, 0.0)
    return PushMargin(margin, t0, T, j, r_hi[rows, j] <= r_lo[rows, j])


def margin_map(mech: Mechanism, points: np.ndarray, inside: np.ndarray, chunk: int = 5000) -> np.ndarray:
    """rho_max at every point (NaN outside the footprint or where the model has no answer: a
    singular pose, a pose out of reach of a loop)."""
    out = np.full(points.shape[0], np.nan)

    def fill(idx: np.ndarray) -> None:
        try:
            with np.errstate(all="ignore"):
                out[idx] = push_margin(mech, points[idx]).margin
        except CableloopError:
            if idx.size > 1:
                h = idx.size // 2
                fill(idx[:h])
                fill(idx[h:])

    idx = np.nonzero(inside)[0]
    for s in range(0, idx.size, chunk):
        fill(idx[s:s + chunk])
    return out


__all__ = ["PushMargin", "margin_map", "push_margin"]
