"""Stretch compensation (issue 12 §1): actuator set-points that include the cables' elastic stretch.

The rigid inverse kinematics puts the end-effector at p only if the cables keep the lengths they
had when the robot was assembled, at the reference pose P_o under its static tensions T_o (the
simulator sets its natural lengths so, :mod:`cableloop_sim.physics.builder`; on hardware the
encoders are zeroed there). A cable j of axial stiffness EA (config ``cable_stiffness``) whose
stretching length is l_j carries T_j only when it is longer than at P_o by

    e_j = (T_j - T_oj) l_j / EA,

so with the end-effector at p each cable must behave as a rigid one of length L_j(p) - e_j
(L_j the model's cable length, ``inverse_kinematics(p).cable_lengths``). The actuator positions
and spring deformations that hold that are the family's routing evaluated at those lengths
(``Mechanism._routing``, the same relation the inverse kinematics uses: n_a = alpha_a l_m +
beta_a delta for the spring-loaded loops, q = L(P_o) - L for the spools, the loop closure (2.2)
for the 3-loop mechanism).

Stretching length l_j: every piece of these routings is a cable of constant length running through
its pulleys, so the whole piece stretches, not only its free span L_j(p) (in the simulated
robots the piece is 2-4 times its span). ``elastic_lengths`` is therefore given per cable: by
default that of the simulated robot's routing (:func:`simulated_elastic_lengths`); pass a
robot's own measured ones.

The simulator's ``reset`` keeps its own placement (``Simulator.stretch_compensation``: least squares
on MuJoCo's tendon-length Jacobian): it must place every body, the passive followers of
``planar_decoupled`` included, which this routing does not cover; the tests check that both agree.

The spring deformations the routing gives differ from the rigid ones by the stretch too; the
planned tensions are those of the rigid deformation (a k delta change of the spring force, below
0.1 % of the tensions for the shipped springs), which is the one approximation here.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ._arrays import as_batch, unbatch
from .errors import InputError, NotApplicableError


def simulated_elastic_lengths(mech: Any) -> np.ndarray:
    """The stretching length of every cable (``mech.cable_names`` order, m) in the MuJoCo model of
    ``mech`` (:mod:`cableloop_sim.physics`): its piece's natural length, or the configured one
    of a schematic route. Builds the model once (MuJoCo is imported here, not before)."""
    from .physics import build_model

    return np.array([c.elastic_length for c in build_model(mech).cables], dtype=float)


class StretchCompensation:
    """Compensates the stretch of ``mech``'s cables (see the module doc).

    ``elastic_lengths``: per cable (or one for all), m; None: :func:`simulated_elastic_lengths`.
    ``cable_stiffness``: EA, N; None: the config's ``cable_stiffness``. Raises
    NotApplicableError for a family whose routing the compensation does not know."""

    def __init__(self, mech: Any, elastic_lengths: Any = None, cable_stiffness: float | None = None):
        self.mech = mech
        m = len(mech.cable_names)
        mech._routing(mech.home[None], mech._ik(mech.home[None])[2])  # NotApplicableError if unknown
        if elastic_lengths is None:
            elastic_lengths = simulated_elastic_lengths(mech)
        lengths = np.broadcast_to(np.asarray(elastic_lengths, dtype=float), (m,)).copy()
        if not np.all(np.isfinite(lengths)) or np.any(lengths <= 0):
            raise InputError(f"elastic_lengths must be {m} positive lengths (m), got {elastic_lengths!r}")
        EA = float(mech.config["cable_stiffness"] if cable_stiffness is None else cable_stiffness)
        if not np.isfinite(EA) or EA <= 0:
            raise InputError(f"cable_stiffness must be positive, got {cable_stiffness!r}")
        self.elastic_lengths = lengths
        self.cable_stiffness = EA
        #: T_o: the static tensions at P_o, where the rigid inverse kinematics is exact
        self.home_tensions = np.maximum(np.nan_to_num(np.asarray(mech.statics(mech.home).tensions, float)), 0.0)

    def stretch(self, tensions: Any) -> np.ndarray:
        """e_j = (T_j - T_oj) l_j / EA (m) for tensions by ``mech.cable_names`` (a slack cable
        counts as 0 N), one set (m,) or a batch (N, m)."""
        T, single = as_batch(tensions, len(self.mech.cable_names), "tensions")
        e = (np.maximum(T, 0.0) - self.home_tensions) * self.elastic_lengths / self.cable_stiffness
        return unbatch(e, single)

    def coordinates(self, p: Any, tensions: Any) -> tuple[np.ndarray, np.ndarray | None]:
        """(actuator positions, spring deformations or None) that hold the end-effector at p with
        every cable carrying ``tensions``: the routing at lengths L_j(p) - e_j."""
        mech = self.mech
        P, single = mech._poses(p)
        T, _ = as_batch(tensions, len(mech.cable_names), "tensions")
        if T.shape[0] != P.shape[0]:
            T = np.broadcast_to(T, (P.shape[0], T.shape[1]))
        q, delta = self.routed(P, mech._ik(P)[2], T)
        return unbatch(q, single), None if delta is None else unbatch(delta, single)

    def routed(self, P: np.ndarray, lengths: np.ndarray, tensions: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`coordinates` on validated batches: poses P (N, dof) inside the footprint, their
        rigid cable lengths (N, m) and tensions (N, m) (what a per-cycle caller has at hand)."""
        return self.mech._routing(P, lengths - np.atleast_2d(self.stretch(tensions)))

    def actuator_positions(self, p: Any, tensions: Any) -> np.ndarray:
        """Commanded actuator positions at pose p for the planned ``tensions``: the rigid inverse
        kinematics plus each cable's elastic stretch through the routing."""
        return self.coordinates(p, tensions)[0]
