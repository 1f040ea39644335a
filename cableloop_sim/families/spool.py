"""Conventional cable-spool mechanisms of ch. 5 (Fig. 5.1a): one winch per cable, on the same
pulleys as the spring-loaded mechanisms, so their force capabilities can be compared.

Actuator j reels cable j in: q_j = L_j(P_o) - L_j(p), hence J = dq/dp = S^T, and its force is the
cable tension (plus the winch's own inertia). The mechanism is redundant (4 cables for 2 DOF,
6 for 3): statics and dynamics distribute the tensions in [min_tension, max_tension] by the
configured ``tension_distribution`` (:mod:`cableloop_sim.tension`; by default the tensions
closest to the reference t_m, the middle of the window, so that the unloaded robot carries a
preload as the spring-loaded ones do); the force set is the zonotope sum_j [f_min, f_max] s_j
(Eqs. 5.12 and 5.16), whatever the distribution.
"""
from __future__ import annotations

import numpy as np

from ..mechanism import Mechanism
from .layouts import OctahedronLayout, RectangleLayout, cable_names
from .redundant import DISTRIBUTION_SCHEMA, Redundant


class CableSpool(Redundant, Mechanism):
    """Winch-driven cables to fixed pulleys; subclasses fix the layout."""

    def _setup(self) -> None:
        self._layout()
        self.cable_names = cable_names(self.dof)
        self.actuator_names = [f"winch_{c}" for c in self.cable_names]
        self.spring_names = []
        self.home = np.zeros(self.dof)
        self._L0 = self.layout.spans(self.home[None]).length[0]
        self.min_tension = float(self.config["min_tension"])
        self.max_tension = float(self.config["max_tension"])
        self._setup_distribution()

    def _ik(self, P):
        L = self.layout.spans(P).length
        return self._routing(P, L)[0], None, L

    def _routing(self, P, lengths):
        """A winch reels its cable in: q = L(P_o) - L."""
        return self._L0 - lengths, None

    def _jacobian(self, P):
        return self.layout.spans(P).unit  # (N, m, d): row j is s_j^T

    def _structure(self, P: np.ndarray) -> np.ndarray:
        """W = S (d x m): the cables pull P with S t, and S t + f = 0 (5.12, 5.16); the spans leave
        the frame pulleys at their tangent points (``self.layout``, radius 0: the anchors)."""
        return self.layout.spans(P).unit.transpose(0, 2, 1)

    def _statics(self, P, F, floor=None):
        d = self._distribute(self._structure(P), -F, floor)
        return d.tensions, d.tensions.copy(), None, d.feasible

    def _dynamics(self, P, V, A, F, floor=None):
        d = self._distribute(self._structure(P), -(F - self.end_effector_mass * A), floor)
        t = d.tensions
        Ldd = self.layout.spans(P).length_acceleration(V, A)
        return t, t - self.actuator_mass * Ldd, None, d.feasible  # winch: m_m q_ddot = f_m - t, q_ddot = -L_ddot

    def _force_box(self, P, f_min, f_max):
        S = self._structure(P)
        n, m = P.shape[0], S.shape[2]
        top = self.max_tension if f_max is None else f_max
        return np.zeros((n, self.dof)), S, np.full((n, m), f_min), np.full((n, m), top)

    def _geometric(self, P: np.ndarray, t: np.ndarray) -> np.ndarray:
        return self.layout.spans(P).stiffness(t)

    def _pull_stiffness(self, P: np.ndarray) -> np.ndarray:
        """Stiffness of each cable with its winch held: the span's EA/L in series with the position
        servo ``servo_kp`` (a winch reels cable 1:1, q = L0 - L); the rope behind the pulley is not
        in the analytic model and is left out."""
        k_cable = float(self.config["cable_stiffness"]) / self.layout.spans(P).length
        return 1.0 / (1.0 / k_cable + 1.0 / float(self.config["servo_kp"]))


class PlanarSpool(RectangleLayout, CableSpool):
    """4 winches on the rectangle A1 A2 B1 B2 (set B, Eq. 5.12)."""

    family = "planar_spool"
    schema = {**RectangleLayout.layout_schema, **DISTRIBUTION_SCHEMA}


class SpatialSpool(OctahedronLayout, CableSpool):
    """6 winches on the octahedron vertices (set D, Eq. 5.16)."""

    family = "spatial_spool"
    schema = {**OctahedronLayout.layout_schema, **DISTRIBUTION_SCHEMA}
