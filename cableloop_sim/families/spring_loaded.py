"""Spring-loaded cable-loop mechanisms (ch. 3 and 4), planar and spatial, in one model.

Loop i has two cable pieces: a (P -> A_i -> ... ) and b (P -> B_i -> ...), one actuator (slider
displacement l_m) and one spring (deformation delta). The pieces have constant length, so the
span changes n_a = |PA_i| - |P_oA_i| and n_b = |PB_i| - |P_oB_i| are fixed linear combinations
of l_m and delta, the *routing*:

    n_a = alpha_a l_m + beta_a delta,     n_b = alpha_b l_m + beta_b delta.

* symmetric compliance (Eqs. 3.24/3.25, 4.1/4.2): n_a = 2 delta - l_m, n_b = 2 delta + l_m;
* non-symmetric compliance (Eqs. 3.2/3.3): n_a = -l_m, n_b = l_m + 2 delta.

Everything else follows from the routing by virtual work: the slider holds
f_m = -(alpha_a f_a + alpha_b f_b) (3.42: f_m = f_a - f_b), the spring carries
f_s = beta_a f_a + beta_b f_b (3.32: f_s = 2 f_a + 2 f_b; 3.9: f_s = 2 f_b), and the end-effector
balances S_a f_a + S_b f_b + f_ext = 0 (3.6/3.30/4.5 with the thesis's f_e = -f_ext).

Sign convention: l_m is Eq. (3.27)/(6.2) for both the planar and the spatial mechanism; the
thesis's spatial Eq. (4.3) has the opposite sign (and its f_m of 4.11 then does negative work).
"""
from __future__ import annotations

from typing import ClassVar

import numpy as np

from .. import linalg
from ..config import Field, motion_range, nonnegative
from ..friction import transmission_ratios
from ..geometry import Spans
from ..mechanism import Mechanism
from .layouts import OctahedronLayout, RectangleLayout, cable_names, loop_names, split

SPRING_SCHEMA = {
    "springs": {
        "preload": Field(float, "f_o, spring force at the reference pose P_o (the centre), N", lambda v: v >= 0, ">= 0"),
        "stiffness": Field(float, "k, spring stiffness, N/m (0: constant-force spring; may be negative)"),
        "stroke": motion_range("stroke of each spring carriage, [low, high] of its deformation delta (0 at "
                               "P_o), m; default: the range the footprint needs (the pulleys' extremes)"),
        "carriage_damping": nonnegative("c_s, viscous damping of each spring carriage on its guide (the guide's, "
                                        "the spring's and the carriage pulleys' losses), N s/m; simulation only "
                                        "(no equilibrium depends on it); 0: frictionless, as the thesis",
                                        required=False, default=0.0),
    },
    "masses": {
        "carriage_mass": nonnegative("moving mass of a spring carriage and its pulleys, kg"),
    },
}
#: Slider travel, for the families whose actuators are sliders (not the spool of Fig. 3.1a).
TRAVEL_SCHEMA = {"actuators": {
    "travel": motion_range("travel of each slider, [low, high] of its displacement l_m (0 at P_o), m; "
                           "default: the range the footprint needs (the pulleys' extremes)"),
}}


