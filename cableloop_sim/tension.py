"""Tension distributions of the redundantly actuated mechanisms (ch. 2 loops, ch. 5 spools).

With the wrench (structure) matrix W (d x m, m cables for d DOF) and the load w the cables must
exert (``W t = w``; for an external force f, w = -f, i.e. W t + f = 0), the m - d free
tensions are chosen by one of (config key / flat override ``tension_distribution``):

* ``minimum_norm``: the tensions of least 2-norm inside the window lo <= t <= hi (the bounded
  minimum-norm QP). Every cable sits as low as the load allows, so an unloaded robot carries
  ``min_tension`` in every cable: no preload.
* ``closed_form``: Pott's closed-form method (Pott, Bruckmann, Mikelsons 2009) with a reference
  tension t_m (``tension_reference``, default the middle of the window):
  t = t_m + W^+ (w - W t_m), i.e. t = t_m - W^+ (W t_m + f). Where a component leaves the window
  the *improved* method (Pott 2014) fixes the one furthest outside at its bound, moves its share of
  the load to the right side and solves the rest the same way, until all are inside or fewer than
  d free cables remain (then no distribution: infeasible). Cheap (at most m - d + 1 solves) and
  smooth inside the window, but greedy: it may miss a distribution that exists near the edge of
  the workspace.
* ``reference``: the tensions closest to t_m inside the window, the bounded least-squares QP
  min |t - t_m|^2, W t = w, lo <= t <= hi. It equals ``closed_form`` wherever that one lies in
  the window (the unconstrained optimum is then admissible), finds a distribution wherever one
  exists (the same workspace as ``minimum_norm``), and is continuous in the pose and the load
  (the projection onto a polytope moving continuously). The project's default.

The QPs are solved exactly: the optimum is the least-distance point of the affine set obtained by
fixing some k <= m - d tensions at a bound (KKT), so the candidate active sets are enumerated, in a
batch over poses, for the poses whose unconstrained optimum leaves the window only.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations, product

import numpy as np

from . import linalg

#: Accepted values of ``tension_distribution``.
METHODS = ("minimum_norm", "closed_form", "reference")
#: The default distribution (see the module docstring and README).
DEFAULT_METHOD = "reference"


@dataclass(frozen=True)
class Distribution:
    """``tensions`` (N, m): the distribution where ``feasible`` (N,), else the method's unbounded
    solution (which then breaks a bound of the window)."""

    tensions: np.ndarray
    feasible: np.ndarray


def _active_sets(m: int, r: int) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    sets = []
    for k in range(1, r + 1):
        for idx in combinations(range(m), k):
            for side in product((0, 1), repeat=k):
                sets.append((idx, side))
    return sets


def _pinv_apply(W: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x = W^+ w = W^T (W W^T)^-1 w for a batch (W (N, d, m), w (N, d)), and a mask of the rows
    where W has full row rank (others get x = 0)."""
    WWt = np.einsum("ndm,nem->nde", W, W)
    y, D = linalg.solve(WWt, w)
    scale = np.einsum("ndm,ndm->n", W, W) ** W.shape[1] + 1e-300
    ok = np.abs(D) > 1e-12 * scale
    return np.einsum("ndm,nd->nm", W, np.where(ok[:, None], y, 0.0)), ok


def _inside(t: np.ndarray, lo: np.ndarray, hi: np.ndarray, tol: np.ndarray) -> np.ndarray:
    return np.all(t >= lo - tol[:, None], axis=1) & np.all(t <= hi + tol[:, None], axis=1)


def _tolerance(w: np.ndarray, hi: np.ndarray, rtol: float) -> np.ndarray:
    top = np.where(np.isfinite(hi), np.abs(hi), 0.0).max(axis=1, initial=0.0)
    return rtol * (1.0 + top + np.abs(w).sum(axis=1))


