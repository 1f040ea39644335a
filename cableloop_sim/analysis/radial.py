"""Boundaries of star-shaped regions by radial bisection, vectorised over many rays (the 3-D
workspace boundaries of Figs. 4.4, 4.8, 4.13 and the r_f > f_p volumes of Figs. 5.9/5.10).

Each ray from the origin (default the home pose) is sampled up to the footprint's boundary; the
first sample that leaves the region brackets the boundary, then all rays are bisected together,
one batched membership call per step. Like :func:`cableloop_sim.analysis.boundary_along`, this
finds the *first* exit along each ray, which is the boundary when the region is star-shaped about
the origin (the workspaces here are, about the centre).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .._arrays import as_batch, finite_scalar
from ..errors import InputError
from ..mechanism import Mechanism

Predicate = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class SphereGrid:
    """Ray directions on a (polar angle, azimuth) midpoint grid, with their solid-angle weights
    (summing to 4 pi). ``directions`` is (n_theta * n_phi, 3) in row-major order of (theta, phi)."""

    theta: np.ndarray
    phi: np.ndarray
    directions: np.ndarray
    weights: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return (self.theta.size, self.phi.size)


def sphere_grid(n_theta: int = 24, n_phi: int = 48) -> SphereGrid:
    if n_theta < 2 or n_phi < 3:
        raise InputError(f"sphere grid needs n_theta >= 2 and n_phi >= 3, got {n_theta}, {n_phi}")
    dth, dph = np.pi / n_theta, 2 * np.pi / n_phi
    th = (np.arange(n_theta) + 0.5) * dth
    ph = np.arange(n_phi) * dph
    T, F = np.meshgrid(th, ph, indexing="ij")
    d = np.stack([np.sin(T) * np.cos(F), np.sin(T) * np.sin(F), np.cos(T)], axis=-1).reshape(-1, 3)
    w = (np.sin(T) * dth * dph).ravel()
    return SphereGrid(th, ph, d, w * (4 * np.pi / w.sum()))


def exit_distances(mech: Mechanism, origin: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Distance from ``origin`` along each unit row of D to the footprint's boundary."""
    nd = D @ mech.footprint.normals.T
    room = -(mech.footprint.normals @ origin + mech.footprint.offsets)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(nd > 1e-15, room[None, :] / nd, np.inf)
    return t.min(axis=1)


def workspace_predicate(mech: Mechanism, f_ext_box: Any = None, f_min: float | None = None) -> Predicate:
    return lambda P: np.asarray(mech.in_workspace(P, f_ext_box, f_min), dtype=bool)


def rf_predicate(mech: Mechanism, f_p: float, f_min: float = 0.0, f_max: float | None = None) -> Predicate:
    """r_f > f_p (the force-feasible workspace of Sec. 5.2)."""
    return lambda P: np.asarray(mech.max_isotropic_force(P, f_min, f_max)) > f_p


def radial_boundary(mech: Mechanism, directions: Any, inside: Predicate | None = None, origin: Any = None,
                    samples: int = 48, iterations: int = 40, chunk: int = 40000) -> np.ndarray:
    """Distance along each direction (M, dof) from ``origin`` to the first exit of the region
    ``inside`` (default: the static workspace at zero force). 0 where the origin is outside;
    the footprint's own boundary where the whole ray is inside."""
    D, _ = as_batch(directions, mech.dof, "directions")
    norms = np.linalg.norm(D, axis=1)
    if np.any(norms == 0):
        raise InputError("directions must be non-zero")
    D = D / norms[:, None]
    c = mech.home if origin is None else as_batch(origin, mech.dof, "origin")[0][0]
    inside = workspace_predicate(mech) if inside is None else inside
    samples = int(finite_scalar(samples, "samples", minimum=2))

    def test(P: np.ndarray) -> np.ndarray:
        out = np.empty(P.shape[0], dtype=bool)
        for s in range(0, P.shape[0], chunk):
            out[s:s + chunk] = inside(P[s:s + chunk])
        return out

    M = D.shape[0]
    if not test(c[None])[0]:
        return np.zeros(M)
    t_end = exit_distances(mech, c, D) * (1 - 1e-9)
    frac = np.linspace(0.0, 1.0, samples + 1)[1:]
    T = t_end[:, None] * frac[None, :]
    ok = test((c[None, None, :] + T[..., None] * D[:, None, :]).reshape(-1, mech.dof)).reshape(M, samples)
    first_bad = np.where(ok.all(axis=1), samples, np.argmax(~ok, axis=1))
    whole = first_bad == samples
    hi = np.where(whole, t_end, T[np.arange(M), np.minimum(first_bad, samples - 1)])
    lo = np.where(first_bad == 0, 0.0, T[np.arange(M), np.maximum(first_bad - 1, 0)])
    lo = np.where(whole, t_end, lo)
    todo = ~whole
    for _ in range(int(iterations)):
        if not np.any(todo):
            break
        mid = 0.5 * (lo + hi)
        idx = np.nonzero(todo)[0]
        good = test(c[None, :] + mid[idx, None] * D[idx])
        lo[idx[good]] = mid[idx[good]]
        hi[idx[~good]] = mid[idx[~good]]
    return np.where(whole, t_end, 0.5 * (lo + hi))


def star_volume(radii: np.ndarray, weights: np.ndarray) -> float:
    """Volume of a star-shaped body from its radial function on a sphere grid: sum r^3/3 dOmega."""
    return float(np.sum(np.asarray(radii) ** 3 / 3.0 * np.asarray(weights)))
