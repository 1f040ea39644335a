"""The thesis's closed-form results, as printed where they are right and corrected where
../shared/docs/thesis-notes.md (and this project's tests) show they are not.

These are independent of the general numerical model in ``families/``: the tests compare the
two, and ``cableloop report`` prints them side by side. Symbols are the chapter's own (they are
reused with different meanings between chapters; see each docstring).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

SQRT2, SQRT3, SQRT5 = np.sqrt(2.0), np.sqrt(3.0), np.sqrt(5.0)


# ---------------------------------------------------------------- chapter 3 (planar, square r)
def eq3_20_boundary_x(x_b2: float = 1.0, y_b2: float = 1.0) -> float:
    """Non-symmetric mechanism, zero force: the workspace boundary on y = 0 (root of Eq. 3.20's
    geometric factor), independent of f_o and k: -0.6446 for the unit square."""
    def g(x: float) -> float:
        return (x + x_b2) * np.hypot(x_b2 - x, y_b2) + x * np.hypot(x_b2 + x, y_b2)
    return float(brentq(g, -x_b2 + 1e-12, 0.0, xtol=1e-15))


#: Eq. (3.46): the symmetric mechanism reaches the pulleys of the other loop iff kr/f_o <= sqrt(2).
EQ3_46_CORNER_LIMIT = float(SQRT2)


def eq3_45_corner_fb2(f_o: float, k: float, r: float) -> float:
    """f_b2 at P -> A2 along the diagonal, f_e = 0. The thesis prints
    (2 - sqrt2)/4 f_o - (sqrt2 - 1)/4 k r (3.45); the limit is half of that (its zero, 3.46, agrees)."""
    return (2 - SQRT2) / 8 * f_o - (SQRT2 - 1) / 8 * k * r


def eq3_70_rho(x_lim: float) -> float:
    """Square, k = 0, force rho f_o (1, -1) on y = -x: the external-force ratio that puts the f_b1
    boundary at x_lim (Eq. 3.70)."""
    s = np.sqrt(x_lim**2 + 1.0)
    return float((s - x_lim) / (2 * SQRT2 * s))


def eq3_70_x_lim(rho: float, r: float = 1.0) -> float:
    """Inverse of (3.70) (also the root of A.13): x_lim = r c/sqrt(1 - c^2), c = 1 - 2 sqrt2 rho."""
    c = 1.0 - 2.0 * SQRT2 * rho
    return float(r * c / np.sqrt(1.0 - c * c))


def eqA_13_root(k_fe: float, x_b2: float = 1.0) -> float:
    """Root of (A.13) 2 sqrt2 k_fe sqrt(x^2 + x_b2^2) - sqrt(x^2 + x_b2^2) + x = 0 (f_a2 on y = x, f_b1 on y = -x)."""
    return eq3_70_x_lim(k_fe, x_b2)


def eqA_14_root(k_fe: float, x_b2: float = 1.0) -> float:
    """Root of (A.14), the same with '- x' (f_b2 on y = x, f_a1 on y = -x): the mirror of A.13."""
    return -eq3_70_x_lim(k_fe, x_b2)


def eq3_74_q(x_lim: float, rho: float, r: float = 1.0) -> float:
    """k/f_o that puts the diagonal boundary at x_lim under a force rho f_o (1, -1), corrected from
    the printed (3.74) through (A.16): q = sqrt2[(1 - 2 sqrt2 rho) sqrt(x^2 + r^2) - x] /
    [x (sqrt(x^2 + r^2) - r)]."""
    s = np.sqrt(x_lim**2 + r**2)
    return float(SQRT2 * ((1 - 2 * SQRT2 * rho) * s - x_lim) / (x_lim * (s - r)))


# ---------------------------------------------------------------- chapter 4 (spatial, circumradius a)
def eq4_23_x_lim(a: float = 1.0) -> float:
    """Preload only, zero force: the boundary on the x axis, x_lim = -a/sqrt3 (from Eq. 4.23)."""
    return float(-a / SQRT3)


def eq4_32_qs(x_lim: float) -> float:
    """a = 1, zero force: the q_s = k/f_o whose x-axis boundary is x_lim, (4.32) read with the
    numerator sqrt(x^2 + 1) + 2x."""
    s = np.sqrt(x_lim**2 + 1.0)
    return float((s + 2 * x_lim) / (x_lim * (1 - s)))


def eq4_39_qf(x_lim: float) -> float:
    """k = 0, a = 1, force box q_f f_o: q_f = x_lim/sqrt(x_lim^2 + 1) + 1/2 (Eq. 4.39)."""
    return float(x_lim / np.sqrt(x_lim**2 + 1.0) + 0.5)


def eq4_39_x_lim(q_f: float, a: float = 1.0) -> float:
    """Inverse of (4.39): x_lim = -a (1/2 - q_f)/sqrt(1 - (1/2 - q_f)^2)."""
    c = 0.5 - q_f
    return float(-a * c / np.sqrt(1 - c * c))


def eq4_45_qs(x_lim: float, q_f: float) -> float:
    """Force and stiffness, a = 1: q_s = [(1 - 2 q_f) sqrt(x^2 + 1) + 2x] / [x (1 - sqrt(x^2 + 1))]
    (Eq. 4.45, read with the numerator corrected as 4.32)."""
    s = np.sqrt(x_lim**2 + 1.0)
    return float(((1 - 2 * q_f) * s + 2 * x_lim) / (x_lim * (1 - s)))


# ---------------------------------------------------------------- chapter 5
#: Sec. 5.2 parameters (r = a = 1, f_o = 2, k = 0, f_min = 0, f_max = 1): r_f at the centre.
SEC5_2_CENTRE_RF = 1.0


# ---------------------------------------------------------------- chapter 6 (omega_max, Sec. 6.4)
def eq6_22_omega_max(f_o: float, m_p: float, r: float) -> float:
    """Planar, along x (edge normal), k = 0: omega_max = sqrt(2 f_o/(sqrt5 m_p r)) (Eq. 6.22)."""
    return float(np.sqrt(2 * f_o / (SQRT5 * m_p * r)))


def eq6_26_omega_max(f_o: float, m_p: float, r: float, k: float) -> float:
    """Planar, along x, with stiffness (d = k r/f_o): from (6.25), omega_max =
    sqrt(f_o/(m_p r)) sqrt(2 + (d/2)(1 + sqrt5 - 2 sqrt2)) / 5^(1/4) (the printed '4 sqrt5' is a
    fourth root)."""
    d = k * r / f_o
    return float(np.sqrt(f_o / (m_p * r)) * np.sqrt(2 + d / 2 * (1 + SQRT5 - 2 * SQRT2)) / 5**0.25)


def eq6_36_omega_max(f_o: float, m_p: float, r: float, k: float = 0.0) -> float:
    """Planar, along the diagonal x = y with amplitude r (p = (sqrt2/2) r sin(wt) (1, 1)):
    omega_max = sqrt((f_o/(m_p r)) [(1/2 + 1/(2 sqrt3)) + (d/4)(1 - sqrt(2/3))]) (Eq. 6.36)."""
    d = k * r / f_o
    return float(np.sqrt(f_o / (m_p * r) * ((0.5 + 1 / (2 * SQRT3)) + d / 4 * (1 - np.sqrt(2 / 3)))))


def eq6_43_omega_max(f_o: float, m_p: float, a: float, k: float = 0.0) -> float:
    """Spatial, along x = y = z with amplitude a/sqrt3 (p = (a/3) sin(wt)(1, 1, 1)), rho = k a/f_o:
    from (6.42), omega_max = sqrt((f_o/(m_p a)) [3 sqrt2/2 + (rho/4)(3 + sqrt3 - 3 sqrt2)])
    (the printed 6.43 leaves the bracket outside the root)."""
    rho = k * a / f_o
    return float(np.sqrt(f_o / (m_p * a) * (3 * SQRT2 / 2 + rho / 4 * (3 + SQRT3 - 3 * SQRT2))))


def eq6_54_omega_max(f_o: float, m_p: float, a: float, lam: float, k: float = 0.0) -> float:
    """Spatial, along x towards a vertex, p = lam a sin(wt) e_x, rho = k a/f_o (valid for
    0 < lam < sqrt3/3 and rho <= 0): Eq. (6.54)."""
    rho = k * a / f_o
    s = np.sqrt(1 + lam**2)
    return float(np.sqrt(f_o / (m_p * a)) * np.sqrt((s + 2 * lam + rho * lam * (s - 1)) / (2 * lam * s)))


def eq6_58_omega2(f_o: float, m_p: float, r: float) -> float:
    """Planar square, centre, frozen tensions f_o/4: s_o = f_o/(2 sqrt2 m_p r) (Eq. 6.58), read
    as omega^2 of the consistent model m_p dp_ddot = G dp."""
    return float(f_o / (2 * SQRT2 * m_p * r))


def eq6_spatial_centre_omega2(f_o: float, m_p: float, a: float) -> float:
    """Spatial, centre: G = -(f_o/a) I, so omega^2 = f_o/(a m_p) (the printed 'a f_o/m_p' is
    dimensionally wrong; the two agree only for a = 1)."""
    return float(f_o / (a * m_p))