def join(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Interleave per-loop a and b columns into cable order a1 b1 a2 b2 ..."""
    return np.stack([a, b], axis=-1).reshape(a.shape[:-1] + (2 * a.shape[-1],))


class SpringLoadedLoops(Mechanism):
    """Spring-loaded cable loops on a pulley layout; subclasses fix the layout and the routing."""

    routing: ClassVar[tuple[float, float, float, float]]  # (alpha_a, beta_a, alpha_b, beta_b)
    #: the frame pulleys' friction enters the routing's force side (:meth:`_transmission`)
    friction_modelled: ClassVar[bool] = True

    def _setup(self) -> None:
        self._layout()
        n = self.dof
        self.actuator_names = loop_names("slider", n)
        self.spring_names = loop_names("spring", n)
        self.cable_names = cable_names(n)
        self.preload = float(self.config["preload"])
        self.stiffness = float(self.config["stiffness"])
        aa, ba, ab, bb = self.routing
        self._R = np.array([[aa, ba], [ab, bb]])
        self._Rinv = np.linalg.inv(self._R)
        self.home = np.zeros(n)
        home = self.layout.spans(self.home[None])
        self._L0a, self._L0b = split(home.length)  # |P_oA_i|, |P_oB_i|

    # -- geometry --------------------------------------------------------------------
    def _spans(self, P: np.ndarray) -> tuple[Spans, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        sp = self.layout.spans(P)
        Sa, Sb = sp.unit[:, 0::2, :], sp.unit[:, 1::2, :]  # (N, n, d): s_ai, s_bi
        La, Lb = sp.length[:, 0::2], sp.length[:, 1::2]
        return sp, Sa, Sb, La, Lb

    def _from_spans(self, na: np.ndarray, nb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Invert the routing: (l_m, delta) from (n_a, n_b)."""
        Ri = self._Rinv
        return Ri[0, 0] * na + Ri[0, 1] * nb, Ri[1, 0] * na + Ri[1, 1] * nb

    def _ik(self, P):
        sp = self.layout.spans(P)  # tangent points and wrapped arcs when the pulleys are round
        lm, delta = self._routing(P, sp.length)  # e.g. (3.26)/(3.27)
        return lm, delta, sp.length

    def _routing(self, P, lengths):
        """(l_m, delta) from the pieces' span lengths |PA_i|, |PB_i| (cable order a1 b1 a2 ...):
        n = L - L(P_o) through the inverse routing."""
        return self._from_spans(lengths[:, 0::2] - self._L0a, lengths[:, 1::2] - self._L0b)

    def _rates(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(J_l, J_delta), each (N, n, d): l_m_dot = J_l p_dot, delta_dot = J_delta p_dot (6.7/6.8),
        from n_dot = -s . p_dot through the inverse routing (J_l = -(S_b - S_a)^T/2 when symmetric)."""
        _, Sa, Sb, _, _ = self._spans(P)
        return self._from_spans(-Sa, -Sb)

    def _jacobian(self, P):
        return self._rates(P)[0]

    def _spring_jacobian(self, P):
        return self._rates(P)[1]

    def spring_force(self, delta: np.ndarray) -> np.ndarray:
        """f_s = f_o + k delta (Eqs. 3.8, 3.31, 4.6)."""
        return self.preload + self.stiffness * delta

    # -- statics and dynamics --------------------------------------------------------
    def _cable_forces(self, Sa: np.ndarray, Sb: np.ndarray, f_s: np.ndarray, F: np.ndarray,
                      rho: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(f_a, f_b) from S_a f_a + S_b f_b = -F and beta_a f_a + beta_b f_b = f_s.

        Symmetric: M f_b = f_q with M = S_b - S_a, f_q = f_e - S_a f_s/2 (3.34-3.38, 4.8/4.9), then
        f_a = f_s/2 - f_b (3.37). Non-symmetric: f_b = f_s/2 (3.10), S_a f_a = f_e - S_b f_b (3.11).

        With pulley friction the carriage sees the tensions beyond the frame pulleys, rho f
        (``rho`` (N, 2n) in cable order, :meth:`_transmission`): beta_a rho_a f_a + beta_b rho_b
        f_b = f_s, the same solution with per-pose coefficients beta rho.
        """
        _, ba, _, bb = self.routing
        Sa_m, Sb_m = Sa.transpose(0, 2, 1), Sb.transpose(0, 2, 1)  # columns s_ai, s_bi
        fe = -F
        if rho is not None:
            ba, bb = ba * rho[:, 0::2], bb * rho[:, 1::2]  # (N, n): the routing's force side
        if np.any(ba != 0):
            if rho is None:  # the thesis's form, as it always was
                M = Sb_m - (bb / ba) * Sa_m
                fq = fe - np.einsum("ndi,ni->nd", Sa_m, f_s) / ba
            else:
                M = Sb_m - (bb / ba)[:, None, :] * Sa_m
                fq = fe - np.einsum("ndi,ni->nd", Sa_m, f_s / ba)
            fb, D = linalg.solve(M, fq)
            fa = (f_s - bb * fb) / ba
        else:
            fb = f_s / bb
            fa, D = linalg.solve(Sa_m, fe - np.einsum("ndi,ni->nd", Sb_m, fb))
        bad = D == 0
        if np.any(bad):
            fa[bad] = np.nan  # rejected by the caller with a message
        return fa, fb

    def _transmission(self, sp: Spans, slip: np.ndarray | None) -> np.ndarray | None:
        """rho_j = t_trans / t_span of every piece over its frame pulley for ``slip`` (N, 2n)
        (:mod:`cableloop_sim.friction`); None without friction (today's numbers exactly)."""
        if slip is None or self.layout.frictionless:
            return None
        return transmission_ratios(self.layout.friction_ratios(sp), slip)

    def _actuator_force(self, fa: np.ndarray, fb: np.ndarray, rho: np.ndarray | None = None) -> np.ndarray:
        """f_m = -(alpha_a f_a + alpha_b f_b) (3.42), at the slider's side of the frame pulleys."""
        aa, _, ab, _ = self.routing
        if rho is not None:
            fa, fb = fa * rho[:, 0::2], fb * rho[:, 1::2]
        return -(aa * fa + ab * fb)

    def _outputs(self, fa, fb, f_m, f_s, lm, delta, rho) -> tuple:
        """The hooks' output tuple; with friction the tensions beyond the frame pulleys last."""
        t = join(fa, fb)
        if rho is None:
            return t, f_m, f_s, None, (lm, delta)
        return t, f_m, f_s, None, (lm, delta), (rho * t)[..., None]

    def _default_travel(self) -> np.ndarray:
        """l_m and delta are (n_b - n_a)/2, (n_a + n_b)/4 (symmetric), -n_a, (n_a + n_b)/2
        (non-symmetric) or -n_a, n_b (Fig. 3.1a) with n = |PA| - |P_oA|: combinations
        c_a|PA| + c_b|PB| with |c_a| = |c_b| or one of them zero. Over a convex footprint whose
        vertices include A and B their extremes are at vertices: |PA| +- |PB| and |PA| are convex
        (maxima at vertices), and the triangle inequality bounds them below by their values at A
        or B (|PA| + |PB| >= |AB|, |PB| - |PA| >= -|AB|, |PA| >= 0). So the ranges over the
        pulleys are exactly those over the footprint; they are widened by 2 % of their span at each
        end, as the sampled ones (a carriage on a diagonal sits at delta = 0 the whole way: its
        stop must leave room for the cables' stretch)."""
        return self._vertex_range(0)

    def _default_stroke(self) -> np.ndarray:
        return self._vertex_range(1)

    def _vertex_range(self, which: int) -> np.ndarray:
        if self.layout.round:  # the argument above is for point pulleys (no tangent from a centre)
            return (super()._default_travel if which == 0 else super()._default_stroke)()
        with np.errstate(invalid="ignore", divide="ignore"):  # a span of length 0 at its own pulley
            x = self._ik(self.footprint.vertices)[which]
        return self._sampled_range(x)

    def _statics(self, P, F, floor=None, slip=None):
        """``slip`` (N, 2n): which way each piece last slipped over its frame pulley (friction)."""
        sp, Sa, Sb, La, Lb = self._spans(P)
        lm, delta = self._from_spans(La - self._L0a, Lb - self._L0b)
        f_s = self.spring_force(delta)
        rho = self._transmission(sp, slip)
        fa, fb = self._cable_forces(Sa, Sb, f_s, F, rho)
        return self._outputs(fa, fb, self._actuator_force(fa, fb, rho), f_s, lm, delta, rho)

    def _accelerations(self, sp: Spans, V: np.ndarray, A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(l_m_ddot, delta_ddot): n_ddot = (|v|^2 - (s.v)^2)/L - s.a for every span (6.9/6.10)."""
        ndd = sp.length_acceleration(V, A)
        return self._from_spans(ndd[:, 0::2], ndd[:, 1::2])

    def _dynamics(self, P, V, A, F, floor=None, slip=None):
        """M_p p_ddot = S_a f_a + S_b f_b + f_ext (6.12) solved as in (6.13); the slider adds
        M_m l_m_ddot (6.11/6.14) and a carriage of mass m_c adds m_c delta_ddot to its spring.
        With friction the pulleys slip as V moves the spans (``slip`` overrides it)."""
        sp, Sa, Sb, La, Lb = self._spans(P)
        lm, delta = self._from_spans(La - self._L0a, Lb - self._L0b)
        lmdd, deltadd = self._accelerations(sp, V, A)
        f_s = self.spring_force(delta)
        f_loop = f_s + self.carriage_mass * deltadd  # what the pieces must carry round the carriage
        if slip is None and not self.layout.frictionless:
            slip = self._slip(P, V)
        rho = self._transmission(sp, slip)
        fa, fb = self._cable_forces(Sa, Sb, f_loop, F - self.end_effector_mass * A, rho)
        f_m = self._actuator_force(fa, fb, rho) + self.actuator_mass * lmdd
        return self._outputs(fa, fb, f_m, f_s, lm, delta, rho)

    # -- force capabilities ----------------------------------------------------------
    def _force_box(self, P, f_min, f_max):
        """Set (5.2)/(5.13): f = sum_i [f_ai s_ai + f_bi s_bi] with f_bi = (f_si - beta_a f_ai)/beta_b,
        both pieces in [f_min, f_max]; f_max None means f_s/2 - f_min (5.1) where the coupling
        bounds the pieces, else the cable rating ``max_tension``."""
        _, Sa, Sb, La, Lb = self._spans(P)
        _, delta = self._from_spans(La - self._L0a, Lb - self._L0b)
        f_s = self.spring_force(delta)
        _, ba, _, bb = self.routing
        top = np.inf if f_max is None else f_max
        c = np.einsum("nid,ni->nd", Sb, f_s / bb)
        G = (Sa - (ba / bb) * Sb).transpose(0, 2, 1)
        lo = np.full(f_s.shape, f_min)
        hi = np.full(f_s.shape, top)
        if ba > 0:  # f_b >= f_min and f_b <= f_max bound f_a through the coupling
            hi = np.minimum(hi, (f_s - bb * f_min) / ba)
            lo = np.maximum(lo, (f_s - bb * top) / ba)
        else:  # f_b is fixed by the spring: outside its window the set is empty
            fb = f_s / bb
            out = (fb < f_min) | (fb > top)
            if f_max is None:
                hi = np.full(f_s.shape, float(self.config["max_tension"]))
            hi = np.where(out, lo - 1.0, hi)
        return c, G, lo, hi


SYMMETRIC = (-1.0, 2.0, 1.0, 2.0)  # Eqs. (3.24)/(3.25): 2 delta - l_m = n_a, 2 delta + l_m = n_b
NON_SYMMETRIC = (-1.0, 0.0, 1.0, 2.0)  # Eqs. (3.2)/(3.3): -l_m = n_a, l_m + 2 delta = n_b
SPOOL_SPRING = (-1.0, 0.0, 0.0, 1.0)  # Fig. 3.1(a): a spool reels n_a in, a spring takes n_b


class PlanarSymmetric(RectangleLayout, SpringLoadedLoops):
    """Planar mechanism with symmetric compliance (Sec. 3.4, Fig. 3.4): delta = (n_a + n_b)/4
    (3.26), l_m = (n_b - n_a)/2 (3.27), f_b = Delta_i/Delta (3.38), f_a = f_s/2 - f_b (3.37)."""

    family = "planar_spring_loaded_symmetric"
    routing = SYMMETRIC
    schema = {**RectangleLayout.layout_schema, **SPRING_SCHEMA, **TRAVEL_SCHEMA}


class SpatialSymmetric(OctahedronLayout, SpringLoadedLoops):
    """Spatial mechanism with symmetric compliance (ch. 4): delta = (o_a + o_b)/4 (4.4),
    f_b = det(B_i)/det(M_b) (4.9), f_a = f_s/2 - f_b (4.12); l_m is minus Eq. (4.3)."""

    family = "spatial_spring_loaded_symmetric"
    routing = SYMMETRIC
    schema = {**OctahedronLayout.layout_schema, **SPRING_SCHEMA, **TRAVEL_SCHEMA}


class PlanarNonSymmetric(RectangleLayout, SpringLoadedLoops):
    """Planar mechanism with non-symmetric compliance (Sec. 3.3, Fig. 3.3): delta = (n_a + n_b)/2
    (3.4), l_m = -n_a (3.5), f_b = (f_o + k delta)/2 (3.10), f_a = Theta_i/Theta (3.11)."""

    family = "planar_spring_loaded_nonsymmetric"
    routing = NON_SYMMETRIC
    schema = {**RectangleLayout.layout_schema, **SPRING_SCHEMA, **TRAVEL_SCHEMA}


class PlanarSpoolSpring(RectangleLayout, SpringLoadedLoops):
    """The first concept of Sec. 3.2 (Fig. 3.1a, workspace Fig. 3.2): a spool on each A_i cable and
    a spring in line with each B_i cable, so f_b = f_s = f_o + k n_b and f_m = f_a. With k = 0 its
    workspace is that of the non-symmetric mechanism (Figs. 3.2a and 3.8a)."""

    family = "planar_spool_spring"
    routing = SPOOL_SPRING
    schema = {**RectangleLayout.layout_schema, **SPRING_SCHEMA}
