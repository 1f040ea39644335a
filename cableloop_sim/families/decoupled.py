"""The 2-DOF decoupled non-redundant slider mechanism (ch. 7, Fig. 7.1), family ``planar_decoupled``.

Four sliders run on the edges of the rectangle ``|x| <= s_x, |y| <= s_y``: S1/S2 on y = +-s_y
(moved in x by actuator A1), S3/S4 on x = +-s_x (moved in y by A2). Each axis has two routings:

* the **drive** routing, a closed cable belt through the actuator, two sliders and two
  connectors. For y, in the belt's direction of travel: A2 -> S4 -> C4 -> S3 -> C3 -> A2, five
  *pieces* (the segments of Eqs. 7.63-7.67) grouped by the statics into l_11 = A2S4 + S4C4 (A2C4),
  l_12 = C4S3 + S3C3 (C4C3), l_13 = C3A2 (Sec. 7.2);
* the **assist** routing, a closed loop clamped to both connectors and split by them into two
  halves of length l_2 each. Half 1 runs C3 -> S1 -> P -> S1 -> C4, so it carries *two* strands
  of the span P-S1 (tension f_1p, the factor 2 of Eq. 7.41); half 2 does the same through S2.

Reading of the routing, from Eqs. (7.41)-(7.51): every body on a drive belt moves with it, so all
piece lengths are constant and (7.5)/(7.6) hold with the connectors' own coordinate l_c pointing
against the belt. Moving P by y shortens half 1 by 2y (two strands), which the connectors give
back, l_c3 + l_c4 = -2y: that is (7.6). The x routing printed in (7.40)-(7.50) is the *mirror
image* of the y routing: with x' = -x, A1 -> S2 -> C2 -> S1 -> C1 -> A1 plays A2 -> S4 -> C4 -> S3
-> C3 -> A2 and f_4p plays f_1p (every x equation of the thesis follows that way). Each axis is
therefore modelled once, in y's convention (:class:`AxisRouting`), with ``sense`` = -1 for x. One
consequence the thesis hides behind "equivalent": x's tension limits are those of (7.34) with f_ex
-> -f_ex; they coincide when l_11 = l_13.

Conventions of :mod:`cableloop_sim.mechanism`: f_ext is the physical force on P (as in 7.41/7.58),
J = I (7.11), f_a = -f_e in statics (7.13), M p_ddot = f_a + f_e (7.60). Cables, in
``cable_names`` order (renamable in the config): per axis x then y, the five drive pieces in belt
order, then the two assist halves (x: P-S3 half f_3p, P-S4 half f_4p; y: P-S1 f_1p, P-S2 f_2p).
``cable_lengths`` gives a drive piece's constant length and an assist half's P-slider span |PS_i|
(7.1)-(7.4), the part of it that moves.

Inconsistencies of the thesis, handled by ``model="as_printed" | "corrected"`` switches:

* (7.31): its three members differ. ``as_printed`` uses the last one, as (7.32)-(7.39) do;
  ``corrected`` uses the first, 1/2 (dl_11 - dl_13) - 1/2 dy_1, which is what the routing gives
  and equals the static limit of the corrected compliant model (decoupled_dynamics).
* (7.61)/(7.62): the assist elongation is printed y_c4 + y_c3 - y; the routing gives
  y_c4 + y_c3 - 2y (see :mod:`cableloop_sim.families.decoupled_dynamics`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arrays import as_batch, finite_scalar, unbatch
from ..config import Field, motion_range, nonnegative, positive
from ..errors import ConfigError, InputError
from ..geometry import Footprint
from ..mechanism import Mechanism, Modes
from .decoupled_dynamics import MODELS, ChainParameters, CompliantAxis, check_model

#: Default cable names (config ``routing.cable_names``), in the fixed role order.
DEFAULT_CABLE_NAMES = [
    "x_a1s2", "x_s2c2", "x_c2s1", "x_s1c1", "x_c1a1", "x_ps3", "x_ps4",
    "y_a2s4", "y_s4c4", "y_c4s3", "y_s3c3", "y_c3a2", "y_ps1", "y_ps2",
]

#: Intermediate bodies of (7.5)/(7.6), in the order of :meth:`DecoupledSlider.body_displacements`.
BODY_NAMES = ("A1", "A2", "S1", "S2", "S3", "S4", "C1", "C2", "C3", "C4")


def _lengths(v: Any) -> bool:
    return isinstance(v, list) and all(isinstance(x, float) and x > 0 for x in v)


def _names(v: Any) -> bool:
    return (isinstance(v, list) and all(isinstance(s, str) and s.strip() == s and s for s in v)
            and len(set(v)) == len(v))


def _drive(axis: str, order: str) -> Field:
    return Field(list, f"lengths of the five {axis} drive pieces {order}, m (l_11 = first two, "
                 "l_12 = next two, l_13 = last; segment stiffness EA/L)", _lengths,
                 "a list of 5 lengths > 0", length=5)


DECOUPLED_SCHEMA = {
    "geometry": {
        "half_width": positive("s_x: sliders S3/S4 run on x = +-s_x (S3-S4 distance 2 s_x), m"),
        "half_height": positive("s_y: sliders S1/S2 run on y = +-s_y (S1-S2 distance 2 s_y), m"),
    },
    "routing": {
        "drive_lengths_x": _drive("x", "A1S2 S2C2 C2S1 S1C1 C1A1"),
        "assist_length_x": positive("l_2 of x: length of each half of the x assist loop, m (> 4 s_x)"),
        "drive_lengths_y": _drive("y", "A2S4 S4C4 C4S3 S3C3 C3A2"),
        "assist_length_y": positive("l_2 of y: length of each half of the y assist loop, m (> 4 s_y)"),
        "cable_names": Field(list, "names of the 14 cable segments: x drive pieces, x_ps3, x_ps4, "
                             "y drive pieces, y_ps1, y_ps2", _names, "14 distinct non-empty names",
                             required=False, default=list(DEFAULT_CABLE_NAMES), length=14, items=str),
    },
    "preloads": {
        "drive_preload": positive("f_o1, tension of every drive piece at rest, N"),
        "assist_preload": positive("f_o2, tension of both assist halves at rest, N (f_o1 = 2 f_o2 "
                                   "balances 7.33/7.34 when l_11 = l_13)"),
    },
    "masses": {
        "slider_mass": nonnegative("m_s, mass of each slider S_i, kg"),
        "connector_mass": nonnegative("m_c, mass of each connector C_i, kg"),
    },
    "actuators": {
        "travel": motion_range("travel of the actuators A1 (x) and A2 (y), [low, high] of d_1 = x, d_2 = y "
                               "(7.5/7.6), m; default: the sliders' edges, [-s_x, s_x] and [-s_y, s_y]"),
    },
}


def axis_stiffness(l11: Any, l12: Any, l13: Any, k: Any, k2: Any, model: str = "as_printed") -> np.ndarray:
    """Stiffness of one axis, f_e / delta (7.32), broadcast over array inputs.

    ``k`` is the cable's EA (N; a segment of length l has stiffness k/l), ``k2`` the stiffness of
    one assist half (N/m; k/l_2 by 7.38). ``as_printed``: the last member of (7.31),
    delta/f = l_12 (l_11 + l_13)/(4 l_1 k) + 1/(8 k_2). ``corrected``: its first member
    1/2 (dl_11 - dl_13) - 1/2 dy_1 with (7.30), which adds 4 l_11 l_13 to l_12 (l_11 + l_13).
    """
    check_model(model)
    l11, l12, l13, k, k2 = (np.asarray(v, dtype=float) for v in (l11, l12, l13, k, k2))
    l1 = l11 + l12 + l13
    drive = l12 * (l11 + l13) + (4.0 * l11 * l13 if model == "corrected" else 0.0)
    return 1.0 / (drive / (4.0 * l1 * k) + 1.0 / (8.0 * k2))


def structure_matrix(l11: float, l12: float, l13: float) -> np.ndarray:
    """B of (7.29): B dl_1 = tau with tau = (0, f_ey/2k, f_ey/2k)."""
    return np.array([[1.0, 1.0, 1.0], [1 / l11, -1 / l12, 0.0], [0.0, 1 / l12, -1 / l13]])


def compliance_matrix(l11: float, l12: float, l13: float) -> np.ndarray:
    """C of (7.30) as printed (C = B^-1), so that dl_1 = C tau."""
    l1 = l11 + l12 + l13
    return np.array([[l11, l11 * (l12 + l13), l11 * l13],
                     [l12, -l11 * l12, l12 * l13],
                     [l13, -l11 * l13, -l13 * (l11 + l12)]]) / l1


@dataclass(frozen=True)
class ForceLimits:
    """Static external forces f_e each axis takes with every cable in [f_min, f_max] (rows x, y;
    columns lower, upper bound, N): ``assist`` (7.33), ``drive`` (7.34), ``actuator``
    (|f_a| = |f_e| <= max_actuator_force, 7.13), and their intersection ``box``."""

    assist: np.ndarray
    drive: np.ndarray
    actuator: np.ndarray

    @property
    def tension(self) -> np.ndarray:
        return _intersect(self.assist, self.drive)

    @property
    def box(self) -> np.ndarray:
        return _intersect(self.tension, self.actuator)


def _intersect(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack([np.maximum(a[:, 0], b[:, 0]), np.minimum(a[:, 1], b[:, 1])], axis=1)


def _interval(f_o: float, c: np.ndarray, f_min: float, f_max: float) -> tuple[float, float]:
    """The f with f_min <= f_o + c_j f <= f_max for every j (empty: lo > hi)."""
    lo, hi = -math.inf, math.inf
    for cj in np.asarray(c, dtype=float).ravel():
        if cj == 0.0:
            if not f_min <= f_o <= f_max:
                return math.inf, -math.inf
            continue
        a, b = (f_min - f_o) / cj, (f_max - f_o) / cj
        lo, hi = max(lo, min(a, b)), min(hi, max(a, b))
    return lo, hi


@dataclass(frozen=True)
class AxisRouting:
    """One axis: its drive belt and assist loop, in the y convention of ch. 7 (x mirrored).

    ``pieces`` are the five drive piece lengths in belt order (y: A2S4 S4C4 C4S3 S3C3 C3A2;
    x: A1S2 S2C2 C2S1 S1C1 C1A1); ``cable_order`` maps the model order (pieces, the half whose
    strands pull P towards +y' , the other half) onto this axis's ``names``.
    """

    axis: str
    sense: float  # +1 for y; -1 for x (x' = -x)
    pieces: np.ndarray
    assist_length: float
    cable_stiffness: float  # EA, N
    cable_damping: float  # N s per unit strain rate
    drive_preload: float
    assist_preload: float
    end_effector_mass: float
    actuator_mass: float
    slider_mass: float
    connector_mass: float
    names: tuple[str, ...]
    body_names: tuple[str, ...]  # (actuator, slider_b, connector_b, slider_a, connector_a)
    cable_order: tuple[int, ...]

    @property
    def drive_lengths(self) -> tuple[float, float, float]:
        """(l_11, l_12, l_13) of Sec. 7.2."""
        p = self.pieces
        return float(p[0] + p[1]), float(p[2] + p[3]), float(p[4])

    @property
    def assist_stiffness(self) -> float:
        """k_2 = k/l_2 (7.38)."""
        return self.cable_stiffness / self.assist_length

    @property
    def rigid_mass(self) -> float:
        """m_a + 2 m_s + 2 m_c + m_p (7.60)."""
        return self.actuator_mass + 2 * self.slider_mass + 2 * self.connector_mass + self.end_effector_mass

    def stiffness(self, model: str = "as_printed") -> float:
        return float(axis_stiffness(*self.drive_lengths, self.cable_stiffness, self.assist_stiffness, model))

    def _increments(self, a: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tension increments and actuator force in the y convention, for P's acceleration ``a``
        and external force ``F`` (both (N,), y' axis): rigid bodies, elastic cables in the limit.

        P (7.41) with equal assist halves (7.16-7.18) gives f_1p - f_2p = (m_p a - F)/2 (7.53).
        Round the belt each body adds the jump of its own equation: S4 (7.49) m_s a, C4 (7.45)
        m_c a + (f_1p - f_2p), S3 (7.48), C3 (7.44); the belt's length is constant, so the
        elongations (L_j/EA) t_j add up to zero (7.20), which fixes the first piece. The
        actuator's equation (7.51) then gives f_a2 = (m_a + 2m_s + 2m_c + m_p) a - F (7.59).
        """
        h = 0.5 * (self.end_effector_mass * a - F)
        ms, mc = self.slider_mass * a, self.connector_mass * a
        jumps = np.stack([np.zeros_like(a), ms, mc + h, ms, mc + h], axis=-1)
        offsets = np.cumsum(jumps, axis=-1)
        t1 = -(offsets @ self.pieces) / self.pieces.sum()
        t_drive = t1[..., None] + offsets
        f_a = self.actuator_mass * a + t_drive[..., 4] - t_drive[..., 0]
        return t_drive, 0.5 * h, f_a

    def rigid(self, a: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(tensions (N, 7) in ``names`` order, actuator force (N,)) along this axis."""
        t_drive, t_assist, f_a = self._increments(self.sense * a, self.sense * F)
        model_order = np.concatenate([self.drive_preload + t_drive,
                                      (self.assist_preload + t_assist)[..., None],
                                      (self.assist_preload - t_assist)[..., None]], axis=-1)
        out = np.empty_like(model_order)
        out[..., list(self.cable_order)] = model_order
        return out, self.sense * f_a

    def force_limits(self, f_min: float, f_max: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """((lo, hi) of the assist loop (7.33), (lo, hi) of the drive belt (7.34)) for f_e."""
        t_drive, t_assist, _ = self._increments(np.zeros(1), np.ones(1))  # per newton of F'
        assist = _interval(self.assist_preload, np.array([t_assist[0], -t_assist[0]]), f_min, f_max)
        drive = _interval(self.drive_preload, t_drive[0], f_min, f_max)
        if self.sense < 0:
            assist, drive = (-assist[1], -assist[0]), (-drive[1], -drive[0])
        return assist, drive

    def chain(self) -> ChainParameters:
        """The compliant chain of Fig. 7.4 for this axis: piece stiffness EA/L, damping c/L."""
        p = self.pieces
        return ChainParameters(
            k_drive=tuple(self.cable_stiffness / p), k_assist=self.assist_stiffness,
            c_drive=tuple(self.cable_damping / p), c_assist=self.cable_damping / self.assist_length,
            m_p=self.end_effector_mass, m_a=self.actuator_mass, m_s=self.slider_mass,
            m_c=self.connector_mass, drive_preload=self.drive_preload, assist_preload=self.assist_preload)


class DecoupledSlider(Mechanism):
    """The decoupled slider mechanism of ch. 7 (see the module docstring for the routing)."""

    family = "planar_decoupled"
    schema = DECOUPLED_SCHEMA
    dof = 2

    def _setup(self) -> None:
        cfg, src = self.config, self.config.source
        self.half_width = float(cfg["half_width"])
        self.half_height = float(cfg["half_height"])
        w, h = self.half_width, self.half_height
        self.footprint = Footprint(np.array([[w, h], [-w, h], [-w, -h], [w, -h]]))
        self.actuator_names = ["actuator_x", "actuator_y"]
        self.cable_names = list(cfg["cable_names"])
        self.spring_names = []
        self.body_names = BODY_NAMES
        f_min, f_max = float(cfg["min_tension"]), float(cfg["max_tension"])
        for key, label in (("drive_preload", "f_o1"), ("assist_preload", "f_o2")):
            v = float(cfg[key])
            if not f_min < v < f_max:  # the reference pose at zero force, (7.33)/(7.34)
                raise ConfigError(f"{src}: 'preloads.{key}' ({label} = {v}) must lie strictly between "
                                  f"cables.min_tension ({f_min}) and cables.max_tension ({f_max}), or the "
                                  "cables are slack or overloaded at rest")
        for axis, s in (("x", w), ("y", h)):
            l2 = float(cfg[f"assist_length_{axis}"])
            if l2 <= 4 * s:
                raise ConfigError(
                    f"{src}: 'routing.assist_length_{axis}' ({l2}) must exceed 4 s_{axis} = {4 * s}: each "
                    f"assist half carries two strands of a P-slider span, up to 2 s_{axis} long")
        common = dict(cable_stiffness=float(cfg["cable_stiffness"]), cable_damping=float(cfg["cable_damping"]),
                      drive_preload=float(cfg["drive_preload"]), assist_preload=float(cfg["assist_preload"]),
                      end_effector_mass=self.end_effector_mass, actuator_mass=self.actuator_mass,
                      slider_mass=float(cfg["slider_mass"]), connector_mass=float(cfg["connector_mass"]))
        n = self.cable_names
        self.axes = (
            AxisRouting("x", -1.0, np.array(cfg["drive_lengths_x"], dtype=float), float(cfg["assist_length_x"]),
                        names=tuple(n[:7]), body_names=("A1", "S2", "C2", "S1", "C1"),
                        cable_order=(0, 1, 2, 3, 4, 6, 5), **common),  # f_4p plays f_1p
            AxisRouting("y", 1.0, np.array(cfg["drive_lengths_y"], dtype=float), float(cfg["assist_length_y"]),
                        names=tuple(n[7:]), body_names=("A2", "S4", "C4", "S3", "C3"),
                        cable_order=tuple(range(7)), **common),
        )
        self.home = np.zeros(2)

    # -- kinematics (7.1)-(7.11) ------------------------------------------------------
    def _ik(self, P):
        """d_1 = x, d_2 = y (7.5/7.6); spans |PS_1| = s_y - y, |PS_2| = s_y + y, |PS_3| = s_x - x,
        |PS_4| = s_x + x (7.1)-(7.4); drive pieces keep their lengths."""
        N = P.shape[0]
        x, y = P[:, 0], P[:, 1]
        w, h = self.half_width, self.half_height
        px, py = (np.broadcast_to(a.pieces, (N, 5)) for a in self.axes)
        lengths = np.concatenate([px, np.stack([w - x, w + x], 1), py, np.stack([h - y, h + y], 1)], axis=1)
        return P.copy(), None, lengths

    def _jacobian(self, P):
        """J = I_2 (7.11)."""
        return np.broadcast_to(np.eye(2), (P.shape[0], 2, 2)).copy()

    def _fk(self, Q):
        """One assembly mode, p = d (7.5/7.6), if it lies in the footprint."""
        ok = self.footprint.contains(Q)
        return [Q[i:i + 1].copy() if ok[i] else np.zeros((0, 2)) for i in range(Q.shape[0])]

    def body_displacements(self, p: Any) -> np.ndarray:
        """Displacements of A1 A2 S1 S2 S3 S4 C1 C2 C3 C4 (``body_names``) along their paths,
        (7.5)/(7.6): d_1 = l_s1 = l_s2 = -l_c1 = -l_c2 = x, d_2 = l_s3 = l_s4 = -l_c3 = -l_c4 = y.
        Velocities and accelerations map the same way (7.7)-(7.10)."""
        P, single = self._poses(p)
        x, y = P[:, :1], P[:, 1:]
        return unbatch(np.concatenate([x, y, x, x, y, y, -x, -x, -y, -y], axis=1), single)

    def slider_positions(self, p: Any) -> np.ndarray:
        """s_1 = (d_1, s_y), s_2 = (d_1, -s_y), s_3 = (s_x, d_2), s_4 = (-s_x, d_2), (N, 4, 2) (Sec. 7.1.1)."""
        P, single = self._poses(p)
        return unbatch(self._slider_points(P), single)

    def _slider_points(self, P: np.ndarray) -> np.ndarray:
        x, y = P[:, 0], P[:, 1]
        w, h = np.full_like(x, self.half_width), np.full_like(x, self.half_height)
        return np.stack([np.stack([x, h], 1), np.stack([x, -h], 1), np.stack([w, y], 1), np.stack([-w, y], 1)], axis=1)

    #: cable indices (role order of ``cable_names``) of the P-slider cables x_ps3, x_ps4, y_ps1, y_ps2
    span_cables = np.array([5, 6, 12, 13])

    def _span_anchors(self, p: np.ndarray) -> np.ndarray:
        """The free spans drawn for this mechanism: P -> S3, S4 (x assist) and P -> S1, S2 (y)."""
        return self._slider_points(np.asarray(p, float)[None])[0][[2, 3, 0, 1]]  # any pose (drawing)

    # -- statics, dynamics (7.12)-(7.13), (7.40)-(7.60) --------------------------------
    def _axis_forces(self, A: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray, None]:
        tx, fx = self.axes[0].rigid(A[:, 0], F[:, 0])
        ty, fy = self.axes[1].rigid(A[:, 1], F[:, 1])
        return np.concatenate([tx, ty], axis=1), np.stack([fx, fy], axis=1), None, None, None

    def _default_travel(self) -> np.ndarray:
        """d = p (7.5/7.6): the footprint itself."""
        return np.stack([self.footprint.lower, self.footprint.upper], axis=1)

    def _statics(self, P, F, floor=None):
        """f_a = -f_e (7.13); assist f_1p = f_o2 - f_ey/4, f_2p = f_o2 + f_ey/4 (7.17/7.18/7.26);
        drive f_o1 + (k/l_1j) dl_1j with dl from (7.30); x mirrored (module docstring)."""
        return self._axis_forces(np.zeros_like(P), F)[:4] + ((P, None),)  # d = p (7.5/7.6)

    def _dynamics(self, P, V, A, F, floor=None):
        """Rigid model (7.40)-(7.60): f_a = M p_ddot - f_e (7.58/7.59). Tensions carry the inertial
        loads of every body, distributed round each belt by its constant length (7.20), i.e. the
        stiff-cable limit of the compliant model. Independent of p and v. With gravity on, only
        P's weight enters (as f_ext, base class); the other bodies are taken to move horizontally."""
        return self._axis_forces(A, F)[:4] + ((P, None),)

    @property
    def rigid_mass(self) -> float:
        """m_a + 2 m_s + 2 m_c + m_p, the diagonal of M (7.60), kg."""
        return self.axes[0].rigid_mass

    def mass_matrix(self) -> np.ndarray:
        """M of (7.60), (2, 2)."""
        return self.rigid_mass * np.eye(2)

    def _mass_matrix(self, P, include_inertia):
        m = self.rigid_mass if include_inertia else self.end_effector_mass
        return np.broadcast_to(m * np.eye(2), (P.shape[0], 2, 2)).copy()

    # -- stiffness (7.14)-(7.39) ------------------------------------------------------
    def stiffness(self, model: str = "as_printed") -> np.ndarray:
        """(k_x, k_y), N/m, from (7.32) with k = EA and k_2 = EA/l_2 (7.38); see :func:`axis_stiffness`."""
        return np.array([a.stiffness(model) for a in self.axes])

    def stiffness_matrix(self, model: str = "as_printed") -> np.ndarray:
        """K of (7.14), f_e = K dp: diag(k_x, k_y)."""
        return np.diag(self.stiffness(model))

    def static_displacement(self, f_ext: Any, model: str = "as_printed") -> np.ndarray:
        """dp = K^-1 f_e (7.14): the end-effector's deflection under a static force, actuators held."""
        F, single = as_batch(f_ext, 2, "f_ext")
        return unbatch(F / self.stiffness(model), single)

    def force_limits(self, f_min: float = 0.0, f_max: float | None = None) -> ForceLimits:
        """Ranges of f_e per axis for tensions in [f_min, f_max] (f_max None: cables.max_tension).

        With f_min = 0 and no ceiling these are (7.33), -4 f_o2 < f_ey < 4 f_o2, and (7.34),
        -2 f_o1 l_1/(l_12 + 2 l_13) < f_ey < 2 f_o1 l_1/(2 l_11 + l_12); x is mirrored.
        """
        f_min = finite_scalar(f_min, "f_min", minimum=0.0)
        if f_max is None:
            f_max = float(self.config["max_tension"])
        else:
            try:
                f_max = float(f_max)  # math.inf: no ceiling, the thesis's (7.33)/(7.34)
            except (TypeError, ValueError) as exc:
                raise InputError(f"f_max must be a number, got {f_max!r}") from exc
        if math.isnan(f_max) or f_max < f_min:
            raise InputError(f"f_max ({f_max}) must be >= f_min ({f_min})")
        lims = [a.force_limits(f_min, f_max) for a in self.axes]
        fa = float(self.config["max_actuator_force"])
        return ForceLimits(np.array([l[0] for l in lims]), np.array([l[1] for l in lims]),
                           np.array([[-fa, fa], [-fa, fa]]))

    def _force_box(self, P, f_min, f_max):
        """The cable force set is -(the box of sustainable f_e): axis generators, the same at every
        pose (the P-slider spans stay orthogonal, assumption 4 of Sec. 7.2)."""
        box = self.force_limits(f_min, f_max).box
        N = P.shape[0]
        c = np.zeros((N, 2))
        G = np.broadcast_to(np.eye(2), (N, 2, 2)).copy()
        return c, G, np.broadcast_to(-box[:, 1], (N, 2)).copy(), np.broadcast_to(-box[:, 0], (N, 2)).copy()

    # -- vibration --------------------------------------------------------------------
    def natural_frequencies(self, p: Any, include_inertia: bool = True, model: str = "as_printed") -> Modes:
        """omega^2 = k_axis / M_axis with the actuators position-held, modes e_x and e_y.

        k_axis from (7.32) (``model`` as in :meth:`stiffness`), M_axis from (7.60) (m_p alone with
        ``include_inertia=False``). The base class's force-mode reading gives zero here (J is
        constant, the tensions do not depend on p). A lumped estimate: the exact frequencies of
        each axis's chain are :meth:`compliant_axis` ``(...).natural_frequencies()``.
        """
        P, single = self._poses(p)
        w2 = self.stiffness(model) / self._mass_matrix(P[:1], include_inertia)[0].diagonal()
        order = np.argsort(w2, kind="stable")
        N = P.shape[0]
        omega2 = np.broadcast_to(w2[order], (N, 2)).copy()
        modes = np.broadcast_to(np.eye(2)[:, order], (N, 2, 2)).copy()
        return Modes(unbatch(omega2, single), unbatch(modes, single))

    def compliant_axis(self, axis: str = "y", model: str = "as_printed") -> CompliantAxis:
        """The compliant/damped chain of one axis (7.61)-(7.84), from this config: piece stiffness
        EA/L, damping cable_damping/L, k_2 = EA/l_2. Bodies in ``body_names`` of the axis."""
        if axis not in ("x", "y"):
            raise InputError(f"axis must be 'x' or 'y', got {axis!r}")
        a = self.axes[0 if axis == "x" else 1]
        return CompliantAxis(a.chain(), model=model, sense=a.sense, names=a.names,
                             body_names=a.body_names, cable_order=a.cable_order)


__all__ = ["DEFAULT_CABLE_NAMES", "BODY_NAMES", "MODELS", "AxisRouting", "DecoupledSlider", "ForceLimits",
           "axis_stiffness", "compliance_matrix", "structure_matrix"]
