"""Equations exactly as the thesis prints them, for the report's table of thesis numbers.

Most are the printed forms that ``../shared/docs/thesis-notes.md`` shows to be wrong: they are
here only so that the report can set the printed value beside the corrected one, and the
project's models never use them (the corrected forms are in :mod:`cableloop_sim.closed_forms`).
The few marked "correct as printed" are right but not (yet) in ``closed_forms``."""
from __future__ import annotations

import math

S2, S3, S5 = math.sqrt(2.0), math.sqrt(3.0), math.sqrt(5.0)


def eq3_45_fb2(f_o: float, k: float, r: float) -> float:
    """(3.45) as printed: f_b2 = (2 - sqrt2)/4 f_o - (sqrt2 - 1)/4 k r (twice the true limit)."""
    return (2 - S2) / 4 * f_o - (S2 - 1) / 4 * k * r


def eq3_47_fa1_max(f_o: float, k: float, r: float) -> float:
    """(3.47) middle member as printed: 1/2 (f_o + k delta_max), delta_max = (2 - sqrt2)/2 r."""
    return 0.5 * (f_o + k * (2 - S2) / 2 * r)


def eq3_74_q(x: float, rho: float, r: float = 1.0) -> float:
    """(3.74) as printed: q = (1 - 2 sqrt2 rho) sqrt(x^2 + r^2 - x) / (2 sqrt2 x (sqrt(x^2 + r^2) - r))."""
    return (1 - 2 * S2 * rho) * math.sqrt(x * x + r * r - x) / (2 * S2 * x * (math.sqrt(x * x + r * r) - r))


def eq4_32_qs(x: float) -> float:
    """(4.32) as printed: q_s = sqrt(x^2 + 1 + 2x) / (x (1 - sqrt(x^2 + 1)))."""
    return math.sqrt(x * x + 1 + 2 * x) / (x * (1 - math.sqrt(x * x + 1)))


def eq4_41_qf(z: float, a: float = 1.0) -> float:
    """(4.41) as printed: q_f = -a/(2 sqrt(a^2 + z^2)) (negative: a sign typo)."""
    return -a / (2 * math.sqrt(a * a + z * z))


def eq6_26_omega_max(f_o: float, m_p: float, r: float, k: float) -> float:
    """(6.26) as printed, with '4 sqrt5' read as 4 times sqrt5 (it contradicts 6.22 at d = 0)."""
    d = k * r / f_o
    return math.sqrt(f_o / (m_p * r)) * math.sqrt(2 + d / 2 * (1 + S5 - 2 * S2)) / (4 * S5)


def eq6_28_fm_max(f_o: float, m_p: float, m_m: float, k: float, r: float) -> float:
    """(6.28) as printed: f_m,max = ((4 + d(1 + sqrt5 - 2 sqrt2))/5) m_m f_o/m_p."""
    d = k * r / f_o
    return (4 + d * (1 + S5 - 2 * S2)) / 5 * m_m * f_o / m_p


def eq6_43_omega_max(f_o: float, m_p: float, a: float, k: float) -> float:
    """(6.43) as printed: sqrt(f_o/(m_p a)) [3 sqrt2/2 + (rho/4)(3 + sqrt3 - 3 sqrt2)], bracket outside the root."""
    rho = k * a / f_o
    return math.sqrt(f_o / (m_p * a)) * (3 * S2 / 2 + rho / 4 * (3 + S3 - 3 * S2))


def spatial_centre_s(f_o: float, m_p: float, a: float) -> float:
    """Sec. 6.5.2 as printed: s_io = a f_o/m_p (dimensionally wrong)."""
    return a * f_o / m_p


def eq5_3_edge_factor(f_min: float, f_max: float) -> float:
    """(5.3)-(5.6) as printed: the edge factor (f_min + f_max)."""
    return f_min + f_max


def eq6_28_corrected_fm_max(f_o: float, m_p: float, m_m: float, k: float, r: float) -> float:
    """The notes' reading of (6.28) from (6.2), (6.11), (6.13): max |f_m1| =
    (f_o/2)(1 + d c/4) + ((4 + d c)/10) m_m f_o/m_p, c = 1 + sqrt5 - 2 sqrt2."""
    d = k * r / f_o
    c = 1 + S5 - 2 * S2
    return f_o / 2 * (1 + d * c / 4) + (4 + d * c) / 10 * m_m * f_o / m_p


def eq6_54_fm1_max(f_o: float, m_p: float, m_m: float, a: float, lam: float, k: float) -> float:
    """f_m1,max after (6.54), correct as printed: (1/2 + m_m/(2 m_p)) f_o + (m_m lam/(m_p sqrt(1 + lam^2))) f_o
    [1 + (rho/2)(sqrt(1 + lam^2) - 1)], rho = k a/f_o."""
    rho = k * a / f_o
    s = math.sqrt(1 + lam * lam)
    return (0.5 + m_m / (2 * m_p)) * f_o + m_m * lam / (m_p * s) * f_o * (1 + rho / 2 * (s - 1))


def eq6_45_threshold(x: float, a: float = 1.0) -> float:
    """(6.45): f_ai = f_bi (i = 2, 3) stay positive on the x axis while k a/f_o > 2/(1 - sqrt(1 + (x/a)^2))
    (correct as printed; the text rounds it to 'about -13' at x = a/sqrt3)."""
    return 2 / (1 - math.sqrt(1 + (x / a) ** 2))
