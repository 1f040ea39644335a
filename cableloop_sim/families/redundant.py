"""What the redundantly actuated families share (ch. 2 loops, ch. 5 spools): the choice of tension
distribution (config ``cables.tension_distribution``, ``cables.tension_reference``) and the
response of their tensions to an unexpected push with the actuators held."""
from __future__ import annotations

import numpy as np

from ..config import Field
from ..errors import ConfigError
from ..tension import DEFAULT_METHOD, METHODS, Distribution, distribute, held_response

DISTRIBUTION_SCHEMA = {"cables": {
    "tension_distribution": Field(
        str, "how the redundant tensions are chosen: minimum_norm (least 2-norm, no preload), closed_form "
        "(Pott's improved closed form about tension_reference) or reference (the admissible tensions closest "
        "to tension_reference, a QP; equals closed_form inside the window)", lambda v: v in METHODS,
        f"one of {', '.join(METHODS)}", required=False, default=DEFAULT_METHOD),
    "tension_reference": Field(
        float, "t_m, the reference tension of closed_form and reference, N (default: the middle of "
        "[min_tension, max_tension])", lambda v: v >= 0, ">= 0", required=False, default=None),
}}


class Redundant:
    """Mixin of the redundant families: ``_structure(P)`` gives W (N, d, m) with W t + f = 0 for
    the physical external force f, ``_pull_stiffness(P)`` the axial stiffness of each cable (its
    actuator held), ``_geometric(P, t)`` the geometric stiffness of the spans at tensions t."""

    tension_distribution: str
    tension_reference: float

    def _setup_distribution(self) -> None:
        cfg = self.config
        lo, hi = float(cfg["min_tension"]), float(cfg["max_tension"])
        self.tension_distribution = str(cfg["tension_distribution"])
        t_m = cfg["tension_reference"]
        self.tension_reference = 0.5 * (lo + hi) if t_m is None else float(t_m)
        if not lo <= self.tension_reference <= hi:
            raise ConfigError(f"{cfg.source}: 'cables.tension_reference' ({self.tension_reference:g} N) must lie in "
                              f"[min_tension, max_tension] = [{lo:g}, {hi:g}] N")

    def _distribute(self, W: np.ndarray, w: np.ndarray, floor: float | None = None) -> Distribution:
        """Tensions with W t = w in [floor (default min_tension), max_tension] by the configured method."""
        lo = float(self.config["min_tension"]) if floor is None else float(floor)
        hi = float(self.config["max_tension"])
        t_m = min(max(self.tension_reference, lo), hi)
        return distribute(W, w, lo, hi, self.tension_distribution, t_m)

    def held_response(self, p) -> np.ndarray:
        """Tension change per newton of unexpected external force with the actuators held,
        (..., m, d): the cables' stretch takes the push (:func:`cableloop_sim.tension.held_response`)."""
        from .._arrays import unbatch
        P, single = self._poses(p)
        t = self._statics(P, self._forces(None, P.shape[0]))[0]  # the distribution's preload
        return unbatch(held_response(self._structure(P), self._pull_stiffness(P), self._geometric(P, t)), single)
