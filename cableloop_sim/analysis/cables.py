"""Which cable bounds the workspace: worst-case tensions over an external-force box, per cable.

Tensions and actuator forces are affine in the external force, so over the box
``|f_ext_j| <= f_ext_box_j`` their extremes are at its corners (App. A). The zero level of a
cable's worst-case tension is that cable's workspace boundary (the curves f_ai = 0, f_bi = 0 of
Figs. 3.8-3.19 and det(A_i) = 0, det(B_i) = 0 of Figs. 4.5-4.13).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arrays import as_batch, finite_scalar
from ..errors import CableloopError, InputError
from ..mechanism import Mechanism
from .grids import Grid


@dataclass(frozen=True)
class WorstCase:
    """Per pose: the smallest tension of each cable over the box corners (N, n_cables), the
    smallest spring force (N, n_springs) or None, the largest |actuator force| (N, n_act), and
    the corner index that minimises each cable (N, n_cables)."""

    tensions: np.ndarray
    spring_forces: np.ndarray | None
    actuator_forces: np.ndarray
    corner: np.ndarray
    corners: np.ndarray


def box_corners(mech: Mechanism, f_ext_box: Any = None) -> np.ndarray:
    """The corners of an external-force box, as ``in_workspace`` reads it."""
    return mech.box_corners(f_ext_box)


def worst_case(mech: Mechanism, P: Any, f_ext_box: Any = None, chunk: int = 20000) -> WorstCase:
    """Extremes of the statics over the corners of the force box at poses P (all inside the
    footprint): one batched ``statics`` call per chunk of poses x corners. With pulley friction,
    the lowest tension anywhere along each cable and the largest actuator force over every way
    the pulleys may last have slipped (``Mechanism.tension_bounds``)."""
    P, _ = as_batch(P, mech.dof, "p")
    corners = box_corners(mech, f_ext_box)
    K = corners.shape[0]
    N = P.shape[0]
    t_min = np.empty((N, len(mech.cable_names)))
    arg = np.empty((N, len(mech.cable_names)), dtype=int)
    fm_max = np.empty((N, len(mech.actuator_names)))
    fs_min = np.empty((N, len(mech.spring_names))) if mech.spring_names else None
    step = max(1, chunk // K)

    def fill(s: int, Q: np.ndarray) -> None:
        n = Q.shape[0]
        try:
            st = mech.statics(np.repeat(Q, K, axis=0), np.tile(corners, (n, 1)))
        except CableloopError:  # a singular pose (e.g. on an edge where two spans align): isolate it
            if n == 1:
                t_min[s], arg[s], fm_max[s] = np.nan, 0, np.nan
                if fs_min is not None:
                    fs_min[s] = np.nan
                return
            h = n // 2
            fill(s, Q[:h])
            fill(s + h, Q[h:])
            return
        t, f_m = st.tensions, st.actuator_forces
        if mech.frictional:  # at rest: the lowest tension along each loop, whichever way it last slipped
            bounds = mech.tension_bounds(np.repeat(Q, K, axis=0), np.tile(corners, (n, 1)))
            t, f_m = bounds.low, bounds.actuator_force
        t = t.reshape(n, K, -1)
        t_min[s:s + n] = t.min(axis=1)
        arg[s:s + n] = t.argmin(axis=1)
        fm_max[s:s + n] = np.abs(f_m.reshape(n, K, -1)).max(axis=1)
        if fs_min is not None:
            fs_min[s:s + n] = st.spring_forces.reshape(n, K, -1).min(axis=1)

    for s in range(0, N, step):
        fill(s, P[s:s + step])
    return WorstCase(t_min, fs_min, fm_max, arg, corners)


def safe_in_workspace(mech: Mechanism, P: Any, f_ext_box: Any = None, f_min: float | None = None) -> np.ndarray:
    """``in_workspace`` over a batch in which a few poses may be singular for the statics (they
    count as outside) instead of failing the whole batch."""
    P, _ = as_batch(P, mech.dof, "p")
    out = np.zeros(P.shape[0], dtype=bool)

    def fill(s: int, Q: np.ndarray) -> None:
        try:
            out[s:s + Q.shape[0]] = mech.in_workspace(Q, f_ext_box, f_min)
        except CableloopError:
            if Q.shape[0] == 1:
                return
            h = Q.shape[0] // 2
            fill(s, Q[:h])
            fill(s + h, Q[h:])

    fill(0, P)
    return out


def cable_maps(mech: Mechanism, grid: Grid, f_ext_box: Any = None) -> dict[str, np.ndarray]:
    """Worst-case tension of every cable on a grid, shaped like it, NaN outside the footprint;
    plus ``"spring_min"`` (the smallest spring force, if any) and ``"actuator_max"``."""
    out: dict[str, np.ndarray] = {}
    inside = grid.inside
    P = grid.points[inside]
    wc = worst_case(mech, P, f_ext_box) if P.shape[0] else None

    def field(values: np.ndarray | None) -> np.ndarray:
        full = np.full(grid.points.shape[0], np.nan)
        if values is not None:
            full[inside] = values
        return grid.reshape(full)

    for j, name in enumerate(mech.cable_names):
        out[name] = field(None if wc is None else wc.tensions[:, j])
    if mech.spring_names:
        out["spring_min"] = field(None if wc is None else wc.spring_forces.min(axis=1))
    out["actuator_max"] = field(None if wc is None else wc.actuator_forces.max(axis=1))
    return out


def cable_boundary_along(mech: Mechanism, direction: Any, cable: str | int, origin: Any = None,
                         f_ext_box: Any = None, f_min: float = 0.0, samples: int = 400,
                         tol: float = 1e-12) -> float:
    """Distance from ``origin`` (default home) along ``direction`` to where the worst-case
    tension of one cable first falls to ``f_min``; NaN if it stays above it up to the
    footprint's boundary (the cable's own boundary then lies outside, e.g. Eq. 4.41 for small
    q_f), 0 if it is already below at the origin."""
    d, _ = as_batch(direction, mech.dof, "direction")
    norm = np.linalg.norm(d[0])
    if norm == 0:
        raise InputError("direction must be non-zero")
    d = d[0] / norm
    if isinstance(cable, str):
        if cable not in mech.cable_names:
            raise InputError(f"{mech.name} has no cable {cable!r} (cables: {', '.join(mech.cable_names)})")
        j = mech.cable_names.index(cable)
    else:
        j = int(cable)
    c = mech.home if origin is None else as_batch(origin, mech.dof, "origin")[0][0]
    f_min = finite_scalar(f_min, "f_min")
    from .workspace import _exit_distance

    def margin(t: np.ndarray) -> np.ndarray:
        return worst_case(mech, c + np.atleast_1d(t)[:, None] * d, f_ext_box).tensions[:, j] - f_min

    if margin(np.array([0.0]))[0] < 0:
        return 0.0
    t_end = _exit_distance(mech, c, d)
    ts = np.linspace(0.0, t_end, int(samples) + 1)
    ts[-1] = t_end * (1 - 1e-9)
    m = margin(ts)
    bad = np.nonzero(m < 0)[0]
    if bad.size == 0:
        return float("nan")
    lo, hi = ts[bad[0] - 1], ts[bad[0]]
    while hi - lo > tol * mech.footprint.scale:
        mid = 0.5 * (lo + hi)
        if margin(np.array([mid]))[0] >= 0:
            lo = mid
        else:
            hi = mid
    return float(0.5 * (lo + hi))