def least_distance(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray, rtol: float = 1e-9) -> Distribution:
    """min |t|^2 subject to W t = w, lo <= t <= hi, exactly, for a batch (module docstring).
    W (N, d, m), w (N, d), lo/hi broadcastable to (N, m) (infinite bounds allowed)."""
    N, d, m = W.shape
    lo = np.broadcast_to(lo, (N, m))
    hi = np.broadcast_to(hi, (N, m))
    free, ok = _pinv_apply(W, w)
    tol = _tolerance(w, hi, rtol)
    done = ok & _inside(free, lo, hi, tol)
    best = free.copy()
    found = done.copy()
    todo = np.nonzero(~done)[0]
    if todo.size:
        t_sub, f_sub = _enumerate(W[todo], w[todo], lo[todo], hi[todo], tol[todo])
        best[todo] = np.where(f_sub[:, None], t_sub, best[todo])
        found[todo] = f_sub
    best[found] = np.clip(best[found], lo[found], hi[found])
    return Distribution(best, found)


def _enumerate(W, w, lo, hi, tol) -> tuple[np.ndarray, np.ndarray]:
    """The least-norm admissible candidate over the active sets of k = 1..m-d bounds."""
    N, d, m = W.shape
    best = np.zeros((N, m))
    best_cost = np.full(N, np.inf)
    for idx, side in _active_sets(m, m - d):
        keep = [j for j in range(m) if j not in idx]
        bound = np.stack([hi[:, j] if s else lo[:, j] for j, s in zip(idx, side)], axis=1)
        finite = np.all(np.isfinite(bound), axis=1)  # an infinite bound cannot be active
        fixed = np.where(np.isfinite(bound), bound, 0.0)
        rest = w - np.einsum("ndk,nk->nd", W[:, :, list(idx)], fixed)
        tf, ok = _pinv_apply(W[:, :, keep], rest)
        t = np.empty((N, m))
        t[:, list(idx)] = fixed
        t[:, keep] = tf
        good = ok & finite & _inside(t, lo, hi, tol)
        good &= np.linalg.norm(np.einsum("ndm,nm->nd", W, t) - w, axis=1) <= 10 * tol
        cost = np.einsum("nm,nm->n", t, t)
        better = good & (cost < best_cost)
        best[better] = t[better]
        best_cost[better] = cost[better]
    return best, np.isfinite(best_cost)


def minimum_norm(W: np.ndarray, w: np.ndarray, lo, hi, rtol: float = 1e-9) -> Distribution:
    """The bounded minimum-norm distribution; infeasible rows get the unbounded W^+ w."""
    out = least_distance(W, w, lo, hi, rtol)
    return out if out.feasible.all() else Distribution(
        np.where(out.feasible[:, None], out.tensions, _pinv_apply(W, w)[0]), out.feasible)


def reference(W: np.ndarray, w: np.ndarray, lo, hi, t_m, rtol: float = 1e-9) -> Distribution:
    """The admissible tensions closest to t_m: t_m + the least-distance x with W x = w - W t_m in
    the shifted window; infeasible rows get the unbounded t_m + W^+ (w - W t_m)."""
    N, d, m = W.shape
    t_m = np.broadcast_to(np.asarray(t_m, dtype=float), (N, m))
    lo = np.broadcast_to(lo, (N, m))
    hi = np.broadcast_to(hi, (N, m))
    shift = w - np.einsum("ndm,nm->nd", W, t_m)
    out = least_distance(W, shift, lo - t_m, hi - t_m, rtol)
    x = out.tensions if out.feasible.all() else np.where(out.feasible[:, None], out.tensions, _pinv_apply(W, shift)[0])
    t = t_m + x
    t[out.feasible] = np.clip(t[out.feasible], lo[out.feasible], hi[out.feasible])
    return Distribution(t, out.feasible)


def closed_form_plain(W: np.ndarray, w: np.ndarray, t_m) -> np.ndarray:
    """Pott's closed-form formula without bounds: t = t_m + W^+ (w - W t_m) (i.e. t_m - W^+(W t_m + f))."""
    N, d, m = W.shape
    t_m = np.broadcast_to(np.asarray(t_m, dtype=float), (N, m))
    return t_m + _pinv_apply(W, w - np.einsum("ndm,nm->nd", W, t_m))[0]


