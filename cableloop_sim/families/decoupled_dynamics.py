"""Compliant and damped dynamics of one axis of the decoupled mechanism (Sec. 7.2.3-7.2.4).

The y axis is a chain of six bodies on cables (Fig. 7.4), coordinates
``z = [y, y_a2, y_s4, y_c4, y_s3, y_c3]``, every one measured so that it moves like P when the
cables are rigid (for the connectors this is y_c = -l_c of 7.6). Drive pieces, in belt order:
A2S4 (k_y1), S4C4 (k_y2), C4S3 (k_y3), S3C3 (k_y4), C3A2 (k_y5), each with tension
f_o1 + k (z_ahead - z_behind) + c (...) (7.63)-(7.67). The assist halves carry
f_1p = f_o2 + k_2 e + c_2 e_dot and f_2p = f_o2 - k_2 e - c_2 e_dot (7.61)/(7.62); P feels
2 f_1p - 2 f_2p (7.68), each connector f_2p - f_1p (7.69)/(7.70).

Two models, selected by ``model``:

* ``"as_printed"``: e = y_c4 + y_c3 - y, exactly (7.61)-(7.77). Its coupling is not reciprocal
  (P sees 4 k_2 per unit y_c, a connector 2 k_2 per unit y), its rigid limit puts every
  intermediate body at y/2 with an actuator force (m_p + m_c + m_s + m_a/2) y_ddot instead of
  (7.60)'s (m_a + 2m_s + 2m_c + m_p) y_ddot, and its static deflection is twice the first member
  of (7.31).
* ``"corrected"``: e = y_c4 + y_c3 - 2y. Half 1 holds two strands of the span P-S1 (the factor 2
  of 7.41/7.68), so moving P by y shortens it by 2y; this is the kinematics of (7.6) and of the
  first member of (7.31). Nothing else changes: the matrix D of (7.81) and the left-hand side of
  (7.84) are as printed, their right-hand sides double. The model is then Lagrangian (symmetric
  stiffness, energy-conserving without damping), its rigid limit is (7.6)/(7.60) and its static
  deflection is the first member of (7.31).

The actuator force is (7.78), m_a y_ddot_a2 = f_a2 + f_A2s4 - f_c3A2, in the project's sign
(the one of 7.51/7.59); (7.79) and (7.83) print its negative.

Harmonic steady state for a prescribed y = Y sin(wt): every body z_j = |Z_j| sin(wt + arg Z_j)
with the phasor Z_j solving the five equations of P, C4, C3, S4, S3 (a real solve Dy = y_d
without damping, 7.81; a complex solve with damping, equivalent to the ten equations of 7.84).
The x axis is the same chain (A1, S2, C2, S1, C1 for A2, S4, C4, S3, C3, ``sense`` = -1 for
the tensions, see :mod:`cableloop_sim.families.decoupled`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from scipy import linalg as sla
from scipy.integrate import solve_ivp

from .._arrays import finite_scalar
from ..errors import InputError, SolverError

MODELS = ("as_printed", "corrected")

#: Coordinates of the chain and the thesis's y of (7.81): [y_a2o, y_s4o, y_c4o, y_s3o, y_c3o].
Y_BODIES = ("A2", "S4", "C4", "S3", "C3")
Y_CABLES = ("y_a2s4", "y_s4c4", "y_c4s3", "y_s3c3", "y_c3a2", "y_ps1", "y_ps2")

# Body indices in z = [p, a, s_b, c_b, s_a, c_a].
_P, _A, _SB, _CB, _SA, _CA = range(6)
_PIECES = ((_A, _SB), (_SB, _CB), (_CB, _SA), (_SA, _CA), (_CA, _A))  # (behind, ahead), belt order
_ROWS = (_P, _SB, _CB, _SA, _CA)  # equations solved for a prescribed P: 7.73, 7.76, 7.74, 7.77, 7.75
_FREE = _ROWS  # bodies integrated when the actuator's motion is prescribed
_V84 = (0, 2, 4, 1, 3)  # the unknowns of (7.84), (a2, c4, c3, s4, s3), from the order of (7.81)


def check_model(model: str) -> str:
    if model not in MODELS:
        raise InputError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    return model


@dataclass(frozen=True)
class ChainParameters:
    """Stiffnesses k_y1..k_y5 and k_2 (N/m), dampings c_y1..c_y5 and c_2 (N s/m), masses (kg) and
    preloads (N) of one axis (Fig. 7.4). The preloads only offset the tensions."""

    k_drive: tuple[float, ...]
    k_assist: float
    c_drive: tuple[float, ...] = (0.0,) * 5
    c_assist: float = 0.0
    m_p: float = 1.0
    m_a: float = 1.0
    m_s: float = 1.0
    m_c: float = 1.0
    drive_preload: float = 0.0
    assist_preload: float = 0.0

    def __post_init__(self) -> None:
        for name in ("k_drive", "c_drive"):
            v = getattr(self, name)
            if len(v) != 5:
                raise InputError(f"{name} must have 5 entries (pieces 1..5 of Fig. 7.4), got {len(v)}")
        for f in fields(self):
            vals = np.atleast_1d(np.asarray(getattr(self, f.name), dtype=float))
            if not np.all(np.isfinite(vals)):
                raise InputError(f"{f.name} must be finite, got {getattr(self, f.name)!r}")
            if f.name.startswith("k_") and np.any(vals <= 0):
                raise InputError(f"{f.name} must be > 0, got {getattr(self, f.name)!r}")
            if (f.name.startswith(("c_", "m_")) or f.name.endswith("preload")) and np.any(vals < 0):
                raise InputError(f"{f.name} must be >= 0, got {getattr(self, f.name)!r}")
        if self.m_p <= 0:
            raise InputError(f"m_p must be > 0, got {self.m_p!r}")

    @classmethod
    def uniform(cls, k: float, c: float = 0.0, m: float = 1.0) -> "ChainParameters":
        """Every cable segment k and c, every body m (the thesis's simulations, Figs. 7.5-7.9)."""
        return cls((k,) * 5, k, (c,) * 5, c, m, m, m, m)

    def scaled(self, stiffness: float = 1.0, damping: float = 1.0) -> "ChainParameters":
        """All stiffnesses times ``stiffness``, all dampings times ``damping`` (rigid limits)."""
        return ChainParameters(tuple(stiffness * k for k in self.k_drive), stiffness * self.k_assist,
                               tuple(damping * c for c in self.c_drive), damping * self.c_assist,
                               self.m_p, self.m_a, self.m_s, self.m_c, self.drive_preload, self.assist_preload)


#: y_p = sin(2 pi t) m (the caption of Fig. 7.5 prints "sin(2 w t)"; Sec. 7.2.4.2 says sin(2 pi t)).
THESIS_OMEGA = 2 * math.pi
THESIS_FIGURES: dict[str, ChainParameters] = {
    "7.5": ChainParameters.uniform(1e4),
    "7.6": ChainParameters.uniform(300.0),
    "7.7": ChainParameters.uniform(300.0),
    "7.8": ChainParameters.uniform(300.0, c=1.0),
    "7.9": ChainParameters.uniform(300.0, c=1.0),
}


@dataclass(frozen=True)
class HarmonicSolution:
    """Steady state for y = Y sin(wt) (7.80): body j moves |Z_j| sin(wt + arg Z_j).

    Shapes: a scalar ``omega`` gives phasors (5,), force (), tensions (7,); an array of n
    frequencies adds a leading axis n. Bodies in the order of ``body_names`` (y of 7.81).
    """

    omega: np.ndarray
    amplitude: float
    model: str
    body_names: tuple[str, ...]
    cable_names: tuple[str, ...]
    phasors: np.ndarray  # complex
    force_phasor: np.ndarray  # complex, actuator force (7.78)
    tension_phasors: np.ndarray  # complex, tension increments, cable order
    preloads: np.ndarray  # (7,), cable order

    @property
    def amplitudes(self) -> np.ndarray:
        return np.abs(self.phasors)

    @property
    def phases(self) -> np.ndarray:
        """phi_j of y_j = y_jo sin(wt + phi_j), rad (arctan(v_s, v_c) of Sec. 7.2.4.2)."""
        return np.angle(self.phasors)

    @property
    def force_amplitude(self) -> np.ndarray:
        return np.abs(self.force_phasor)

    @property
    def force_phase(self) -> np.ndarray:
        return np.angle(self.force_phasor)

    def _at(self, Z: np.ndarray, t: Any) -> np.ndarray:
        """Im(Z e^{iwt}): shape omega + (T,) + Z's own axes (names last, as everywhere)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        w = np.asarray(self.omega, dtype=float)
        extra = Z.ndim - w.ndim
        e = np.exp(1j * w[..., None] * t).reshape(w.shape + t.shape + (1,) * extra)
        return np.imag(np.expand_dims(Z, w.ndim) * e)

    def displacements(self, t: Any) -> np.ndarray:
        """Body displacements at times t, (..., T, 5)."""
        return self._at(self.phasors, t)

    def end_effector(self, t: Any) -> np.ndarray:
        """y(t) = Y sin(wt), (..., T)."""
        return self._at(np.full(np.shape(self.omega), self.amplitude + 0j), t)

    def actuator_force(self, t: Any) -> np.ndarray:
        """f_a2(t), N, (..., T) (Figs. 7.7/7.9 up to the sign printed in 7.83)."""
        return self._at(self.force_phasor, t)

    def tensions(self, t: Any) -> np.ndarray:
        """Cable tensions (preload + increment) at times t, (..., T, 7)."""
        return self.preloads + self._at(self.tension_phasors, t)


@dataclass(frozen=True)
class TimeResponse:
    """A time-domain integration: P's motion, the bodies (T, 5), the actuator force, tensions (T, 7)."""

    t: np.ndarray
    end_effector: np.ndarray
    bodies: np.ndarray
    actuator_force: np.ndarray
    tensions: np.ndarray


class CompliantAxis:
    """One axis as a chain of elastic, damped cables (7.61)-(7.79); see the module docstring."""

    def __init__(self, params: ChainParameters, model: str = "as_printed", sense: float = 1.0,
                 names: tuple[str, ...] = Y_CABLES, body_names: tuple[str, ...] = Y_BODIES,
                 cable_order: tuple[int, ...] = tuple(range(7))):
        self.params = params
        self.model = check_model(model)
        self.sense = float(sense)
        self.cable_names = tuple(names)
        self.body_names = tuple(body_names)
        self.coordinates = ("P",) + self.body_names
        self._order = list(cable_order)
        beta = 1.0 if model == "as_printed" else 2.0  # coefficient of y in the assist elongation
        G = np.zeros((7, 6))  # elongations of the 7 segments (model order) per unit z
        for j, (behind, ahead) in enumerate(_PIECES):
            G[j, ahead], G[j, behind] = 1.0, -1.0
        G[5, [_CB, _CA]], G[5, _P] = 1.0, -beta
        G[6] = -G[5]
        self._G = G
        p = params
        self._k = np.array(list(p.k_drive) + [p.k_assist] * 2)
        self._c = np.array(list(p.c_drive) + [p.c_assist] * 2)
        w = np.zeros(6)  # generalised force of f_1p - f_2p: 2 on P (7.68), -1 on each connector
        w[_P], w[_CB], w[_CA] = 2.0, -1.0, -1.0
        Gd = G[:5]
        self.K = Gd.T @ (self._k[:5, None] * Gd) - np.outer(w, 2 * p.k_assist * G[5])
        self.C = Gd.T @ (self._c[:5, None] * Gd) - np.outer(w, 2 * p.c_assist * G[5])
        self.M = np.diag([p.m_p, p.m_a, p.m_s, p.m_c, p.m_s, p.m_c])
        pre = np.array([p.drive_preload] * 5 + [p.assist_preload] * 2)
        self.preloads = self._to_cable_order(pre)

    def __repr__(self) -> str:
        return f"<CompliantAxis {self.model} bodies {' '.join(self.body_names)}>"

    # -- forces ------------------------------------------------------------------------
    def _to_cable_order(self, x: np.ndarray) -> np.ndarray:
        out = np.empty_like(x)
        out[..., self._order] = x
        return out

    def tensions(self, z: Any, z_dot: Any) -> np.ndarray:
        """Tensions (7.61)-(7.67) in cable order for coordinates z = [y, y_a2, y_s4, y_c4, y_s3,
        y_c3] and their rates, (..., 6) -> (..., 7)."""
        z, zd = np.asarray(z, dtype=float), np.asarray(z_dot, dtype=float)
        inc = self.sense * (self._k * (z @ self._G.T) + self._c * (zd @ self._G.T))
        return self.preloads + self._to_cable_order(inc)

    def actuator_force(self, z: Any, z_dot: Any, z_ddot: Any) -> np.ndarray:
        """f_a2 from (7.78): m_a y_ddot_a2 - f_A2s4 + f_c3A2 (the negative of 7.79 as printed)."""
        z, zd, zdd = (np.asarray(v, dtype=float) for v in (z, z_dot, z_ddot))
        return self.params.m_a * zdd[..., _A] + z @ self.K[_A] + zd @ self.C[_A]

    # -- the thesis's systems ---------------------------------------------------------------
    def _beta(self) -> float:
        return 1.0 if self.model == "as_printed" else 2.0

    def thesis_undamped_system(self, omega: float, amplitude: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """(D, y_d) of (7.81) with D's rows d_1..d_5 as printed, damping neglected. y_d has the five
        entries Y[4k_2 - m_p w^2, -2k_2, -2k_2, 0, 0] (printed with four), doubled in k_2 for
        ``corrected``. Unknowns y = [y_a2o, y_s4o, y_c4o, y_s3o, y_c3o]."""
        w2 = _omega(omega) ** 2
        p, (k1, k2, k3, k4, k5), ka = self.params, self.params.k_drive, self.params.k_assist
        D = np.array([
            [0.0, 0.0, 4 * ka, 0.0, 4 * ka],
            [0.0, k2, -k3 - k2 - 2 * ka + p.m_c * w2, k3, -2 * ka],
            [k5, 0.0, -2 * ka, k4, -k5 - k4 - 2 * ka + p.m_c * w2],
            [k1, -k2 - k1 + p.m_s * w2, k2, 0.0, 0.0],
            [0.0, 0.0, k3, -k4 - k3 + p.m_s * w2, k4],
        ])
        b = self._beta()
        y_d = amplitude * np.array([4 * b * ka - p.m_p * w2, -2 * b * ka, -2 * b * ka, 0.0, 0.0])
        return D, y_d

    def thesis_damped_system(self, omega: float, amplitude: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """([M_s M_c], u) of (7.84), unknowns [v_s; v_c] with v_s = (y_o sin phi) and
        v_c = (y_o cos phi) of (a2, c4, c3, s4, s3). Rows interleave each body's sin and cos
        equations, as the printed m_s/m_c vectors do, so the right-hand side is interleaved too
        (printed as [u_s; u_c]); m_s1 (six entries) and m_s4 (four) are read with five."""
        w = _omega(omega)
        p, ka, ca = self.params, self.params.k_assist, self.params.c_assist
        k1, k2, k3, k4, k5 = p.k_drive
        c1, c2, c3, c4, c5 = p.c_drive
        ms = [w * np.array([0, -4 * ca, -4 * ca, 0, 0]), np.array([0, 4 * ka, 4 * ka, 0, 0]),
              w * np.array([0, c3 + c2 + 2 * ca, 2 * ca, -c2, -c3]),
              np.array([0, -(k3 + k2 + 2 * ka) + p.m_c * w**2, -2 * ka, k2, k3]),
              w * np.array([-c5, 2 * ca, c5 + c4 + 2 * ca, 0, -c4]),
              np.array([k5, -2 * ka, -(k5 + k4 + 2 * ka) + p.m_c * w**2, 0, k4]),
              w * np.array([-c1, -c2, 0, c2 + c1, 0]),
              np.array([k1, k2, 0, -(k2 + k1) + p.m_s * w**2, 0]),
              w * np.array([0, -c3, -c4, 0, c4 + c3]),
              np.array([0, k3, k4, 0, -(k4 + k3) + p.m_s * w**2])]
        Ms = np.array(ms, dtype=float)
        Mc = np.empty_like(Ms)
        Mc[0::2], Mc[1::2] = Ms[1::2], -Ms[0::2]  # m_c(2i-1) = m_s(2i), m_c(2i) = -m_s(2i-1)
        b = self._beta()
        u = amplitude * np.array([4 * b * ka - p.m_p * w**2, 4 * b * ca * w, -2 * b * ka, -2 * b * ca * w,
                                  -2 * b * ka, -2 * b * ca * w, 0, 0, 0, 0])
        return np.hstack([Ms, Mc]), u

    # -- steady state -------------------------------------------------------------------------
    def harmonic(self, omega: Any, amplitude: float = 1.0) -> HarmonicSolution:
        """Steady state for y = Y sin(wt), w >= 0 a scalar or a 1-D array (7.80)-(7.84).

        Solves the equations of P, S4, C4, S3, C3 for the phasors of A2, S4, C4, S3, C3 (complex,
        so damping gives the phases of 7.84; without damping every phase is 0 or pi, as 7.81),
        then the actuator force from (7.78).
        """
        w = np.asarray(omega, dtype=float)
        if w.ndim > 1 or w.size == 0 or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise InputError(f"omega must be a finite scalar or 1-D array of values >= 0, got {omega!r}")
        Y = finite_scalar(amplitude, "amplitude")
        ws = np.atleast_1d(w)
        S = self.K[None] - ws[:, None, None] ** 2 * self.M[None] + 1j * ws[:, None, None] * self.C[None]
        A = S[:, list(_ROWS)][:, :, 1:]
        rhs = -S[:, list(_ROWS), _P] * Y
        cond = np.linalg.cond(A)
        if np.any(~np.isfinite(cond) | (cond > 1e13)):
            bad = ws[np.argmax(np.where(np.isfinite(cond), cond, np.inf))]
            raise SolverError(f"the chain cannot follow y = Y sin(wt) at w = {bad} rad/s: the equations "
                              "(7.81) are singular there (an anti-resonance with P held)")
        u = np.linalg.solve(A, rhs[..., None])[..., 0]
        Z = np.concatenate([np.full((ws.size, 1), Y + 0j), u], axis=1)
        f_a = np.einsum("nj,nj->n", S[:, _A, :], Z)
        inc = self.sense * (self._k + 1j * ws[:, None] * self._c) * (Z @ self._G.T)
        tens = self._to_cable_order(inc)
        sq = (lambda x: x[0]) if w.ndim == 0 else (lambda x: x)
        return HarmonicSolution(w if w.ndim else np.asarray(float(w)), Y, self.model, self.body_names,
                                self.cable_names, sq(u), sq(f_a), sq(tens), self.preloads)

    # -- time domain --------------------------------------------------------------------------
    def simulate(self, omega: float, amplitude: float = 1.0, t_end: float = 10.0, initial: str = "rest",
                 t_eval: Any = None, rtol: float = 1e-10, atol: float = 1e-12) -> TimeResponse:
        """Integrate the chain with the actuator moving as the harmonic solution says
        (y_a2(t) = Im(Z_a2 e^{iwt}), a position-held actuator) and P free, from rest
        (``initial="rest"``) or from the steady state at t = 0 (``"steady"``): P should settle on
        Y sin(wt) and every body on its phasor, the actuator force on (7.78)'s (scipy solve_ivp)."""
        w = _omega(omega)
        t_end = finite_scalar(t_end, "t_end")
        if t_end <= 0:
            raise InputError(f"t_end must be > 0, got {t_end}")
        if initial not in ("rest", "steady"):
            raise InputError(f"initial must be 'rest' or 'steady', got {initial!r}")
        p = self.params
        if min(p.m_a, p.m_s, p.m_c) <= 0:
            raise InputError("time integration needs every body mass > 0 (m_a, m_s, m_c)")
        sol = self.harmonic(w, amplitude)
        Za = complex(sol.phasors[0])
        F = list(_FREE)
        Minv = 1.0 / np.diag(self.M)[F]
        Kff, Cff = self.K[np.ix_(F, F)], self.C[np.ix_(F, F)]
        Kfa, Cfa = self.K[F, _A], self.C[F, _A]

        def actuator(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            e = Za * np.exp(1j * w * np.asarray(t))
            return np.imag(e), np.imag(1j * w * e), np.imag(-(w**2) * e)

        def rhs(t: float, x: np.ndarray) -> np.ndarray:
            ya, va, _ = actuator(t)
            q, v = x[:5], x[5:]
            return np.concatenate([v, Minv * -(Kff @ q + Cff @ v + Kfa * ya + Cfa * va)])

        if initial == "rest":
            x0 = np.zeros(10)
        else:
            Zf = np.concatenate([[amplitude + 0j], sol.phasors[1:]])
            x0 = np.concatenate([np.imag(Zf), np.imag(1j * w * Zf)])
        t_eval = np.linspace(0.0, t_end, 2001) if t_eval is None else np.asarray(t_eval, dtype=float)
        res = solve_ivp(rhs, (0.0, t_end), x0, method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol)
        if not res.success:
            raise SolverError(f"time integration failed: {res.message}")
        t = res.t
        ya, va, aa = actuator(t)
        z = np.zeros((t.size, 6))
        zd = np.zeros((t.size, 6))
        zdd = np.zeros((t.size, 6))
        z[:, F], zd[:, F] = res.y[:5].T, res.y[5:].T
        z[:, _A], zd[:, _A], zdd[:, _A] = ya, va, aa
        return TimeResponse(t, z[:, _P], z[:, 1:], self.actuator_force(z, zd, zdd), self.tensions(z, zd))

    # -- small vibrations, statics -------------------------------------------------------------
    def natural_frequencies(self) -> np.ndarray:
        """omega^2 of the chain with the actuator held and P free, ascending (infinite ones of
        massless bodies dropped). Real for ``corrected``; complex values are returned as such."""
        F = list(_FREE)
        ev = sla.eigvals(self.K[np.ix_(F, F)], self.M[np.ix_(F, F)])
        ev = ev[np.isfinite(ev)]
        if np.all(np.abs(ev.imag) <= 1e-9 * np.abs(ev).max()):
            return np.sort(ev.real)
        return np.sort_complex(ev)

    def static_compliance(self) -> float:
        """dy/df_ey at P with the actuator held: 1/k_y. ``corrected`` gives the first member of
        (7.31), ``as_printed`` twice that (neither is the last member used by 7.32)."""
        F = list(_FREE)
        u = np.linalg.solve(self.K[np.ix_(F, F)], np.eye(5)[0])
        return float(u[0])


def _omega(omega: Any) -> float:
    w = finite_scalar(omega, "omega")
    if w < 0:
        raise InputError(f"omega must be >= 0, got {w}")
    return w


__all__ = ["MODELS", "THESIS_FIGURES", "THESIS_OMEGA", "ChainParameters", "CompliantAxis", "HarmonicSolution",
           "TimeResponse", "check_model"]
