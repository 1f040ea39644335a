"""Friction of a cable over its frame pulleys (issue 13): the tension a cable loses where it turns.

Per pulley, a law on the tension ratio across it while the cable slides over it,
T_high / T_low = ratio, the high side being the side the cable moves towards (friction opposes
the slip, so the side that pulls carries more):

* ``capstan``: a cable sliding over a fixed guide (or a seized pulley), Euler-Eytelwein
  T_high / T_low = exp(mu theta) over the wrap angle theta (rad), ``coefficient`` mu >= 0;
* ``bearing``: a turning pulley whose bearing and bending losses take a fraction c of the
  tension per pulley passed, T_low = (1 - c) T_high, ``coefficient`` c in [0, 1), whatever the wrap.

A frame pulley sits between the cable's free span (tension t_j, the one balancing the
end-effector) and the rest of its loop (the transmission: guides, spring carriage, actuator).
Where the span lengthens (L_dot_j > 0) the cable moves out of the pulley towards P, so the span
side is high: t_trans = t_j / ratio; where it shortens the transmission side is high:
t_trans = t_j ratio. With ``slip`` s_j = sign(L_dot_j), the transmission-side tension is
t_trans = rho_j t_j with rho_j = ratio_j ** -s_j (:func:`transmission_ratios`); a pulley that
does not slip (s_j = 0) sticks, and static friction can hold any ratio in [1/ratio, ratio]: the
quasi-static statics at rest lie between the two directions' (hysteresis), so a pose at rest is
judged at every corner of that box (:func:`slip_patterns`).

The friction dissipates (T_high - T_low) |L_dot_j| per pulley (:func:`dissipation`), which is
what virtual work then loses between the actuators, springs and the end-effector.

Config (section ``pulleys``, shared by every family with frame pulleys, see
:mod:`cableloop_sim.pulleys`): ``friction_kind`` / ``pulley_friction`` for every pulley,
``friction_kinds`` / ``pulley_frictions`` per-pulley overrides. Default: coefficient 0, the
thesis's frictionless robots, which keep exactly today's code path and numbers.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .config import Field

FRICTION_KINDS = ("capstan", "bearing")

FRICTION_SCHEMA = {
    "friction_kind": Field(str, "friction law of every frame pulley: capstan (a cable sliding over a fixed guide, "
                                "T_high/T_low = exp(mu theta) over the wrap) or bearing (a turning pulley losing a "
                                "fraction of the tension per pulley)", lambda v: v in FRICTION_KINDS,
                           "capstan or bearing", required=False, default="capstan"),
    "pulley_friction": Field(float, "mu of every capstan pulley (per radian of wrap), or the loss fraction c "
                                         "of every bearing pulley (0 <= c < 1); 0: frictionless, the thesis's robots",
                                  lambda v: v >= 0, ">= 0", required=False, default=0.0),
    "friction_kinds": Field(dict, "per-pulley friction law overrides ({A1: bearing})", required=False, default={},
                            items=str),
    "pulley_frictions": Field(dict, "per-pulley friction coefficient overrides ({A1: 0.02})", required=False,
                                   default={}),
}


@dataclass(frozen=True)
class FrictionLaw:
    """One pulley's law: ``kind`` (``FRICTION_KINDS``) and ``coefficient`` (mu, or the loss c)."""

    kind: str = "capstan"
    coefficient: float = 0.0

    @property
    def frictionless(self) -> bool:
        return self.coefficient == 0.0

    @property
    def needs_wrap(self) -> bool:
        return self.kind == "capstan" and not self.frictionless

    def ratio(self, theta: np.ndarray | float) -> np.ndarray:
        """T_high / T_low while slipping over wrap angle ``theta`` (rad): exp(mu theta)
        (capstan) or 1/(1 - c) (bearing, for any wrap)."""
        theta = np.asarray(theta, dtype=float)
        if self.kind == "capstan":
            return np.exp(self.coefficient * theta)
        return np.full(theta.shape, 1.0 / (1.0 - self.coefficient))


def transmission_ratios(ratios: np.ndarray, slip: np.ndarray) -> np.ndarray:
    """rho = t_trans / t_span = ratio ** -slip (module docstring), (N, m)."""
    return np.power(ratios, -np.asarray(slip, dtype=float))


def slip_of(length_rates: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """s_j = sign(L_dot_j), 0 where |L_dot_j| is at rounding level (relative to ``scale``, a
    speed: the end-effector's): such a pulley sticks."""
    rates = np.asarray(length_rates, dtype=float)
    tol = 1e-12 * np.maximum(scale, 1e-300)
    return np.where(np.abs(rates) <= tol, 0.0, np.sign(rates))


def slip_patterns(m: int) -> np.ndarray:
    """Every corner of the stuck pulleys' ratio box: each of m pulleys slipping one way or the
    other, (2^m, m) of +-1 (the first row all +1)."""
    return -np.array(list(itertools.product((-1.0, 1.0), repeat=m)))


def dissipation(span_tensions: np.ndarray, rho: np.ndarray, length_rates: np.ndarray) -> np.ndarray:
    """Power the friction takes at each frame pulley, (T_high - T_low) |L_dot| = t (1 - rho) L_dot
    (>= 0 for rho from the slip of these rates), W, (N, m)."""
    return span_tensions * (1.0 - rho) * length_rates


__all__ = ["FRICTION_KINDS", "FRICTION_SCHEMA", "FrictionLaw", "dissipation", "slip_of", "slip_patterns",
           "transmission_ratios"]