def closed_form(W: np.ndarray, w: np.ndarray, lo, hi, t_m, rtol: float = 1e-9) -> Distribution:
    """The improved closed-form method (module docstring), batched: each pass solves every row
    with its present set of free cables, and fixes, in every row with a component outside the
    window, the one furthest outside at its bound. Infeasible rows keep the first, plain solution."""
    N, d, m = W.shape
    t_m = np.broadcast_to(np.asarray(t_m, dtype=float), (N, m))
    lo = np.broadcast_to(lo, (N, m))
    hi = np.broadcast_to(hi, (N, m))
    tol = _tolerance(w, hi, rtol)
    free = np.ones((N, m), dtype=bool)
    t = t_m.copy()
    fixed = np.zeros((N, m))
    active = np.ones(N, dtype=bool)  # rows still being solved
    feasible = np.zeros(N, dtype=bool)
    plain = None
    for _ in range(m - d + 1):
        rows = np.nonzero(active)[0]
        if rows.size == 0:
            break
        Wf = W[rows] * free[rows][:, None, :]
        rest = w[rows] - np.einsum("ndm,nm->nd", W[rows], np.where(free[rows], t_m[rows], fixed[rows]))
        x, ok = _pinv_apply(Wf, rest)
        tr = np.where(free[rows], t_m[rows] + x, fixed[rows])
        t[rows] = tr
        if plain is None:
            plain = t.copy()
        below = np.where(free[rows], lo[rows] - tr, -np.inf)
        above = np.where(free[rows], tr - hi[rows], -np.inf)
        worst = np.maximum(below, above)
        j = np.argmax(worst, axis=1)
        out = worst[np.arange(rows.size), j] > tol[rows]
        good = ok & ~out
        feasible[rows[good]] = True
        active[rows[good | ~ok]] = False
        fix = rows[ok & out]
        jf = j[ok & out]
        if fix.size:
            at_low = below[ok & out][np.arange(fix.size), jf] >= above[ok & out][np.arange(fix.size), jf]
            fixed[fix, jf] = np.where(at_low, lo[fix, jf], hi[fix, jf])
            free[fix, jf] = False
            too_few = free[fix].sum(axis=1) < d  # fewer than d free cables: no distribution
            active[fix[too_few]] = False
    t = np.where(feasible[:, None], np.clip(t, lo, hi), plain)
    return Distribution(t, feasible)


def distribute(W: np.ndarray, w: np.ndarray, lo, hi, method: str = "minimum_norm", t_m=None,
               rtol: float = 1e-9) -> Distribution:
    """Tensions with W t = w in lo <= t <= hi by ``method`` (``METHODS``); ``t_m`` is the
    reference tension of ``closed_form`` and ``reference`` (scalar or (m,) or (N, m))."""
    if method == "minimum_norm":
        return minimum_norm(W, w, lo, hi, rtol)
    if t_m is None:
        raise ValueError(f"the {method} distribution needs a reference tension t_m")
    if method == "closed_form":
        return closed_form(W, w, lo, hi, t_m, rtol)
    if method == "reference":
        return reference(W, w, lo, hi, t_m, rtol)
    raise ValueError(f"unknown tension distribution {method!r} (one of {', '.join(METHODS)})")


def held_response(W: np.ndarray, stiffness: np.ndarray, geometric: np.ndarray | None = None) -> np.ndarray:
    """Tension change per unit external force with the actuators held, (N, m, d): the cables of
    axial stiffness k_j (N/m) stretch as the end-effector gives way by dp, dt = -diag(k) W^T dp,
    and the cable force on P, W t, changes by -K dp + G dp (K = W diag(k) W^T; G, the geometric
    stiffness d(W t)/dp at frozen tensions, Sec. 6.5), so that (K - G) dp = f. With equal
    stiffnesses and G = 0 it is -W^+, the minimum-norm correction."""
    N, d, m = W.shape
    k = np.broadcast_to(np.asarray(stiffness, dtype=float), (N, m))
    K = np.einsum("ndm,nm,nem->nde", W, k, W)
    if geometric is not None:
        K = K - geometric
    return -np.einsum("nm,ndm,nde->nme", k, W, np.linalg.inv(K))


__all__ = ["METHODS", "DEFAULT_METHOD", "Distribution", "closed_form", "closed_form_plain", "distribute",
           "held_response", "least_distance", "minimum_norm", "reference"]
