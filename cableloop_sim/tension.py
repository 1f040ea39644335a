"""Tension distribution for redundantly actuated cable mechanisms (ch. 2 loops, ch. 5 spools).

Finds, for each pose, the minimum-norm tension vector t with ``W t = w`` and ``lo <= t <= hi``.
It is a small strictly convex QP; its optimum is the minimum-norm point of the affine set
obtained by fixing some r = m - d tensions at a bound (KKT with at most r strictly active
bounds), so enumerating those active sets and keeping the best feasible candidate is exact.
Everything is batched over poses; only the (few) active sets are looped over.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations, product

import numpy as np


@dataclass(frozen=True)
class Distribution:
    tensions: np.ndarray  # (N, m): the optimum where feasible, else the unbounded minimum-norm solution
    feasible: np.ndarray  # (N,) bool


def _active_sets(m: int, r: int) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    sets = []
    for k in range(r + 1):
        for idx in combinations(range(m), k):
            for side in product((0, 1), repeat=k):
                sets.append((idx, side))
    return sets


def _min_norm(W: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """t = W^T (W W^T)^-1 w, batched; also a mask of well-conditioned rows."""
    WWt = W @ W.transpose(0, 2, 1)
    det = np.linalg.det(WWt)
    scale = np.einsum("nij,nij->n", W, W) ** W.shape[1] + 1e-300
    ok = np.abs(det) > 1e-12 * scale
    WWt = np.where(ok[:, None, None], WWt, np.eye(W.shape[1])[None])
    y = np.linalg.solve(WWt, w[..., None])[..., 0]
    return np.einsum("ndm,nd->nm", W, y), ok


def distribute(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray, rtol: float = 1e-9) -> Distribution:
    """Minimum-norm t with W t = w, lo <= t <= hi. W (N, d, m), w (N, d), lo/hi (N, m) or (m,)."""
    N, d, m = W.shape
    lo = np.broadcast_to(lo, (N, m))
    hi = np.broadcast_to(hi, (N, m))
    unbounded, _ = _min_norm(W, w)
    best = unbounded.copy()
    best_cost = np.full(N, np.inf)
    tol = rtol * (1.0 + np.abs(hi).max(axis=1, initial=0.0, where=np.isfinite(hi)) + np.abs(w).sum(axis=1))
    for idx, side in _active_sets(m, m - d):
        free = [j for j in range(m) if j not in idx]
        t = np.empty((N, m))
        if idx:
            bound = np.stack([hi[:, j] if s else lo[:, j] for j, s in zip(idx, side)], axis=1)
            valid_fixed = np.all(np.isfinite(bound), axis=1)  # an infinite bound cannot be active
            fixed = np.where(np.isfinite(bound), bound, 0.0)
            t[:, list(idx)] = fixed
            rest = w - np.einsum("ndk,nk->nd", W[:, :, list(idx)], fixed)
        else:
            valid_fixed = np.ones(N, dtype=bool)
            rest = w
        tf, ok = _min_norm(W[:, :, free], rest)
        t[:, free] = tf
        feasible = ok & valid_fixed & np.all(t >= lo - tol[:, None], axis=1) & np.all(t <= hi + tol[:, None], axis=1)
        feasible &= np.linalg.norm(np.einsum("ndm,nm->nd", W, t) - w, axis=1) <= tol * 10
        cost = np.einsum("nm,nm->n", t, t)
        better = feasible & (cost < best_cost)
        best[better] = t[better]
        best_cost[better] = cost[better]
    found = np.isfinite(best_cost)
    best[found] = np.clip(best[found], lo[found], hi[found])
    return Distribution(best, found)
