"""Redundantly actuated planar 3-loop, 2-DOF cable-loop slider mechanism (ch. 2, Fig. 2.1).

Loop i runs P -> A_i1 -> B_i -> A_i2 -> P and has constant length L_i; the slider B_i moves on a
guide through R_i with unit direction s_i, r_Bi = r_Ri + rho_i s_i (2.1). Notation (thesis, with
the corrections of ``docs/thesis-notes.md`` section 1):

* u_ij = (p - A_ij)/|p - A_ij| and v_ij = (A_ij - B_i)/|A_ij - B_i| (j = 1, 2, Eq. 2.4);
* u_i = u_i1 + u_i2 (2.19): loop i, of tension t_i >= 0, pulls P with -t_i u_i;
* c_i = s_i^T (v_i1 + v_i2), the diagonal of J_rho (2.4); on a slider's home branch its sign
  never changes (it vanishes only at the type-1 singular extension rho_i*, Eq. 2.8);
* g_i(rho) = |A_i1 B_i| + |A_i2 B_i| is convex along the guide with its minimum at rho_i*, so the
  loop closure (2.2), |PA_i1| + |PA_i2| + g_i(rho_i) = L_i, has one root on each side of rho_i*
  (the two roots of the quadratic 2.3). The branch is the side the home configuration is on.

Conventions are the base class's: q = rho (m), the actuator force f_m = f_B of (2.15) (N, along
s_i), physical f_ext, virtual work ``f_B . rho_dot + f_ext . p_dot = 0``, so J_x^T t = f_ext,
f_B = -c t and f_ext = -J_x^T J_rho^-T f_B (2.16). ``jacobian(p)`` is d rho/dp = J_rho^-1 J_x.
The sliders' own weight is not modelled (the mechanism works in a horizontal plane).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NoReturn

import numpy as np

from .. import linalg
from .._arrays import as_batch, broadcast_rows, finite_scalar, require_finite, unbatch
from ..config import motion_range, vector
from ..errors import ConfigError, InputError, SolverError, WorkspaceError
from ..geometry import Footprint, Spans
from ..mechanism import Mechanism, unique_rows
from ..pulleys import PULLEY_SCHEMA, frame_pulleys
from ..zonotope import Zonotopes
from .layouts import loop_names
from .redundant import DISTRIBUTION_SCHEMA, Redundant

THREE_LOOP_SCHEMA = {"geometry": {
    "pulleys": vector("fixed pulleys [[A_i1], [A_i2]] of loops i = 1..3, three pairs of [x, y], m", length=3),
    "guide_origins": vector("R_i, a point on slider i's guide, three [x, y], m (Eq. 2.1)", length=3),
    "guide_directions": vector("s_i, direction of slider i's guide, three [x, y] (normalised on load)", length=3),
    "home": vector("P_o, the home pose [x, y], m (with home_extensions it fixes the loop lengths L_i)", length=2),
    "home_extensions": vector("rho_i0, slider extensions at the home pose, m: L_i by Eq. (2.2) and the IK branch", length=3),
}, "actuators": {
    "travel": motion_range("travel of each slider, [low, high] of its extension rho_i (the joint coordinate of "
                           "Eq. 2.1, rho_i0 at P_o), m; default: the range the footprint needs, sampled, widened 2 %"),
}, **DISTRIBUTION_SCHEMA, **PULLEY_SCHEMA}

PAIRS = ((0, 1), (0, 2), (1, 2))  # the row pairs of Eqs. (2.10), (2.11), (2.12)
_FK_GRID = 1024  # samples per ellipse for bracketing the intersections


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...d,...d->...", a, b)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """det[a^T; b^T] of planar vectors, broadcast over leading axes."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def quadratic_coefficients(a1: Any, a2: Any, r: Any, s: Any, l: Any, printed: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(C_1, C_2, C_3) of C_1 rho^2 + C_2 rho + C_3 = 0, Eq. (2.3), for one loop or a batch.

    ``a1``, ``a2``, ``r``, ``s`` are r_Ai1, r_Ai2, r_Ri, s_i (unit) as (..., 2) arrays, ``l`` is
    l_i = L_i - |r_p - r_Ai1| - |r_p - r_Ai2| (...); they broadcast. C_2 is the corrected one,
    C_2 = 4[2 l^2 (r_R^T s - r_A1^T s) - (r_A2^T s - r_A1^T s) E]; ``printed=True`` reproduces the
    thesis's misprinted inner factor 4 in front of (r_A2^T s - r_A1^T s) E (it has wrong roots).
    """
    a1, a2, r, s, l = (np.asarray(x, dtype=float) for x in (a1, a2, r, s, l))
    l2 = l * l
    e_prime = _dot(a1, a1) - _dot(a2, a2) + 2 * _dot(a2, r) - 2 * _dot(a1, r)  # |A1-R|^2 - |A2-R|^2
    along = _dot(a2, s) - _dot(a1, s)
    c1 = 4 * (l2 - along**2)
    c2 = 4 * (2 * l2 * (_dot(r, s) - _dot(a1, s)) - (4.0 if printed else 1.0) * along * (l2 + e_prime))
    c3 = 4 * l2 * (_dot(a1, a1) + _dot(r, r) - 2 * _dot(a1, r)) - l2 * l2 - e_prime**2 - 2 * l2 * e_prime
    return c1, c2, c3


@dataclass(frozen=True)
class Singularities:
    """Singularity measures at a pose (Sec. 2.5); arrays over poses.

    ``type1`` det J_rho (2.6); ``type1_factors`` s_i^T (v_i1 + v_i2) (2.7); ``m`` the vectors m_i
    of (2.8) (corrected: m_i = [(r_Ai1 - r_Ri)|A_i2B_i| + (r_Ai2 - r_Ri)|A_i1B_i|]/(|A_i1B_i| +
    |A_i2B_i|)) and ``type1_extensions`` s_i^T m_i, which equal rho_i exactly where loop i is
    type-1 singular; ``pair_determinants`` the left sides of (2.10), (2.11), (2.12); ``type2``
    det(J_x^T J_x) (2.9), which equals the sum of their squares (Cauchy-Binet).
    """

    type1: np.ndarray
    type1_factors: np.ndarray
    m: np.ndarray
    type1_extensions: np.ndarray
    pair_determinants: np.ndarray
    type2: np.ndarray


@dataclass(frozen=True)
class LoopEllipses:
    """The ellipse of P for each loop at fixed slider positions (Sec. 2.8, Fig. 2.5).

    Foci A_i1, A_i2, major axis sigma_i = L_i - |A_i1B_i| - |A_i2B_i|: ``center`` (..., 3, 2),
    ``axis`` unit major-axis direction (..., 3, 2), ``semi_major`` sigma_i/2, ``semi_minor``, and
    ``exists`` (sigma_i > |A_i1A_i2|: otherwise the loop cannot close at all).
    """

    center: np.ndarray
    axis: np.ndarray
    major_axis: np.ndarray
    semi_major: np.ndarray
    semi_minor: np.ndarray
    exists: np.ndarray


class ThreeLoopSlider(Redundant, Mechanism):
    """Planar 3-loop cable-loop slider-driven mechanism, family ``planar_three_loop`` (ch. 2)."""

    family = "planar_three_loop"
    schema = THREE_LOOP_SCHEMA
    dof = 2

    # ----------------------------------------------------------------- set-up and validation
    def _setup(self) -> None:
        self.actuator_names = loop_names("slider", 3)
        self.cable_names = loop_names("loop", 3)
        self.spring_names = []
        drawn = self._points("pulleys", (3, 2, 2)).reshape(6, 2)
        self.layout = frame_pulleys(self.config, [f"A{i}{j}" for i in (1, 2, 3) for j in (1, 2)], drawn)
        self.anchors = self.layout.centres  # A11 A12 A21 A22 A31 A32: the span ends P -> A_ij
        self.pulleys = self.anchors.reshape(3, 2, 2)  # A_ij
        self.span_cables = np.repeat(np.arange(3), 2)  # spans P A_i1, P A_i2 belong to loop i
        self.guide_origins = self._points("guide_origins", (3, 2))  # R_i
        directions = self._points("guide_directions", (3, 2))
        self.home = self._points("home", (2,))
        self.home_extensions = self._points("home_extensions", (3,))

        span = float(np.max(np.ptp(self.pulleys.reshape(-1, 2), axis=0)))
        eps = 1e-9 * max(span, 1e-300)
        norms = np.linalg.norm(directions, axis=1)
        for i in np.nonzero(norms <= eps)[0]:
            self._bad("guide_directions", f"[{i}] has zero length ({directions[i].tolist()}): slider {i + 1} has no direction")
        self.guide_directions = directions / norms[:, None]  # s_i
        separation = np.linalg.norm(self.pulleys[:, 1] - self.pulleys[:, 0], axis=1)
        for i in np.nonzero(separation <= eps)[0]:
            self._bad("pulleys", f"[{i}]: the two pulleys of loop {i + 1} coincide at {self.pulleys[i, 0].tolist()}")
        try:
            self.footprint = Footprint(self.pulleys.reshape(-1, 2))
        except ConfigError as exc:
            self._bad("pulleys", str(exc))
        if self.footprint.margin(self.home[None])[0] <= self.footprint.tol:
            self._bad("home", f"{self.home.tolist()} is not strictly inside the pulley polygon A11A12A21A22A31A32")

        # Guide-frame coordinates of the pulleys: along s_i (a) and across it (h).
        s, R = self.guide_directions, self.guide_origins
        rel = self.pulleys - R[:, None, :]
        a = _dot(rel, s[:, None, :])
        h = np.abs(_cross(s[:, None, :], rel))
        for i in np.nonzero(h.sum(axis=1) <= eps)[0]:
            self._bad("guide_directions", f"[{i}]: slider {i + 1}'s guide runs through both pulleys of loop {i + 1}")
        #: rho_i*, the type-1 singular extensions (2.8): the minimiser of g_i along the guide.
        self.type1_extensions = (a[:, 0] * h[:, 1] + a[:, 1] * h[:, 0]) / h.sum(axis=1)
        self._g_min = self._slider_side(self.type1_extensions[None])[1][0]

        d_home, _, _ = self._slider_side(self.home_extensions[None])
        for i in np.nonzero(d_home[0].min(axis=1) <= eps)[0]:
            self._bad("home_extensions", f"[{i}]: slider {i + 1} sits on a pulley of its loop at the home pose")
        offset = self.home_extensions - self.type1_extensions
        for i in np.nonzero(np.abs(offset) <= 1e-6 * span)[0]:
            self._bad("home_extensions", f"[{i}] = {self.home_extensions[i]}: slider {i + 1} is at its type-1 singular "
                      f"extension rho* = s^T m = {self.type1_extensions[i]:.6g} (Eq. 2.8), so the two roots of (2.3) "
                      "coincide there and the home branch is undefined")
        #: +1 or -1 per slider: the side of rho_i* its IK branch is on.
        self.branch = np.sign(offset)
        u_home, len_home = self._pulls(self.home[None])
        for i in np.nonzero(np.linalg.norm(u_home[0], axis=1) <= 1e-6)[0]:
            self._bad("home", f"{self.home.tolist()} lies on the segment A_{i + 1}1A_{i + 1}2, where loop {i + 1} cannot pull")
        if not self._closed(u_home)[0]:
            self._bad("home", f"{self.home.tolist()} is not force-closed: the pull directions u_i = u_i1 + u_i2 "
                      "(Eq. 2.19) do not positively span the plane there")
        #: L_i, the loop lengths, from Eq. (2.2) at the home configuration.
        self.loop_lengths = len_home[0].sum(axis=1) + d_home[0].sum(axis=1)
        lo, hi = float(self.config["min_tension"]), float(self.config["max_tension"])
        if lo > hi:
            raise ConfigError(f"{self.config.source}: 'cables.min_tension' ({lo}) must be <= 'cables.max_tension' ({hi})")
        self._setup_distribution()

    def _points(self, key: str, shape: tuple[int, ...]) -> np.ndarray:
        value = self.config[key]
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            self._bad(key, f"expected numbers of shape {shape}, got {value!r}")
        if arr.shape != shape:
            self._bad(key, f"expected shape {shape} ({THREE_LOOP_SCHEMA['geometry'][key].doc}), got {value!r}")
        return arr

    def _bad(self, key: str, message: str) -> NoReturn:
        raise ConfigError(f"{self.config.source}: 'geometry.{key}' {message}")

    # ----------------------------------------------------------------- geometry
    def _pulls(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u_i (N, 3, 2) of Eq. 2.19, |P A_ij| (N, 3, 2)); u_ij = -Spans.unit."""
        sp = Spans.from_points(self.anchors, P)
        u = -sp.unit.reshape(-1, 3, 2, 2)
        return u.sum(axis=2), sp.length.reshape(-1, 3, 2)

    def _slider_side(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(|A_ij B_i| (N, 3, 2), g_i = their sum (N, 3), c_i = s_i^T (v_i1 + v_i2) (N, 3)) at rho = Q."""
        B = self.guide_origins + Q[..., None] * self.guide_directions  # (2.1)
        vec = self.pulleys[None] - B[:, :, None, :]
        d = np.sqrt(_dot(vec, vec))
        with np.errstate(divide="ignore", invalid="ignore"):
            v = vec / d[..., None]
        c = _dot(v.sum(axis=2), self.guide_directions)
        return d, d.sum(axis=2), c

    def _closed(self, u: np.ndarray) -> np.ndarray:
        """Strict force closure: the null vector (D23, -D13, D12) of J_x^T has one strict sign."""
        D = self._pair_dets(u)
        n = np.stack([D[:, 2], -D[:, 1], D[:, 0]], axis=1)
        tol = 1e-12
        return np.all(n > tol, axis=1) | np.all(n < -tol, axis=1)

    @staticmethod
    def _pair_dets(u: np.ndarray) -> np.ndarray:
        """Left sides of (2.10), (2.11), (2.12): det[u_i^T; u_j^T] for (i, j) = (1,2), (1,3), (2,3)."""
        return np.stack([_cross(u[:, i], u[:, j]) for i, j in PAIRS], axis=1)

    # ----------------------------------------------------------------- inverse kinematics
    def _reach(self, lengths: np.ndarray) -> np.ndarray:
        """l_i - g_i(rho_i*): >= 0 iff loop i reaches P on its branch (N, 3)."""
        return self.loop_lengths - lengths.sum(axis=2) - self._g_min

    def _extensions(self, P: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """rho (N, 3): the root of (2.3) on each slider's home branch, verified against (2.2)."""
        l = self.loop_lengths - lengths.sum(axis=2)  # l_i of Eq. (2.3)
        A1, A2 = self.pulleys[:, 0], self.pulleys[:, 1]
        c1, c2, c3 = quadratic_coefficients(A1, A2, self.guide_origins, self.guide_directions, l)
        disc = c2 * c2 - 4 * c1 * c3
        near = np.abs(disc) <= 1e-10 * (c2 * c2 + np.abs(4 * c1 * c3))  # a double root up to rounding
        sq = np.sqrt(np.where(near, 0.0, np.maximum(disc, 0.0)))
        q = -0.5 * (c2 + np.copysign(sq, c2))  # stable form of the quadratic formula
        with np.errstate(divide="ignore", invalid="ignore"):
            vertex = -c2 / (2 * c1)
            roots = np.stack([np.where(q != 0, q / c1, vertex), np.where(q != 0, c3 / q, vertex)], axis=-1)
        roots = np.where(np.isfinite(roots), roots, np.nan)
        scale = self.footprint.scale
        for _ in range(3):  # Newton polish on (2.2) itself: g(rho) = l, g' = -c
            g, c = self._slider_side_flat(roots)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = (g - l[..., None]) / (-c)
            ok = np.isfinite(step) & (np.abs(step) < 0.01 * scale)
            roots = np.where(ok, roots - step, roots)
        g, _ = self._slider_side_flat(roots)
        residual = np.abs(g - l[..., None])
        side = self.branch[None, :, None] * (roots - self.type1_extensions[None, :, None])
        tol = 1e-9 * scale
        valid = (residual <= tol) & (side >= -1e-6 * scale) & np.isfinite(roots)  # spurious roots fail (2.2)
        pick = np.where(valid, side, -np.inf).argmax(axis=-1)
        rho = np.take_along_axis(roots, pick[..., None], axis=-1)[..., 0]
        found = valid.any(axis=-1)
        if not np.all(found):
            n, i = np.argwhere(~found)[0]
            reach = self._reach(lengths)[n, i]
            where = f"pose {np.array2string(P[n], precision=6)} (row {n})"
            if reach < 0:
                raise WorkspaceError(
                    f"{where} is out of reach of loop {i + 1} of {self.name}: |PA_{i + 1}1| + |PA_{i + 1}2| = "
                    f"{lengths[n, i].sum():.6g} m exceeds L_{i + 1} - min(|A_{i + 1}1B_{i + 1}| + |A_{i + 1}2B_{i + 1}|) = "
                    f"{self.loop_lengths[i] - self._g_min[i]:.6g} m, so Eq. (2.2) has no slider extension on its branch")
            raise SolverError(f"{where}: no root of Eq. (2.3) for slider {i + 1} satisfies Eq. (2.2) on its home branch "
                              f"(roots {roots[n, i].tolist()}, residuals {residual[n, i].tolist()})")
        return rho

    def _slider_side_flat(self, roots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(g_i, c_i) for (N, 3, k) candidate extensions; NaN candidates stay NaN."""
        N, _, k = roots.shape
        _, g, c = self._slider_side(np.nan_to_num(roots, nan=0.0).transpose(0, 2, 1).reshape(N * k, 3))
        bad = np.isnan(roots)
        return tuple(np.where(bad, np.nan, x.reshape(N, k, 3).transpose(0, 2, 1)) for x in (g, c))

    def _state(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(rho, u_i, |PA_ij|, c_i) at poses P."""
        u, lengths = self._pulls(P)
        rho = self._extensions(P, lengths)
        _, _, c = self._slider_side(rho)
        return rho, u, lengths, c

    def _ik(self, P):
        _, lengths = self._pulls(P)
        return self._extensions(P, lengths), None, lengths.sum(axis=2)

    def _routing(self, P, lengths):
        """rho from each loop's P-side length |PA_i1| + |PA_i2| by the loop closure (2.2)/(2.3)."""
        return self._extensions(P, lengths[..., None]), None

    # ----------------------------------------------------------------- Jacobians (2.4)-(2.5)
    def _jacobian(self, P):
        """d rho/dp = J_rho^-1 J_x: row i is (u_i1 + u_i2)^T / (s_i^T (v_i1 + v_i2))."""
        _, u, _, c = self._state(P)
        with np.errstate(divide="ignore", invalid="ignore"):
            return u / c[..., None]

    def jacobians(self, p: Any) -> tuple[np.ndarray, np.ndarray]:
        """(J_x, J_rho) of Eq. (2.5), J_x p_dot = J_rho rho_dot: J_x (..., 3, 2) has rows
        (u_i1 + u_i2)^T, J_rho (..., 3, 3) = diag(s_i^T (v_i1 + v_i2)) (2.4)."""
        P, single = self._poses(p)
        _, u, _, c = self._state(P)
        Jrho = c[:, :, None] * np.eye(3)[None]
        return unbatch(u, single), unbatch(Jrho, single)

    def singularity(self, p: Any) -> Singularities:
        """Type-1 (2.6)-(2.8) and type-2 (2.9)-(2.12) singularity measures at pose(s) p."""
        P, single = self._poses(p)
        rho, u, _, c = self._state(P)
        d, _, _ = self._slider_side(rho)
        rel = self.pulleys - self.guide_origins[:, None, :]  # r_Aij - r_Ri
        m = (rel[None, :, 0] * d[..., 1:2] + rel[None, :, 1] * d[..., 0:1]) / d.sum(axis=2)[..., None]
        D = self._pair_dets(u)
        JtJ = np.einsum("nki,nkj->nij", u, u)
        out = (np.prod(c, axis=1), c, m, _dot(m, self.guide_directions[None]), D, linalg.det(JtJ))
        return Singularities(*(unbatch(x, single) for x in out))

    # ----------------------------------------------------------------- forward kinematics (Sec. 2.8)
    def ellipses(self, q: Any) -> LoopEllipses:
        """The loci of P for slider positions q: one ellipse per loop with foci A_i1, A_i2."""
        Q, single = as_batch(q, 3, "q")
        E = self._ellipses(Q)
        return LoopEllipses(*(unbatch(x, single) for x in E))

    def _ellipses(self, Q: np.ndarray) -> tuple[np.ndarray, ...]:
        _, g, _ = self._slider_side(Q)
        sigma = self.loop_lengths - g
        A1, A2 = self.pulleys[:, 0], self.pulleys[:, 1]
        half_focal = 0.5 * np.linalg.norm(A2 - A1, axis=1)
        axis = (A2 - A1) / (2 * half_focal)[:, None]
        a = 0.5 * sigma
        b = np.sqrt(np.clip(a * a - half_focal**2, 0.0, None))
        exists = sigma > 2 * half_focal * (1 + 1e-12)
        N = Q.shape[0]
        center = np.broadcast_to(0.5 * (A1 + A2), (N, 3, 2)).copy()
        return center, np.broadcast_to(axis, (N, 3, 2)).copy(), sigma, a, b, exists

    def _fk(self, Q: np.ndarray) -> list[np.ndarray]:
        """Every assembly mode: the common points of the three loop ellipses (Fig. 2.5).

        For each pair of loops, one ellipse is sampled and the other's implicit function
        |XA_j1| + |XA_j2| - sigma_j is bracketed at its sign changes and bisected (all pairs, so a
        tangency of two ellipses, Fig. 2.5(a), is still found through a transversal pair); the
        candidates are polished by Gauss-Newton on all three loop equations and kept if they close
        every loop, lie in the footprint and the sliders are on their home branches.
        """
        N = Q.shape[0]
        center, axis, sigma, a, b, exists = self._ellipses(Q)
        scale = self.footprint.scale
        on_branch = np.all(self.branch * (Q - self.type1_extensions) >= -1e-9 * scale, axis=1)
        usable = np.all(exists, axis=1) & on_branch
        theta = np.linspace(0.0, 2 * np.pi, _FK_GRID + 1)
        pi, pj = np.array(PAIRS).T

        def point(n, i, th):  # X(theta) on ellipse i of query n
            e, c = axis[n, i], center[n, i]
            perp = np.stack([-e[..., 1], e[..., 0]], axis=-1)
            return c + (a[n, i] * np.cos(th))[..., None] * e + (b[n, i] * np.sin(th))[..., None] * perp

        def other(n, j, X):  # implicit function of ellipse j at X
            return np.linalg.norm(X - self.pulleys[j, 0], axis=-1) + np.linalg.norm(X - self.pulleys[j, 1], axis=-1) - sigma[n, j]

        nn, kk = np.nonzero(np.broadcast_to(usable[:, None], (N, 3)))
        ii, jj = pi[kk], pj[kk]
        F = other(nn[:, None], jj[:, None], point(nn[:, None], ii[:, None], theta[None, :]))  # (M, G+1)
        cross = (F[:, :-1] == 0) | (F[:, :-1] * F[:, 1:] < 0)
        m, k = np.nonzero(cross)
        n, i, j = nn[m], ii[m], jj[m]
        lo, hi = theta[k], theta[k + 1]
        f_lo = F[m, k]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            f_mid = other(n, j, point(n, i, mid))
            left = np.sign(f_mid) == np.sign(f_lo)
            lo, f_lo = np.where(left, mid, lo), np.where(left, f_mid, f_lo)
            hi = np.where(left, hi, mid)
        X = point(n, i, 0.5 * (lo + hi))
        X, resid = self._polish(X, sigma[n])
        ok = (resid <= 1e-9 * scale) & self.footprint.contains(X)
        out = []
        for q in range(N):
            pts = X[ok & (n == q)]
            out.append(unique_rows(pts, 1e-7 * scale) if usable[q] else np.empty((0, 2)))
        return out

    def _polish(self, X: np.ndarray, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gauss-Newton on |PA_i1| + |PA_i2| = sigma_i, i = 1..3 (Jacobian J_x); (X, max residual)."""
        if X.shape[0] == 0:
            return X, np.empty(0)
        with np.errstate(divide="ignore", invalid="ignore"):
            for _ in range(8):
                u, lengths = self._pulls(X)
                r = lengths.sum(axis=2) - sigma
                step, D = linalg.solve(np.einsum("nki,nkj->nij", u, u), np.einsum("nki,nk->ni", u, r))
                good = np.all(np.isfinite(step), axis=1) & (D != 0)
                X = np.where(good[:, None], X - step, X)
            _, lengths = self._pulls(X)
            resid = np.abs(lengths.sum(axis=2) - sigma).max(axis=1)
        return X, np.where(np.isfinite(resid), resid, np.inf)

    # ----------------------------------------------------------------- statics and dynamics (2.13)-(2.16)
    def _tensions(self, u: np.ndarray, F: np.ndarray, floor: float | None = None):
        """t with J_x^T t = F (W t + F = 0 for W = -J_x^T) in [min_tension, max_tension] by the
        configured distribution, and whether it exists (else the method's unbounded solution,
        reported infeasible)."""
        return self._distribute(u.transpose(0, 2, 1), F, floor)

    def _structure(self, P: np.ndarray) -> np.ndarray:
        """W = -J_x^T: loop i pulls P with -t_i u_i (2.19), W t + f_ext = 0."""
        return -self._pulls(P)[0].transpose(0, 2, 1)

    def _geometric(self, P: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Both spans P A_i1, P A_i2 of loop i carry t_i."""
        return Spans.from_points(self.anchors, P).stiffness(np.repeat(t, 2, axis=1))

    def _pull_stiffness(self, P: np.ndarray) -> np.ndarray:
        """Stiffness of each loop with its slider held: EA/L_i (a loop stretches as a whole, its
        pulleys let the cable slide round them) in series with the position servo seen through the
        slider, servo_kp / c_i^2 (the loop's length changes by c_i d rho, Eq. 2.4)."""
        _, _, _, c = self._state(P)
        k_loop = float(self.config["cable_stiffness"]) / self.loop_lengths
        with np.errstate(divide="ignore"):
            k_servo = float(self.config["servo_kp"]) / c**2
        return 1.0 / (1.0 / k_loop + 1.0 / k_servo)

    def _statics(self, P, F, floor=None):
        """J_x^T t = f_ext (2.16 with f_B = -c t): loop tensions t, slider forces f_B = -t c."""
        rho, u, _, c = self._state(P)
        dist = self._tensions(u, F, floor)
        return dist.tensions, -c * dist.tensions, None, dist.feasible, (rho, None)

    def extension_rates(self, p: Any, v: Any, a: Any) -> tuple[np.ndarray, np.ndarray]:
        """(rho_dot, rho_ddot) along a trajectory (p, p_dot, p_ddot), from (2.2) differentiated
        once (2.4: c rho_dot = u^T p_dot) and twice:
        c rho_ddot = p_dot^T (sum_j (I - u_ij u_ij^T)/|PA_ij|) p_dot + u^T p_ddot + g'' rho_dot^2,
        with g'' = sum_j (1 - (s^T v_ij)^2)/|A_ij B_i|."""
        P, single = self._poses(p)
        V = broadcast_rows(v, P.shape[0], self.dof, "v")
        A = broadcast_rows(a, P.shape[0], self.dof, "a")
        rd, rdd = self._rates(P, V, A)
        return unbatch(rd, single), unbatch(rdd, single)

    def _rates(self, P: np.ndarray, V: np.ndarray, A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rho, u, lengths, c = self._state(P)
        sp = Spans.from_points(self.anchors, P)
        uv = -np.einsum("nkd,nd->nk", sp.unit, V).reshape(-1, 3, 2)
        curv = ((np.einsum("nd,nd->n", V, V)[:, None, None] - uv**2) / lengths).sum(axis=2)
        d, _, _ = self._slider_side(rho)
        B = self.guide_origins + rho[..., None] * self.guide_directions
        sv = _dot(self.pulleys[None] - B[:, :, None, :], self.guide_directions[None, :, None, :]) / d
        gpp = ((1 - sv**2) / d).sum(axis=2)
        with np.errstate(divide="ignore", invalid="ignore"):
            rd = _dot(u, V[:, None, :]) / c
            rdd = (curv + _dot(u, A[:, None, :]) + gpp * rd**2) / c
        return rd, rdd

    def _dynamics(self, P, V, A, F, floor=None):
        """m_p p_ddot = -J_x^T t + f_ext for P; each slider m_m rho_ddot = f_B + c t."""
        rho, u, _, c = self._state(P)
        _, rdd = self._rates(P, V, A)
        dist = self._tensions(u, F - self.end_effector_mass * A, floor)
        return dist.tensions, -c * dist.tensions + self.actuator_mass * rdd, None, dist.feasible, (rho, None)

    # ----------------------------------------------------------------- force sets (2.17)-(2.18)
    def _force_box(self, P, f_min, f_max):
        """Forces the loops exert on P, -sum_i t_i u_i, with f_min <= t_i <= f_max (the cable
        rating ``max_tension`` when f_max is None)."""
        u, _ = self._pulls(P)
        top = float(self.config["max_tension"]) if f_max is None else f_max
        N = P.shape[0]
        return np.zeros((N, 2)), -u.transpose(0, 2, 1), np.full((N, 3), f_min), np.full((N, 3), top)

    def force_set(self, p: Any, f_min: float = 0.0, f_max: float | None = None, *, actuator_bounds: bool = False) -> Zonotopes:
        """Zonotopes of the forces the loops exert on P. Bounds are on the loop tensions, or with
        ``actuator_bounds`` on the slider forces f_B (f_max None: ``max_actuator_force``); the
        latter is -A of Eq. (2.18), since A collects the external forces f_p = W f_B balanced."""
        if not actuator_bounds:
            return super().force_set(p, f_min, f_max)
        f_min = finite_scalar(f_min, "f_min", minimum=0.0)
        top = float(self.config["max_actuator_force"]) if f_max is None else finite_scalar(f_max, "f_max")
        if top < f_min:
            raise InputError(f"f_max ({top}) must be >= f_min ({f_min})")
        return self._slider_zonotopes(p, f_min, top, sign=-1.0)

    def slider_force_set(self, p: Any, f_min: Any, f_max: Any) -> Zonotopes:
        """The available force set A of Eq. (2.18) exactly: {f_p = W f_B : f_Bmin <= f_B <= f_Bmax},
        W = -J_x^T J_rho^-T (2.17); f_min, f_max scalars or per-slider (3,) bounds. A holds the
        external forces the sliders balance; the loops exert -f_p on P."""
        lo = np.broadcast_to(_bounds(f_min, "f_min"), (3,))
        hi = np.broadcast_to(_bounds(f_max, "f_max"), (3,))
        if np.any(hi < lo):
            raise InputError(f"f_max {hi.tolist()} must be >= f_min {lo.tolist()} componentwise")
        return self._slider_zonotopes(p, lo, hi)

    def _slider_zonotopes(self, p: Any, lo: Any, hi: Any, sign: float = 1.0) -> Zonotopes:
        """sign * W f_B over the box of slider forces; W = -(J_rho^-1 J_x)^T (2.17)."""
        P, _ = self._poses(p)
        _, u, _, c = self._state(P)
        with np.errstate(divide="ignore", invalid="ignore"):
            J = require_finite(u / c[..., None], f"{self.name} J_rho^-1 J_x (type-1 singular?)")
        W = -sign * J.transpose(0, 2, 1)
        N = P.shape[0]
        return Zonotopes.from_box(np.zeros((N, 2)), W, np.broadcast_to(lo, (N, 3)), np.broadcast_to(hi, (N, 3)))

    # ----------------------------------------------------------------- workspace (Sec. 2.8)
    def pull_directions(self, p: Any) -> np.ndarray:
        """u_i = u_i1 + u_i2 (Eq. 2.19), (..., 3, 2): loop i pulls P along -u_i."""
        P, single = self._poses(p)
        return unbatch(self._pulls(P)[0], single)

    def force_closure(self, p: Any) -> np.ndarray | bool:
        """Whether the pull directions positively span the plane at p (Sec. 2.8): the left sides of
        (2.10), (2.11), (2.12) have the strict sign pattern (+, -, +) or (-, +, -). Poses outside
        the footprint are not force-closed."""
        P, single = as_batch(p, self.dof, "p")
        out = np.zeros(P.shape[0], dtype=bool)
        inside = self.footprint.contains(P)
        if np.any(inside):
            out[inside] = self._closed(self._pulls(P[inside])[0])
        return bool(out[0]) if single else out

    def closure_boundary(self, p: Any) -> np.ndarray:
        """The left side of Eq. (2.20) for (i, j) = (1,2), (1,3), (2,3), (..., 3), at any point of
        the plane: sqrt(A_i1 A_i2 A_j1 A_j2) times det[u_i^T; u_j^T], so its zero set is the union
        of the force-closure boundary curves and the segments A_i1A_i2 (Fig. 2.7)."""
        P, single = as_batch(p, self.dof, "p")
        x, y = P[:, 0], P[:, 1]
        A = self.pulleys
        sq = np.sqrt((x[:, None, None] - A[None, :, :, 0]) ** 2 + (y[:, None, None] - A[None, :, :, 1]) ** 2)  # sqrt(A_ik)

        def bracket(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            return (a[1] - b[1]) * x + (b[0] - a[0]) * y + a[0] * b[1] - b[0] * a[1]

        cols = []
        for i, j in PAIRS:
            cols.append(sq[:, i, 1] * sq[:, j, 1] * bracket(A[i, 0], A[j, 0])
                        + sq[:, i, 1] * sq[:, j, 0] * bracket(A[i, 0], A[j, 1])
                        + sq[:, i, 0] * sq[:, j, 1] * bracket(A[i, 1], A[j, 0])
                        + sq[:, i, 0] * sq[:, j, 0] * bracket(A[i, 1], A[j, 1]))
        return unbatch(np.stack(cols, axis=1), single)

    def reachable(self, p: Any) -> np.ndarray | bool:
        """Whether every loop closes at p with its slider on the home branch (IK 2.3 has a root)."""
        P, single = as_batch(p, self.dof, "p")
        out = np.zeros(P.shape[0], dtype=bool)
        inside = self.footprint.contains(P)
        if np.any(inside):
            out[inside] = self._reachable(P[inside])
        return bool(out[0]) if single else out

    def _reachable(self, P: np.ndarray) -> np.ndarray:
        return np.all(self._reach(self._pulls(P)[1]) >= -1e-12 * self.footprint.scale, axis=1)

    def _default_travel(self) -> np.ndarray:
        """rho over the reachable part of the footprint, sampled and widened 2 % (base class)."""
        P = self._footprint_samples()
        return self._sampled_range(self._ik(P[self._reachable(P)])[0])

    def _in_workspace(self, P, corners, f_min):
        """The feasibility rule where every loop closes (Eq. 2.3 has a root on the slider's
        branch; elsewhere the pose is not in the workspace). Unloaded with a zero floor, t = 0
        would satisfy the rule anywhere, so the floor is read as f_min -> 0+, the thesis's
        workspace of Sec. 2.8: the rule and strict force closure."""
        ok = self._reachable(P)
        if np.any(ok):
            ok[ok] = super()._in_workspace(P[ok], corners, f_min)
        F = corners + self.end_effector_mass * self.gravity_vector
        if f_min == 0 and not np.any(F):
            ok &= self._closed(self._pulls(P)[0])
        return ok


def _bounds(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape not in ((), (3,)):
        raise InputError(f"{name} must be a number or 3 per-slider values, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite, got {value!r}")
    return arr


def outward_guides(pulleys: Any, home: Any) -> tuple[np.ndarray, np.ndarray]:
    """Guides through the midpoints R_i of the pulley pairs A_i1A_i2, with s_i their unit normal
    pointing away from ``home`` (s_i perpendicular to A_i1A_i2 avoids type-1 singularities, Sec. 2.5)."""
    pulleys, home = np.asarray(pulleys, dtype=float), np.asarray(home, dtype=float)
    mid = pulleys.mean(axis=1)
    e = pulleys[:, 1] - pulleys[:, 0]
    n = np.stack([e[:, 1], -e[:, 0]], axis=1)
    n /= np.linalg.norm(n, axis=1)[:, None]
    n *= np.sign(_dot(n, mid - home))[:, None]
    return mid, n


def two_mode_geometry() -> tuple[dict[str, Any], np.ndarray, np.ndarray]:
    """A variant of the shipped layout with two assembly modes (Fig. 2.5c): loop 1 is symmetric
    about x = 0 and loops 2, 3 are mirror images whose top pulleys make
    |P1A_21| + |P1A_22| = |P2A_21| + |P2A_22| for P2 the mirror of P1 = (-0.05, 0.15), so the three
    ellipses through P1 also meet at P2. Returns (config ``geometry`` values, P1, P2)."""
    from scipy.optimize import brentq
    P1, P2 = np.array([-0.05, 0.15]), np.array([0.05, 0.15])

    def h(a: np.ndarray) -> float:
        return float(np.linalg.norm(a - P1) - np.linalg.norm(a - P2))
    A21 = np.array([0.285, -0.147])
    x = brentq(lambda x: h(A21) + h(np.array([x, 0.32])), -0.3, 0.0, xtol=1e-15)
    A22 = np.array([x, 0.32])
    mirror = np.array([-1.0, 1.0])
    pulleys = np.array([[[-0.27, -0.173], [0.27, -0.173]], [A21, A22], [A22 * mirror, A21 * mirror]])
    R, s = outward_guides(pulleys, np.zeros(2))
    geometry = {"pulleys": pulleys.tolist(), "guide_origins": R.tolist(), "guide_directions": s.tolist(),
                "home": [0.0, 0.0], "home_extensions": [0.5, 0.5, 0.5]}
    return geometry, P1, P2
