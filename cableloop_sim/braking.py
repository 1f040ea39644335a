"""Braking the reference to rest (the suite's ``/cableloop/stop`` and a deactivated kinematics
node): the shortest admissible quintic from the present (p, v, a) to rest.

The stop point is not fixed in advance: for each candidate duration T (from |v| / a_max up, 12
per octave) the quintic ends at p + k v T + a T^2 / 12 (k = 0.5: a constant deceleration; 0.55,
0.6 leave room for a present acceleration along v to die out), the first admissible by the
limits and the feasibility rule (as :func:`~cableloop_sim.trajectory.plan_move`'s checks) wins.
Without the a T^2 / 12 term a reference still accelerating has no admissible stop at all
(``trajectory._braking`` returns None there).
"""
from __future__ import annotations

import numpy as np

from .mechanism import Mechanism
from .trajectory import Limits, Move, _first_admissible, quintic

#: Candidate durations in units of |v| / a_max (12 per octave up to 32x).
GRID = np.geomspace(1.0, 32.0, 61)
SHARES = (0.5, 0.55, 0.6)


def brake_to_rest(mech: Mechanism, p, v, a, limits: Limits, t0: float = 0.0, f_ext=None) -> Move | None:
    """The shortest admissible braking move from (p, v, a) at t0 to rest, or None."""
    p, v, a = (np.asarray(x, dtype=float) for x in (p, v, a))
    speed = float(np.linalg.norm(v))
    T_lo = max(speed / limits.max_acceleration, np.sqrt(float(np.linalg.norm(a)) / limits.max_acceleration), 1e-3)
    tau = np.linspace(0.0, 1.0, limits.samples)
    f = None if f_ext is None else np.asarray(f_ext, dtype=float)
    for T in T_lo * GRID:
        for k in SHARES:
            stop = p + k * v * T + a * T**2 / 12
            if not mech.footprint.contains(stop[None])[0]:
                continue
            if _first_admissible(mech, p, v, a, stop, np.array([T]), tau, f, limits) is not None:
                return Move(t0, float(T), quintic(p, v, a, stop, float(T)), stop)
    return None
