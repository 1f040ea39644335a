"""State estimate from what a robot measures (issue 12 §1): a stretch-aware forward kinematics.

A robot knows its actuator positions q and spring-carriage deformations delta (encoders) and
its cable tensions T (load cells), not where the end-effector is. Each cable j is longer than
the rigid one the routing assumes by its elastic stretch (:mod:`cableloop_sim.compensation`)

    e_j = (T_j - T_oj) l_j / EA,

so the measured coordinates are the routing (``Mechanism._routing``) at lengths L_j(p) - e_j:

    (q, delta) = R(p, L(p) - e(T)).

The estimate p^ is the weighted least-squares solution of that relation (Gauss-Newton; one
equation per actuator and spring, so the spring-loaded robots have 2 n equations for n
unknowns and the spools m for d): the exact inverse of the stretch compensation, FK(IK(p)) = p
when the tensions are those the compensation planned with. Its covariance is
(J^T C^-1 J)^-1, with J = d(q, delta)/dp and C the measurement covariance: each encoder's
variance (noise^2 + resolution^2/12) plus the load cells' variance carried through the stretch
(dR/dL diag(l/EA)^2 dR/dL^T). That is the spread of the estimate from sensor noise only; what
the model gets wrong (the robot as built) is a bias it cannot see (calibration:
:mod:`cableloop_sim.calibration`).

No ROS here: the kinematics node publishes :meth:`StateEstimator.estimate` on
``/cableloop/ee_estimate``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._arrays import as_batch
from .compensation import StretchCompensation
from .errors import InputError, SolverError

#: encoder standard deviation assumed when the config declares none (m): keeps the covariance
#: positive definite for ideal sensors (a 1e-7 m encoder count is finer than any robot's)
ENCODER_FLOOR = 1e-7


@dataclass(frozen=True)
class Estimate:
    """One estimate: ``position`` (dof,), its ``covariance`` (dof, dof) from sensor noise, the
    weighted ``residual`` RMS of the measured coordinates (in encoder standard deviations: about
    1 when the model fits the robot) and the Gauss-Newton ``iterations``."""

    position: np.ndarray
    covariance: np.ndarray
    residual: float
    iterations: int


def sensor_std(config: Any) -> tuple[float, float]:
    """(encoder std m, load-cell std N) declared by a config's ``sensors`` section: noise and
    quantisation (resolution / sqrt(12)); the encoders floored at :data:`ENCODER_FLOOR`."""
    def std(prefix: str) -> float:
        noise = float(config.get(f"{prefix}_noise", 0.0) or 0.0)
        res = float(config.get(f"{prefix}_resolution", 0.0) or 0.0)
        return float(np.hypot(noise, res / np.sqrt(12.0)))
    return max(std("encoder"), ENCODER_FLOOR), std("load_cell")


class StateEstimator:
    """Stretch-aware forward kinematics of ``mech`` (see the module doc).

    ``compensation``: the stretch model (elastic lengths, EA, T_o); None builds the default
    :class:`StretchCompensation` (NotApplicableError where the routing is unknown).
    ``encoder_std`` (m) / ``load_cell_std`` (N): the sensors' standard deviations; None: from the
    config (:func:`sensor_std`)."""

    def __init__(self, mech: Any, compensation: StretchCompensation | None = None,
                 encoder_std: float | None = None, load_cell_std: float | None = None):
        self.mech = mech
        self.compensation = StretchCompensation(mech) if compensation is None else compensation
        enc, cell = sensor_std(mech.config)
        self.encoder_std = float(enc if encoder_std is None else encoder_std)
        self.load_cell_std = float(cell if load_cell_std is None else load_cell_std)
        if not (np.isfinite(self.encoder_std) and self.encoder_std > 0):
            raise InputError(f"encoder_std must be positive (m), got {encoder_std!r}")
        if not (np.isfinite(self.load_cell_std) and self.load_cell_std >= 0):
            raise InputError(f"load_cell_std must be >= 0 (N), got {load_cell_std!r}")
        self.n_act, self.n_spring = len(mech.actuator_names), len(mech.spring_names)
        self._last: np.ndarray | None = None

    # ------------------------------------------------------------------ model
    def coordinates(self, P: np.ndarray, stretch: np.ndarray) -> np.ndarray:
        """The measured coordinates (q, delta) (N, n_act + n_spring) the routing gives at poses
        P (N, dof) for cables stretched by ``stretch`` (N, m)."""
        mech = self.mech
        q, delta = mech._routing(P, mech._ik(P)[2] - stretch)
        return q if delta is None else np.concatenate([q, delta], axis=1)

    def _jacobian(self, P: np.ndarray, stretch: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(coordinates (N, k), d coordinates / dp (N, k, dof)) by central differences, all
        perturbed poses in one batch."""
        N, d = P.shape
        steps = np.concatenate([np.zeros((1, d)), h * np.eye(d), -h * np.eye(d)])  # (1 + 2d, d)
        Q = (P[:, None, :] + steps[None]).reshape(-1, d)
        E = np.repeat(stretch, 1 + 2 * d, axis=0)
        c = self.coordinates(Q, E).reshape(N, 1 + 2 * d, -1)
        J = (c[:, 1:1 + d] - c[:, 1 + d:]).transpose(0, 2, 1) / (2 * h)
        return c[:, 0], J

    def measurement_covariance(self, P: np.ndarray) -> np.ndarray:
        """C (N, k, k): encoder variance on the diagonal plus the load cells' through the stretch."""
        N = P.shape[0]
        k = self.n_act + self.n_spring
        C = np.broadcast_to(self.encoder_std ** 2 * np.eye(k), (N, k, k)).copy()
        if self.load_cell_std > 0:
            comp = self.compensation
            m = len(self.mech.cable_names)
            h = 1e-6 * self.mech.footprint.scale
            base = self.coordinates(P, np.zeros((N, m)))
            dR = np.stack([(self.coordinates(P, np.broadcast_to(-h * np.eye(m)[j], (N, m))) - base) / h
                           for j in range(m)], axis=-1)  # d coords / d L_j  (N, k, m)
            s = comp.elastic_lengths / comp.cable_stiffness * self.load_cell_std  # de_j per load cell std
            G = dR * s[None, None, :]
            C += G @ G.transpose(0, 2, 1)
        return C

    # ------------------------------------------------------------------ estimate
    def estimate_batch(self, actuator_positions: Any, spring_deformations: Any = None, tensions: Any = None,
                       guess: Any = None, max_iter: int = 20) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`estimate`: (positions (N, dof), covariances (N, dof, dof), residual
        RMS (N,)). ``tensions`` None: the cables at their planned home tensions (no stretch)."""
        mech = self.mech
        q, _ = as_batch(actuator_positions, self.n_act, "actuator_positions")
        N = q.shape[0]
        if self.n_spring:
            if spring_deformations is None:
                raise InputError(f"{mech.name}: the estimate needs the spring deformations (carriage encoders)")
            delta = np.broadcast_to(as_batch(spring_deformations, self.n_spring, "spring_deformations")[0],
                                    (N, self.n_spring))
            y = np.concatenate([q, delta], axis=1)
        else:
            y = q
        m = len(mech.cable_names)
        if tensions is None:
            stretch = np.zeros((N, m))
        else:
            T = np.broadcast_to(as_batch(tensions, m, "tensions")[0], (N, m))
            stretch = np.atleast_2d(self.compensation.stretch(T))
        if not np.all(np.isfinite(y)) or not np.all(np.isfinite(stretch)):
            raise InputError("the measurements are not finite")
        P = (np.broadcast_to(mech.home, (N, mech.dof)) if guess is None
             else np.broadcast_to(as_batch(guess, mech.dof, "guess")[0], (N, mech.dof))).copy()
        scale = mech.footprint.scale
        h = 1e-7 * scale
        for it in range(1, max_iter + 1):
            P = mech._pull_inside(P)
            c, J = self._jacobian(P, stretch, h)
            r = c - y
            step = np.linalg.lstsq(J[0], r[0], rcond=None)[0][None] if N == 1 else _lstsq(J, r)
            size = np.linalg.norm(step, axis=1)
            step *= np.minimum(1.0, 0.1 * scale / np.maximum(size, 1e-300))[:, None]  # trust region
            P = P - step
            if np.all(size < 1e-12 * scale):
                break
        else:
            if not np.all(np.isfinite(P)):
                raise SolverError(f"{mech.name}: the state estimate did not converge")
        c, J = self._jacobian(P, stretch, h)
        C = self.measurement_covariance(P)
        Ci = np.linalg.inv(C)
        info = J.transpose(0, 2, 1) @ Ci @ J
        cov = np.linalg.inv(info)
        r = c - y
        chi2 = np.einsum("nk,nkl,nl->n", r, Ci, r)
        dof_r = max(y.shape[1] - mech.dof, 1)
        return P, 0.5 * (cov + cov.transpose(0, 2, 1)), np.sqrt(chi2 / dof_r), it

    def estimate(self, actuator_positions: Any, spring_deformations: Any = None, tensions: Any = None,
                 guess: Any = None) -> Estimate:
        """The end-effector position from one set of encoder readings (actuators ``q``, springs
        ``delta`` by the mechanism's names) and load-cell tensions (by ``cable_names``), seeded
        at ``guess`` (default: the previous estimate, else home)."""
        if guess is None:
            guess = self._last
        P, cov, res, it = self.estimate_batch(actuator_positions, spring_deformations, tensions, guess)
        if not np.all(np.isfinite(P)):
            self._last = None
            raise SolverError(f"{self.mech.name}: the state estimate is not finite")
        self._last = P[0].copy()
        return Estimate(P[0], cov[0], float(res[0]), int(it))

    def reset(self) -> None:
        """Forget the previous estimate (the next one starts from home)."""
        self._last = None


def _lstsq(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Least-squares steps J dx = r for a batch, by the normal equations (J is tall or square)."""
    JtJ = J.transpose(0, 2, 1) @ J
    reg = 1e-14 * np.trace(JtJ, axis1=1, axis2=2)[:, None, None] * np.eye(J.shape[2])[None]
    return np.linalg.solve(JtJ + reg, np.einsum("nki,nk->ni", J, r)[..., None])[..., 0]


class OuterLoop:
    """The optional outer loop (issue 12 §1): a slow, bounded integral correction of the commanded
    pose from the estimate's error,

        c <- clip(c + gain dt (p_ref - p_est), |c| <= limit),

    integrated only while the reference rests (a moving reference's lag is not a model error),
    and held otherwise. The set-points are then those of p_ref + c
    (:attr:`cableloop_sim.reference.ReferenceGenerator.correction`). With ``gain`` well below the
    closed inner loops' bandwidth (servo and cables: tens of Hz) it is a first-order lag of time
    constant 1/gain on the static error and cannot excite them; ``limit`` bounds what a wrong
    estimate can do. It removes what the estimate sees (servo deflection, tensions that differ
    from the plan): a model error the estimate shares (a misplaced pulley) needs calibration."""

    def __init__(self, dof: int, gain: float = 1.0, limit: float = 0.005):
        self.correction = np.zeros(int(dof))
        self.set_gains(gain, limit)

    def set_gains(self, gain: float, limit: float) -> None:
        if not (np.isfinite(gain) and gain >= 0):
            raise InputError(f"outer loop gain must be >= 0 (1/s), got {gain!r}")
        if not (np.isfinite(limit) and limit >= 0):
            raise InputError(f"outer loop limit must be >= 0 (m), got {limit!r}")
        self.gain, self.limit = float(gain), float(limit)
        self._clip()

    def update(self, reference: Any, estimate: Any, dt: float, resting: bool = True) -> np.ndarray:
        """One integration step of ``dt`` s; returns the correction (m)."""
        err = np.asarray(reference, float) - np.asarray(estimate, float)
        if resting and dt > 0 and np.all(np.isfinite(err)):
            self.correction = self.correction + self.gain * min(float(dt), 0.1) * err  # a long gap is one 0.1 s step
            self._clip()
        return self.correction.copy()

    def _clip(self) -> None:
        n = float(np.linalg.norm(self.correction))
        if n > self.limit:
            self.correction *= self.limit / n

    @property
    def saturated(self) -> bool:
        return bool(np.linalg.norm(self.correction) >= self.limit * (1 - 1e-9)) and self.limit > 0

    def reset(self) -> None:
        self.correction = np.zeros_like(self.correction)
