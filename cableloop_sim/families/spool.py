"""Conventional cable-spool mechanisms of ch. 5 (Fig. 5.1a): one winch per cable, on the same
pulleys as the spring-loaded mechanisms, so their force capabilities can be compared.

Actuator j reels cable j in: q_j = L_j(P_o) - L_j(p), hence J = dq/dp = S^T, and its force is the
cable tension (plus the winch's own inertia). The mechanism is redundant (4 cables for 2 DOF,
6 for 3), so statics picks the minimum-norm tensions in [min_tension, max_tension]; the force set
is the zonotope sum_j [f_min, f_max] s_j (Eqs. 5.12 and 5.16).
"""
from __future__ import annotations

import numpy as np

from ..mechanism import Mechanism
from ..tension import distribute
from .layouts import OctahedronLayout, RectangleLayout, cable_names


class CableSpool(Mechanism):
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

    def _ik(self, P):
        sp = self.layout.spans(P)
        return self._L0 - sp.length, None, sp.length

    def _jacobian(self, P):
        return self.layout.spans(P).unit  # (N, m, d): row j is s_j^T

    def _distribute(self, P: np.ndarray, F: np.ndarray):
        """Minimum-norm tensions with S t = -F inside the cable window (else unbounded, infeasible)."""
        S = self.layout.spans(P).unit.transpose(0, 2, 1)
        return distribute(S, -F, self.min_tension, self.max_tension)

    def _statics(self, P, F):
        d = self._distribute(P, F)
        return d.tensions, d.tensions.copy(), None, d.feasible

    def _dynamics(self, P, V, A, F):
        d = self._distribute(P, F - self.end_effector_mass * A)
        t = d.tensions
        Ldd = self.layout.spans(P).length_acceleration(V, A)
        return t, t - self.actuator_mass * Ldd, None, d.feasible  # winch: m_m q_ddot = f_m - t, q_ddot = -L_ddot

    def _force_box(self, P, f_min, f_max):
        S = self.layout.spans(P).unit.transpose(0, 2, 1)
        n, m = P.shape[0], S.shape[2]
        top = self.max_tension if f_max is None else f_max
        return np.zeros((n, self.dof)), S, np.full((n, m), f_min), np.full((n, m), top)

    def _workspace_f_max(self) -> float:
        return self.max_tension


class PlanarSpool(RectangleLayout, CableSpool):
    """4 winches on the rectangle A1 A2 B1 B2 (set B, Eq. 5.12)."""

    family = "planar_spool"
    schema = {**RectangleLayout.layout_schema}


class SpatialSpool(OctahedronLayout, CableSpool):
    """6 winches on the octahedron vertices (set D, Eq. 5.16)."""

    family = "spatial_spool"
    schema = {**OctahedronLayout.layout_schema}
