"""The report's table: each number the thesis prints beside the project's value for it.

Every project value is computed here, live, from the library's numerical models (statics,
workspace searches, force sets, the slack search, eigenanalysis, the compliant chain); the
thesis column is the printed number, or the printed equation evaluated at the same point. Where
the printed equation is wrong, the row carries the corrected reading of thesis-notes.md and its
value, and is marked a known thesis error when the project agrees with the corrected reading.
Each row names the tests that check it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from scipy.optimize import brentq

from .. import closed_forms as cf
from ..analysis import boundary_along
from ..analysis.cables import cable_boundary_along
from ..families.decoupled import axis_stiffness
from ..families.decoupled_dynamics import THESIS_OMEGA, ChainParameters, CompliantAxis
from ..families.three_loop import quadratic_coefficients
from . import printed
from .core import THESIS_UNIT
from .mechanisms import load_any
from .progress import Progress, silent

S2, S3 = math.sqrt(2.0), math.sqrt(3.0)
AGREE, KNOWN, AMBIGUOUS = "agree", "known thesis error", "thesis parameters ambiguous"


@dataclass
class Row:
    """One thesis number. ``thesis`` is the printed value (None: the printed equation has no
    solution there), ``project`` the project's, ``corrected`` the corrected reading's value where
    the print is wrong; ``declared`` what the row is expected to be (``status`` is computed)."""

    key: str
    ref: str
    quantity: str
    thesis: float | None
    thesis_text: str
    project: float
    tol: float
    declared: str
    how: str
    tests: tuple[str, ...]
    corrected: float | None = None
    corrected_text: str = ""
    assumptions: str = ""
    beside: str = ""  # another value shown beside the project's (e.g. a physically meaningful variant)

    @property
    def difference(self) -> float:
        return math.nan if self.thesis is None else self.project - self.thesis

    @property
    def status(self) -> str:
        if self.declared == AMBIGUOUS:
            return AMBIGUOUS if math.isfinite(self.project) else "not computed"
        if self.thesis is not None and abs(self.project - self.thesis) <= self.tol:
            return AGREE
        if self.corrected is not None and abs(self.project - self.corrected) <= self.tol:
            return KNOWN
        return "DISAGREES"

    @property
    def ok(self) -> bool:
        return self.status == self.declared

    def as_dict(self) -> dict[str, Any]:
        return {"key": self.key, "ref": self.ref, "quantity": self.quantity, "thesis": self.thesis,
                "thesis_text": self.thesis_text, "project": self.project, "difference": self.difference,
                "tolerance": self.tol, "status": self.status, "declared": self.declared,
                "corrected": self.corrected, "corrected_reading": self.corrected_text, "how": self.how,
                "tests": list(self.tests), "assumptions": self.assumptions, "beside": self.beside}


ROWS: list[Callable[[], list[Row]]] = []


def row(fn: Callable[[], list[Row] | Row]) -> Callable[[], list[Row]]:
    def wrapped() -> list[Row]:
        out = fn()
        return out if isinstance(out, list) else [out]
    wrapped.__name__ = fn.__name__
    ROWS.append(wrapped)
    return wrapped


def planar(name: str = "planar_symmetric", **kw: Any) -> Any:
    return load_any(name, **{**THESIS_UNIT[name], **kw})


def spatial(**kw: Any) -> Any:
    return load_any("spatial_symmetric", **{**THESIS_UNIT["spatial_symmetric"], **kw})


def bisect(pred: Callable[[float], bool], lo: float, hi: float, tol: float = 1e-10) -> float:
    """The largest x in [lo, hi] with pred(x) True, for pred True at lo and False at hi."""
    for _ in range(200):
        if hi - lo <= tol:
            break
        mid = 0.5 * (lo + hi)
        if pred(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


T_SL = "tests/test_spring_loaded.py::"
T_DY = "tests/test_dynamics.py::"
T_FS = "tests/test_force_sets.py::"
T_TL = "tests/test_three_loop.py::"
T_DC = "tests/test_decoupled.py::"
T_RP = "tests/report/test_report_extras.py::"
CORNER = np.array([-1.0, -1.0]) * (1 - 1e-9)  # P -> A2 along the diagonal


# ----------------------------------------------------------------------------- chapter 2
@row
def eq2_3() -> Row:
    A1, A2, R = np.array([-6.0, 0.0]), np.array([-3.0, 5.0]), np.array([-9.0, 5.0])
    s = np.array([-1.0, -0.3]) / math.hypot(1.0, 0.3)
    B = R + 2.7 * s
    l = float(np.linalg.norm(A1 - B) + np.linalg.norm(A2 - B))
    proj = np.roots(quadratic_coefficients(A1, A2, R, s, l))
    pr = np.roots(quadratic_coefficients(A1, A2, R, s, l, printed=True))
    return Row("eq2_3", "Eq. 2.3 (C_2)", "slider extension rho from the IK quadratic, test vector with rho = 2.7 m",
               float(pr[np.argmax(pr.real)].real), "root 1.233 of the printed C_2 (other root -22.85)",
               float(proj[np.argmin(np.abs(proj - 2.7))].real), 1e-9, KNOWN,
               "positive root of the library's (2.3) for A1 = (-6, 0), A2 = (-3, 5), R = (-9, 5), s ~ (-1, -0.3), "
               "l from the loop closure (2.2) at rho = 2.7", (T_TL + "test_2_3_corrected_C2_gives_the_notes_roots_and_the_printed_one_does_not",),
               2.7, "C_2 = 4[2 l^2 (r_R^T s - r_A1^T s) - (r_A2^T s - r_A1^T s) E]: the inner factor 4 is a typo")


# ----------------------------------------------------------------------------- chapter 3
@row
def eq3_20() -> Row:
    mech = planar("planar_nonsymmetric")
    x = -boundary_along(mech, [-1.0, 0.0])
    return Row("eq3_20", "Eq. 3.20", "non-symmetric mechanism, f_e = 0: workspace boundary on y = 0 (x, m; r = 1)",
               -0.6446, "-0.6446", x, 5e-5, AGREE, "boundary_along(-x) of planar_nonsymmetric, k = 0",
               (T_SL + "test_eq3_20_boundary_point_is_independent_of_the_spring",))


@row
def eq3_29() -> Row:
    d = float(planar().inverse_kinematics(CORNER).springs[0])
    return Row("eq3_29", "Eq. 3.29", "largest spring deformation delta_1,max / r (P at A2)", (2 - S2) / 2,
               "(2 - sqrt2)/2 r", d, 1e-8, AGREE, "inverse_kinematics at P -> A2",
               (T_SL + "test_eq3_29_largest_spring_deformation_at_the_other_loops_pulley",))


@row
def eq3_46() -> Row:
    ok = lambda d: bool(planar(stiffness=d).statics(CORNER).feasible)  # noqa: E731
    d = bisect(ok, 0.0, 3.0)
    return Row("eq3_46", "Eq. 3.46", "largest kr/f_o with the pulleys of the other loop in the workspace", S2, "sqrt2",
               d, 1e-6, AGREE, "bisection on k of statics feasibility at P -> A2",
               (T_SL + "test_eq3_46_corner_condition_kr_over_fo_at_most_sqrt2",))


@row
def eq3_45() -> Row:
    fb2 = float(planar().statics(CORNER).tensions[3])
    return Row("eq3_45", "Eq. 3.45", "f_b2 at P -> A2, k = 0, f_o = 1 N (N)", printed.eq3_45_fb2(1.0, 0.0, 1.0),
               "(2 - sqrt2)/4 f_o - (sqrt2 - 1)/4 kr", fb2, 1e-6, KNOWN, "statics at P -> A2 along the diagonal",
               (T_SL + "test_eq3_46_corner_condition_kr_over_fo_at_most_sqrt2",), cf.eq3_45_corner_fb2(1.0, 0.0, 1.0),
               "(2 - sqrt2)/8 f_o - (sqrt2 - 1)/8 kr: half the print; its zero (3.46) is right")


@row
def eq3_47() -> Row:
    t = planar().statics(CORNER).tensions
    return Row("eq3_47", "Eq. 3.47", "f_a1 = f_b1 at P -> A2, k = 0, f_o = 1 N (N)", printed.eq3_47_fa1_max(1.0, 0.0, 1.0),
               "1/2 (f_o + k delta_max)", float(t[0]), 1e-6, KNOWN, "statics at P -> A2",
               (T_SL + "test_eq3_47_corner_forces_corrected",), 0.25,
               "1/4 (f_o + k delta_max) = f_o/4 + (2 - sqrt2)/8 kr (f_a1 = f_b1 = f_s1/4)")


def _rho_diag(mech: Any, rho: float, direction=(1.0, -1.0), force=(1.0, -1.0)) -> float:
    f = -rho * float(mech.config["preload"]) * np.asarray(force)
    return boundary_along(mech, list(direction), f_ext_box=np.stack([f, f])) / S2


@row
def eq3_70() -> list[Row]:
    mech = planar()
    home_ok = lambda rho: bool(mech.in_workspace(mech.home, np.stack([-rho * np.array([1.0, -1.0])] * 2)))  # noqa: E731
    rho_max = bisect(home_ok, 0.0, 1.0)
    whole = lambda rho: _rho_diag(mech, rho) >= 1 - 1e-9  # noqa: E731
    rho_0 = bisect(whole, 0.0, 0.3, tol=1e-9)
    x_02 = _rho_diag(mech, 0.2)
    tests = (T_SL + "test_eq3_70_diagonal_boundary_under_force",)
    return [
        Row("eq3_70_max", "Eq. 3.70", "largest force ratio rho with a workspace (x_lim = 0), k = 0", S2 / 4, "sqrt2/4",
            rho_max, 1e-8, AGREE, "bisection on rho of in_workspace at the centre, f_e = rho f_o (1, -1)", tests),
        Row("eq3_70_shrink", "Sec. 3.4.4.2 / Fig. 3.16", "rho above which the diagonal y = -x starts to shrink",
            (S2 - 1) / 4, "(sqrt2 - 1)/4", rho_0, 1e-7, AGREE, "bisection on rho of boundary_along(1, -1) = the corner",
            tests),
        Row("eq3_70_x", "Eq. 3.70", "x_lim / r on y = -x at rho = 0.2, k = 0", cf.eq3_70_x_lim(0.2), "Eq. 3.70 inverted",
            x_02, 1e-8, AGREE, "boundary_along(1, -1) under f_e = 0.2 f_o (1, -1)", tests),
    ]


@row
def eq3_74() -> list[Row]:
    out = []
    mech = planar(stiffness=S2)
    for rho, text in ((0.1, "0.717157"), (0.2, "0.434315")):
        x = _rho_diag(mech, rho, (1.0, 1.0), (1.0, 1.0))
        try:
            xp = brentq(lambda v: printed.eq3_74_q(v, rho) - S2, 0.05, 0.999)
        except ValueError:
            xp = None
        xc = brentq(lambda v: cf.eq3_74_q(v, rho) - S2, 0.05, 1 - 1e-12)
        out.append(Row(f"eq3_74_rho{rho}", "Eq. 3.74 (Fig. 3.19)",
                       f"diagonal boundary x_lim / r at kr/f_o = sqrt2, rho = {rho}", xp,
                       "root of the printed (3.74) at q = sqrt2", x, 1e-7, KNOWN,
                       "boundary_along(1, 1) under f_e = rho f_o (1, 1) (f_a2, A.16)",
                       (T_SL + "test_eq3_74_corrected_boundary_with_stiffness",
                        T_SL + "test_eq3_46_limit_of_the_corrected_eq3_74"), xc,
                       f"q = sqrt2[(1 - 2 sqrt2 rho) sqrt(x^2 + r^2) - x] / [x (sqrt(x^2 + r^2) - r)] (from A.16; "
                       f"coefficient sqrt2/2 not 2 sqrt2, sign flipped); at q = sqrt2, x_lim = r(1 - 2 sqrt2 rho) = {text}"))
    return out


@row
def eqA_13() -> Row:
    mech = planar()
    x = _rho_diag(mech, 0.2, (1.0, 1.0), (1.0, 1.0))
    return Row("eqA_13", "Eq. A.13", "root of (A.13) on y = x, k_fe = 0.2 (x / r)", cf.eqA_13_root(0.2),
               "root of (A.13)", x, 1e-8, AGREE, "boundary_along(1, 1) under f_e = 0.2 f_o (1, 1)",
               (T_SL + "test_eqA_13_A_14_roots_on_the_diagonals",))


# ----------------------------------------------------------------------------- chapter 4
@row
def eq4_23() -> list[Row]:
    mech = spatial()
    x = -boundary_along(mech, [-1.0, 0.0, 0.0])
    d = boundary_along(mech, [-1.0, -1.0, -1.0])
    tests = (T_SL + "test_eq4_23_axis_boundary_at_minus_a_over_sqrt3",)
    return [Row("eq4_23", "Eq. 4.23", "preload only: boundary on the negative x semi-axis (x / a)", -1 / S3,
                "-(sqrt3/3) a", x, 1e-8, AGREE, "boundary_along(-x), spatial, k = 0", tests),
            Row("eq4_24", "Eq. 4.24", "preload only: boundary distance along x = y = z (zero at x = -a/3)", 1 / S3,
                "x = -a/3, i.e. distance a/sqrt3", d, 1e-8, AGREE, "boundary_along(-1, -1, -1)", tests,
                corrected_text="the printed form of (4.24) is wrong; its zero is right")]


@row
def eq4_32() -> list[Row]:
    whole = lambda q: boundary_along(spatial(stiffness=q), [-1.0, 0.0, 0.0]) >= 1 - 1e-9  # noqa: E731
    thr = bisect(whole, -2.0, -1.0, tol=1e-9)
    x = -0.75
    at = lambda q: -boundary_along(spatial(stiffness=q), [-1.0, 0.0, 0.0]) <= x  # noqa: E731  boundary at or beyond x
    q_proj = bisect(at, -1.4, 0.0, tol=1e-10)
    try:
        q_pr = printed.eq4_32_qs(x)
    except ValueError:
        q_pr = None
    tests = (T_SL + "test_eq4_32_whole_axis_below_the_threshold",)
    return [
        Row("eq4_32_threshold", "Eq. 4.32 / Fig. 4.7", "q_s below which the whole x axis is in the workspace", -1.5,
            "q_s < -1.5 (read from Fig. 4.7)", thr, 0.05, AGREE,
            "bisection on q_s of boundary_along(-x) reaching the vertex", tests,
            cf.eq4_32_qs(-0.880597), "exact threshold min q_s(x) = -1.464435 at x = -0.8806 (the thesis rounds)"),
        Row("eq4_32_x075", "Eq. 4.32", "q_s = k/f_o putting the x-axis boundary at x = -0.75 a", q_pr,
            "printed sqrt(x^2 + 1 + 2x) / (x (1 - sqrt(x^2 + 1)))", q_proj, 1e-6, KNOWN,
            "bisection on q_s of boundary_along(-x) = 0.75", (T_SL + "test_eq4_32_stiffness_moves_the_axis_boundary",),
            cf.eq4_32_qs(x), "numerator sqrt(x^2 + 1) + 2x (the root covers the first two terms only)"),
    ]


@row
def eq4_36() -> Row:
    mech = spatial()
    qf = bisect(lambda q: bool(mech.in_workspace(mech.home, f_ext_box=q)), 0.0, 1.0)
    return Row("eq4_36", "Eq. 4.36", "largest force-box ratio q_f keeping the centre in the workspace", 0.5,
               "-f_o/2 <= f_ex <= f_o/2", qf, 1e-8, AGREE, "bisection on q_f of in_workspace at the centre",
               (T_SL + "test_eq4_36_centre_force_window",))


@row
def eq4_39() -> list[Row]:
    mech = spatial()
    out = []
    for qf in (0.1, 0.2):
        x = -boundary_along(mech, [-1.0, 0.0, 0.0], f_ext_box=qf)
        out.append(Row(f"eq4_39_qf{qf}", "Eq. 4.39 (Fig. 4.11)", f"x-axis boundary x_lim / a for q_f = {qf}, k = 0",
                       cf.eq4_39_x_lim(qf), "Eq. 4.39 inverted", x, 1e-8, AGREE,
                       "boundary_along(-x) with the force box q_f f_o", (T_SL + "test_eq4_39_force_box_moves_the_axis_boundary",)))
    return out


@row
def eq4_41() -> Row:
    mech = spatial()
    z = cable_boundary_along(mech, [0.0, 0.0, 1.0], "b1", f_ext_box=0.4)
    try:
        zp = brentq(lambda v: printed.eq4_41_qf(v) - 0.4, 0.0, 10.0)
    except ValueError:
        zp = None
    return Row("eq4_41", "Eq. 4.41 (Fig. 4.10)", "f_b1 boundary on the z axis, z_lim / a, for q_f = 0.4", zp,
               "printed q_f = -a/(2 sqrt(a^2 + z^2)): no z for q_f > 0", z, 1e-8, KNOWN,
               "zero of the worst-case f_b1 along +z (cable_boundary_along)", (T_RP + "test_eq4_41_z_axis_boundary_sign",),
               math.sqrt(1 / (4 * 0.4**2) - 1), "q_f = +a/(2 sqrt(a^2 + z^2)) (f_ex = -q_f f_o): |z_lim| = a sqrt(1/(4 q_f^2) - 1)")


@row
def eq4_45() -> Row:
    x, qf = -0.5, 0.1
    at = lambda q: -boundary_along(spatial(stiffness=q), [-1.0, 0.0, 0.0], f_ext_box=qf) <= x  # noqa: E731
    q_proj = bisect(at, -2.5, 0.0, tol=1e-10)
    try:
        q_pr = (1 - 2 * qf) * math.sqrt(x * x + 1 + 2 * x) / (x * (1 - math.sqrt(x * x + 1)))
    except ValueError:
        q_pr = None
    return Row("eq4_45", "Eq. 4.45 (Fig. 4.12)", "q_s putting the x-axis boundary at x = -0.5 a under q_f = 0.1", q_pr,
               "printed (1 - 2 q_f) sqrt(x^2 + 1 + 2x) / (x (1 - sqrt(x^2 + 1)))", q_proj, 1e-6, KNOWN,
               "bisection on q_s of boundary_along(-x) = 0.5 with the force box",
               (T_SL + "test_eq4_45_force_and_stiffness_axis_boundary",), cf.eq4_45_qs(x, qf),
               "[(1 - 2 q_f) sqrt(x^2 + 1) + 2x] / [x (1 - sqrt(x^2 + 1))]")


# ----------------------------------------------------------------------------- chapter 5
@row
def sec5_2() -> list[Row]:
    out = []
    cases = (("planar_symmetric", None, "planar loop"), ("planar_four_spool", 1.0, "planar 4-spool"),
             ("spatial_symmetric", None, "spatial loop"), ("spatial_six_spool", 1.0, "spatial 6-spool"))
    for name, f_max, label in cases:
        extra = {"preload": 2.0} if "symmetric" in name else {}
        m = load_any(name, **{**THESIS_UNIT[name], **extra})
        rf = float(m.max_isotropic_force(m.home, 0.0, f_max))
        out.append(Row(f"sec5_2_{name}", "Sec. 5.2 (Figs. 5.2, 5.4-5.6)", f"r_f at the centre, {label} (N)", 1.0,
                       "r_f = 1 at the centre (identical sets)", rf, 1e-12, AGREE,
                       "max_isotropic_force at the centre: f_o = 2, k = 0, f_min = 0, f_max = 1",
                       (T_FS + "test_sec5_2_rf_is_one_at_the_centre",)))
    return out


@row
def eq5_3() -> Row:
    f_min = 0.1
    m = planar(preload=2.0)
    p = np.array([0.2, -0.3])
    v = m.available_force_set(p, f_min)
    L = np.linalg.norm(m.anchors - p, axis=1)
    S = (m.anchors - p) / L[:, None]
    g = S[0] - S[1]
    f_max = float(m.statics(p).spring_forces[0]) / 2 - f_min
    edges = np.diff(np.vstack([v, v[:1]]), axis=0)
    par = [np.linalg.norm(e) / np.linalg.norm(g) for e in edges if abs(e[0] * g[1] - e[1] * g[0]) < 1e-9 * np.linalg.norm(e)]
    return Row("eq5_3", "Eqs. 5.3-5.6", "edge factor of the parallelogram along s_a1 - s_b1 at p = (0.2, -0.3), f_min = 0.1 (N)",
               printed.eq5_3_edge_factor(f_min, f_max), "(f_min + f_max)", float(par[0]), 1e-9, KNOWN,
               "edge length of available_force_set / |s_a1 - s_b1|", (T_FS + "test_eq5_3_to_5_6_parallelogram_edges",),
               f_max - f_min, "(f_max - f_min), equal to the print only for f_min = 0")


@row
def sec5_3_1() -> list[Row]:
    from .ch5 import SEC5_3_1, SEC5_3_1_SCHEME, SEC5_3_1_TOL, sec5_3_1_values
    vals = sec5_3_1_values(**SEC5_3_1_SCHEME)
    area = sec5_3_1_values()
    out = []
    for (mech, rho), thesis in SEC5_3_1.items():
        v = vals[(mech, rho)]
        out.append(Row(f"sec5_3_1_{mech}_{rho}", "Sec. 5.3.1 (table)", f"mean r_f over the disk rho = {rho}, {mech} (N)",
                       thesis, f"{thesis:.4f}", v, SEC5_3_1_TOL, AGREE,
                       "disk_average_rf, unweighted polar grid: 10 radii from 0 to rho r x 36 angles, every point "
                       f"weighted alike (residual {v - thesis:+.4f} N, {abs(v - thesis) / thesis:.1%})",
                       (T_FS + "test_sec5_2_1_2_spool_at_least_loop_elsewhere",
                        T_RP + "test_sec5_3_1_table_is_an_unweighted_polar_mean"),
                       assumptions="r = 1, f_min = 0.1; spool cables in [0.1, 1]; spring-loaded f_o = 2, k = 0, "
                                   "f_max = f_s/2 - f_min; the thesis does not state its sampling",
                       beside=f"area-weighted mean (polar rings, n = 64), the physically meaningful one: "
                              f"{area[(mech, rho)]:.4f} N"))
    return out


# ----------------------------------------------------------------------------- chapter 6
def _bw(mech: Any, d: Any, amp: float) -> float:
    return mech.max_trajectory_frequency(d, amp)


@row
def eq6_22() -> Row:
    w = _bw(planar(), [1.0, 0.0], 1.0)
    return Row("eq6_22", "Eqs. 6.21/6.22 (Fig. 6.1)", "omega_max along x, k = 0, f_o = m_p = r = 1 (rad/s)",
               cf.eq6_22_omega_max(1, 1, 1), "sqrt(2 f_o/(sqrt5 m_p r))", w, 1e-6, AGREE,
               "max_trajectory_frequency (slack search), amplitude r", (T_DY + "test_eq6_22_edge_normal_bandwidth",))


@row
def eq6_26() -> Row:
    w = _bw(planar(stiffness=1.0), [1.0, 0.0], 1.0)
    return Row("eq6_26", "Eq. 6.26 (Fig. 6.2)", "omega_max along x, d = kr/f_o = 1 (rad/s)",
               printed.eq6_26_omega_max(1, 1, 1, 1.0), "... / (4 sqrt5)", w, 1e-6, KNOWN,
               "max_trajectory_frequency", (T_DY + "test_eq6_25_6_26_corrected_with_stiffness",),
               cf.eq6_26_omega_max(1, 1, 1, 1.0), "'4 sqrt5' is a fourth root: ... / 5^(1/4), consistent with (6.22, 6.25)")


@row
def eq6_28() -> Row:
    m = planar(actuator_mass=1.0)
    w = _bw(m, [1.0, 0.0], 1.0)
    th = np.linspace(0, 2 * np.pi, 2001)
    P = np.column_stack([np.sin(th), 0 * th])
    dyn = m.dynamics(P, np.column_stack([w * np.cos(th), 0 * th]), np.column_stack([-w * w * np.sin(th), 0 * th]))
    fm = float(np.abs(dyn.actuator_forces).max())
    return Row("eq6_28", "Eq. 6.28", "max |f_m| along x at omega_max, d = 0, m_m = m_p = f_o = r = 1 (N)",
               printed.eq6_28_fm_max(1, 1, 1, 0, 1), "(4 + d(1 + sqrt5 - 2 sqrt2))/5 m_m f_o/m_p", fm, 1e-6, KNOWN,
               "dynamics (6.13/6.14) over one period at the slack-search omega_max", (T_RP + "test_eq6_28_actuator_force_along_x",),
               printed.eq6_28_corrected_fm_max(1, 1, 1, 0, 1),
               "(f_o/2)(1 + dc/4) + ((4 + dc)/10) m_m f_o/m_p, c = 1 + sqrt5 - 2 sqrt2, at sin(wt) = +-1 (the maximum "
               "for m_m <= m_p; 6.27 omits the 1/2 of l_m, and its f_ab vanishes at s = +-1 instead of f_s/2)")


@row
def eq6_36() -> list[Row]:
    out = []
    for d in (0.0, -1.5):
        w = _bw(planar(stiffness=d), [1.0, 1.0], 1.0)
        out.append(Row(f"eq6_36_d{d}", "Eqs. 6.35/6.36 (Figs. 6.4, 6.5)", f"omega_max along the diagonal, d = {d} (rad/s)",
                       cf.eq6_36_omega_max(1, 1, 1, d), "Eq. 6.36", w, 1e-6, AGREE, "max_trajectory_frequency, amplitude r",
                       (T_DY + "test_eq6_36_diagonal_bandwidth",)))
    return out


@row
def eq6_43() -> list[Row]:
    out = []
    for rho in (0.0, -2.0):
        w = _bw(spatial(stiffness=rho), [1.0, 1.0, 1.0], 1 / S3)
        out.append(Row(f"eq6_43_rho{rho}", "Eqs. 6.42/6.43", f"omega_max along x = y = z, rho = ka/f_o = {rho} (rad/s)",
                       printed.eq6_43_omega_max(1, 1, 1, rho), "sqrt(f_o/(m_p a)) [3 sqrt2/2 + (rho/4)(...)]", w, 1e-6,
                       KNOWN, "max_trajectory_frequency, amplitude a/sqrt3", (T_DY + "test_eq6_42_6_43_face_normal_bandwidth",),
                       cf.eq6_43_omega_max(1, 1, 1, rho), "the bracket belongs inside the square root (consistent with 6.42)"))
    return out


@row
def eq6_45() -> Row:
    x = 1 / S3

    def fa2(k: float) -> float:
        return float(spatial(stiffness=k).statics([x, 0.0, 0.0]).tensions[2])

    k = brentq(fa2, -30.0, -1.0, xtol=1e-12)
    return Row("eq6_45", "Eq. 6.45", "ka/f_o below which f_a2 = f_b2 slacken at x = a/sqrt3 on the x axis", -13.0,
               "about -13", k, 0.1, AGREE, "root in k of the statics f_a2 at (a/sqrt3, 0, 0)",
               (T_RP + "test_eq6_45_vertex_direction_stiffness_limit",), printed.eq6_45_threshold(x),
               "2/(1 - sqrt(1 + (x/a)^2)) = -12.928 at x = a/sqrt3 (the text rounds)")


@row
def eq6_54() -> list[Row]:
    out = []
    for lam, rho in ((0.3, 0.0), (0.5, -2.0)):
        w = _bw(spatial(stiffness=rho), [1.0, 0.0, 0.0], lam)
        out.append(Row(f"eq6_54_{lam}_{rho}", "Eq. 6.54 (Fig. 6.6)", f"omega_max towards a vertex, lambda = {lam}, rho = {rho} (rad/s)",
                       cf.eq6_54_omega_max(1, 1, 1, lam, rho), "Eq. 6.54", w, 1e-6, AGREE, "max_trajectory_frequency",
                       (T_DY + "test_eq6_54_vertex_direction_bandwidth",)))
    th = np.linspace(0, 2 * np.pi, 2001)
    for rho in (0.0, -2.0):
        lam = 0.4
        m = spatial(stiffness=rho, actuator_mass=1.0)
        w = _bw(m, [1.0, 0.0, 0.0], lam)
        z = 0 * th
        dyn = m.dynamics(np.column_stack([lam * np.sin(th), z, z]), np.column_stack([lam * w * np.cos(th), z, z]),
                         np.column_stack([-lam * w * w * np.sin(th), z, z]))
        fm = float(np.abs(dyn.actuator_forces[:, 0]).max())
        out.append(Row(f"eq6_54_fm_{rho}", "f_m1,max after Eq. 6.54", f"max |f_m1| towards a vertex, lambda = 0.4, rho = {rho}, m_m = 1 (N)",
                       printed.eq6_54_fm1_max(1, 1, 1, 1, lam, rho), "(1/2 + m_m/(2 m_p)) f_o + ...", fm, 1e-6, AGREE,
                       "dynamics over one period at the slack-search omega_max", (T_RP + "test_eq6_54_actuator_force_towards_a_vertex",)))
    return out


@row
def eq6_58() -> Row:
    m = planar()
    w2 = float(m.natural_frequencies(m.home, include_inertia=False).omega2[0])
    return Row("eq6_58", "Eq. 6.58 (Fig. 6.7)", "s_o = omega^2 at the centre, f_o = m_p = r = 1 (1/s^2)", 0.353553,
               "f_o/(2 sqrt2 m_p r)", w2, 1e-6, AGREE, "natural_frequencies (frozen tensions) at the centre",
               (T_DY + "test_eq6_58_planar_centre_natural_frequency",))


@row
def sec6_5_spatial() -> Row:
    m = spatial(circumradius=2.0)
    w2 = float(m.natural_frequencies(m.home, include_inertia=False).omega2[0])
    return Row("sec6_5_spatial", "Sec. 6.5.2 (Eq. 6.67, Fig. 6.9)", "s_io at the centre, a = 2, f_o = m_p = 1 (1/s^2)",
               printed.spatial_centre_s(1, 1, 2.0), "s_io = a f_o/m_p", w2, 1e-6, KNOWN,
               "natural_frequencies at the centre", (T_DY + "test_sec6_5_spatial_centre_natural_frequency",),
               cf.eq6_spatial_centre_omega2(1, 1, 2.0), "G = -(f_o/a) I, s_io = f_o/(a m_p) (dimensional typo; equal at a = 1)")


# ----------------------------------------------------------------------------- chapter 7
L_EX, PIECES_EX = (0.3, 0.7, 0.4), [0.15, 0.15, 0.35, 0.35, 0.4]


@row
def eq7_32() -> list[Row]:
    tests = (T_DC + "test_7_32_stiffness_example_and_static_displacement", T_DC + "test_7_31_members_disagree_and_corrected_is_the_first")
    mech = load_any("planar_decoupled", drive_lengths_x=PIECES_EX, drive_lengths_y=PIECES_EX, assist_length_x=5.0,
                    assist_length_y=5.0, cable_stiffness=1e5, drive_preload=20.0, assist_preload=30.0, min_tension=0.0,
                    max_tension=1e4, max_actuator_force=1e3)
    ky = float(mech.stiffness("as_printed")[1])
    kc = float(mech.compliant_axis("y", "corrected").static_compliance()) ** -1
    return [Row("eq7_32", "Eq. 7.32", "k_y for l = (0.3, 0.7, 0.4) m, k = 1e5 N, k_2 = 2e4 N/m (N/m), last member of (7.31)",
                140350.88, "140350.88", ky, 0.01, AGREE, "DecoupledSlider.stiffness('as_printed')", tests),
            Row("eq7_32_corrected", "Eqs. 7.31/7.32", "the same k_y from the routing (compliant chain, static limit) (N/m)",
                140350.88, "140350.88 (7.32 uses the last member of 7.31)", kc, 0.05, KNOWN,
                "1 / static_compliance of the corrected compliant chain",
                tests + (T_DC + "test_static_limit_of_the_compliant_model_against_7_31",),
                float(axis_stiffness(*L_EX, 1e5, 2e4, "corrected")),
                "the three members of (7.31) differ; the first, 1/2(dl_11 - dl_13) - 1/2 dy_1, gives 125279.64 N/m")]


@row
def eq7_34() -> list[Row]:
    mech = load_any("planar_decoupled", drive_lengths_x=PIECES_EX, drive_lengths_y=PIECES_EX, assist_length_x=5.0,
                    assist_length_y=5.0, cable_stiffness=1e5, drive_preload=20.0, assist_preload=30.0, min_tension=0.0,
                    max_tension=1e4, max_actuator_force=1e3)
    lo, hi = mech.force_limits().drive[1]
    tests = (T_DC + "test_7_33_7_34_tension_limits",)
    return [Row("eq7_34_lo", "Eq. 7.34", "lower drive limit of f_ey, l = (0.3, 0.7, 0.4), f_o1 = 20 N (N)", -37.333,
                "-2 f_o1 l_1/(l_12 + 2 l_13)", float(lo), 5e-4, AGREE, "DecoupledSlider.force_limits()", tests),
            Row("eq7_34_hi", "Eq. 7.34", "upper drive limit of f_ey (N)", 43.077, "2 f_o1 l_1/(2 l_11 + l_12)",
                float(hi), 5e-4, AGREE, "DecoupledSlider.force_limits()", tests)]


@row
def eq7_36() -> Row:
    l11 = l13 = 0.25
    l12, k, k2 = 0.5, 1e5, 2e4
    return Row("eq7_36", "Eq. 7.36", "k_y with l_12 = l_11 + l_13 = 0.5 m, k = 1e5 N, k_2 = 2e4 N/m (N/m)",
               8 * k2 * k / (l12 * k2 + k), "8 k_2 k/(l_12 k_2 + k)", float(axis_stiffness(l11, l12, l13, k, k2)), 1e-6,
               AGREE, "axis_stiffness (as printed, 7.32)", (T_DC + "test_7_35_7_36_when_l12_is_l11_plus_l13",))


@row
def eq7_39() -> Row:
    return Row("eq7_39", "Eq. 7.39", "k_y = 8k/(l_12 + l_2) for k = 1e5 N, l_12 = l_2 = 0.5 m (N/m)", 8e5, "8e5",
               float(axis_stiffness(0.25, 0.5, 0.25, 1e5, 1e5 / 0.5)), 1e-6, AGREE, "axis_stiffness with k_2 = k/l_2",
               (T_DC + "test_7_39_stiffness_with_equal_cables",))


@row
def eq7_60() -> list[Row]:
    m = load_any("planar_decoupled", end_effector_mass=1.0, actuator_mass=1.0, slider_mass=1.0, connector_mass=1.0)
    out = [Row("eq7_60", "Eq. 7.60", "rigid effective mass m_a + 2 m_s + 2 m_c + m_p, unit masses (kg)", 6.0, "6 kg",
               float(m.rigid_mass), 1e-12, AGREE, "DecoupledSlider.rigid_mass", (T_DC + "test_7_60_mass_is_six_kilograms_for_unit_masses",))]
    stiff = ChainParameters.uniform(1e4).scaled(1e7, 1e7)
    masses = {}
    for model in ("as_printed", "corrected"):
        sol = CompliantAxis(stiff, model).harmonic(THESIS_OMEGA, 0.3)
        masses[model] = float(-(sol.force_phasor.real) / (THESIS_OMEGA**2 * 0.3))
    out.append(Row("eq7_73_rigid", "Eqs. 7.73-7.77 vs 7.60", "rigid limit of the compliant chain: actuator effective mass (kg)",
                   masses["as_printed"], "3.5 kg implied by (7.61)-(7.77) as printed", masses["corrected"], 1e-5, KNOWN,
                   "harmonic solution of the corrected chain with every stiffness x 1e7",
                   (T_DC + "test_rigid_limit_of_the_compliant_model",), 6.0,
                   "assist elongation y_c4 + y_c3 - 2y (two strands): the rigid limit is then (7.6)/(7.60), 6 kg"))
    return out


# ----------------------------------------------------------------------------- building the table
def thesis_rows(progress: Progress | None = None) -> list[Row]:
    """Compute every row (a few seconds)."""
    progress = progress or silent()
    progress.total = len(ROWS)
    out: list[Row] = []
    for fn in ROWS:
        with np.errstate(all="ignore"):
            out += fn()
        progress.update(label=fn.__name__)
    progress.close()
    return out


def status_counts(rows: list[Row]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for r in rows:
        counts[r.status] = counts.get(r.status, 0) + 1
    return counts
