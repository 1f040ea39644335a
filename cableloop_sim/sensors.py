"""Sensors a real robot has (issue 11, section 3): what the driver publishes instead of the
simulator's exact state.

Three sensor groups, each a chain of corruptions applied to one part of the simulated state
every time it is read (like dm_control's observable corruptors), in this order:

    noise (Gaussian, std)  ->  bias (constant offset)  ->  quantisation (counts of size
    ``resolution``)  ->  latency (the newest reading at least ``latency`` s old: a delay of
    ceil(latency / period) samples)

* ``encoders``: the slider (actuator) positions and the spring-carriage deformations (m), on
  ``/cableloop/joint_states``; their velocities get the encoders' latency only (a drive's
  velocity estimate, filtered);
* ``load_cells``: the cable tensions (N), on ``/cableloop/cable_tensions``;
* ``mocap``: the end-effector position (m), the ground truth of ``/cableloop/ee_position`` (and
  the ``ee_*`` axes of ``joint_states``), as a motion-capture system would give it.

Configured by the mechanism's ``sensors`` section (flat keys ``<group>_noise``, ``_bias``,
``_resolution``, ``_latency`` with group ``encoder``, ``load_cell``, ``mocap``, and
``sensor_seed``). Every key defaults to 0, and a zero setting leaves its stage out: with the
defaults a reading is the simulator's state exactly. Each group draws its noise from its own
stream of ``numpy.random.SeedSequence(sensor_seed)``, so one group's settings never change
another's samples, and a run is reproducible. Which simulator readings feed a group is
:data:`GROUPS` (fields of :class:`~cableloop_sim.physics.simulator.SimState`, themselves read
from the MuJoCo sensors named in ``BuiltModel.sensors``).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .errors import InputError

#: Sensor group -> (config key prefix, the SimState fields it measures, unit).
GROUPS: dict[str, tuple[str, tuple[str, ...], str]] = {
    "encoders": ("encoder", ("actuator_positions", "spring_deformations"), "m"),
    "load_cells": ("load_cell", ("cable_tensions",), "N"),
    "mocap": ("mocap", ("ee_position",), "m"),
}
#: Seed-sequence stream of each group (fixed, so that adding a group never reshuffles others).
STREAMS = {"encoders": 0, "load_cells": 1, "mocap": 2}
STAGES = ("noise", "bias", "resolution", "latency")


@dataclass(frozen=True)
class Corruption:
    """One group's sensor model: noise std, bias, quantisation step (0: none), latency (s)."""

    noise: float = 0.0
    bias: float = 0.0
    resolution: float = 0.0
    latency: float = 0.0

    def __post_init__(self) -> None:
        for name in STAGES:
            v = getattr(self, name)
            if not np.isfinite(v) or (name != "bias" and v < 0):
                raise InputError(f"sensor {name} must be {'finite' if name == 'bias' else '>= 0 and finite'}, got {v!r}")

    @classmethod
    def from_config(cls, config: Any, prefix: str) -> "Corruption":
        """From flat config keys ``<prefix>_noise`` ... (missing keys count as 0)."""
        return cls(**{s: float(config.get(f"{prefix}_{s}", 0.0) or 0.0) for s in STAGES})

    @property
    def ideal(self) -> bool:
        return self.noise == 0 and self.bias == 0 and self.resolution == 0 and self.latency == 0


class CorruptionChain:
    """noise -> bias -> quantise -> delay for one vector signal sampled at increasing times.

    ``delay``: a reading at time t is the corrupted sample taken at the latest time <= t -
    latency (to within 1e-9 s); before the first such sample it is the first sample (a sensor
    holds its first reading until its pipeline has filled)."""

    def __init__(self, corruption: Corruption, rng: np.random.Generator):
        self.corruption = corruption
        self.rng = rng
        self._queue: deque[tuple[float, np.ndarray]] = deque()

    def reset(self) -> None:
        self._queue.clear()

    def __call__(self, t: float, x: Any) -> np.ndarray:
        c = self.corruption
        y = np.array(x, dtype=float)
        if c.noise:
            y = y + self.rng.normal(0.0, c.noise, size=y.shape)
        if c.bias:
            y = y + c.bias
        if c.resolution:
            y = c.resolution * np.round(y / c.resolution)
        if not c.latency:
            return y
        if self._queue and t < self._queue[-1][0]:
            raise InputError(f"sensor readings must come at increasing times ({t} after {self._queue[-1][0]})")
        self._queue.append((float(t), y))
        due = t - c.latency + 1e-9
        while len(self._queue) > 1 and self._queue[1][0] <= due:
            self._queue.popleft()
        return self._queue[0][1].copy()


@dataclass(frozen=True)
class Reading:
    """What the robot's sensors report at ``time``; arrays in the mechanism's name order."""

    time: float
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray
    spring_deformations: np.ndarray
    tensions: np.ndarray  # by cable_names
    ee_position: np.ndarray


@dataclass
class Sensors:
    """The sensor suite of one simulated robot: :meth:`read` turns a ``SimState`` into a
    :class:`Reading` (see the module docstring)."""

    models: Mapping[str, Corruption]
    seed: int = 0
    cable_names: list[str] = field(default_factory=list)
    _chains: dict[str, CorruptionChain] = field(init=False, repr=False)
    _velocity: CorruptionChain = field(init=False, repr=False)

    def __post_init__(self) -> None:
        unknown = set(self.models) - set(GROUPS)
        if unknown:
            raise InputError(f"unknown sensor group(s) {sorted(unknown)} (known: {', '.join(GROUPS)})")
        self.models = {g: self.models.get(g, Corruption()) for g in GROUPS}
        streams = np.random.SeedSequence(int(self.seed)).spawn(len(STREAMS))
        self._chains = {g: CorruptionChain(self.models[g], np.random.default_rng(streams[STREAMS[g]])) for g in GROUPS}
        lag = Corruption(latency=self.models["encoders"].latency)
        self._velocity = CorruptionChain(lag, np.random.default_rng(0))

    @classmethod
    def from_config(cls, config: Any, cable_names: list[str] | None = None) -> "Sensors":
        """From a mechanism config's ``sensors`` section (flat keys; absent keys are 0)."""
        models = {g: Corruption.from_config(config, prefix) for g, (prefix, _, _) in GROUPS.items()}
        return cls(models, int(config.get("sensor_seed", 0) or 0), list(cable_names or []))

    @property
    def ideal(self) -> bool:
        return all(m.ideal for m in self.models.values())

    def reset(self) -> None:
        """Empty the latency pipelines (after the simulator was reset)."""
        for chain in (*self._chains.values(), self._velocity):
            chain.reset()

    def read(self, state: Any) -> Reading:
        """The sensors' reading of ``state`` (a ``SimState``), at ``state.time``."""
        t = float(state.time)
        names = self.cable_names or list(state.cable_tensions)
        n_act = len(state.actuator_positions)
        enc = self._chains["encoders"](t, np.concatenate([state.actuator_positions, state.spring_deformations]))
        vel = self._velocity(t, state.actuator_velocities)
        tensions = self._chains["load_cells"](t, [state.cable_tensions[c] for c in names])
        ee = self._chains["mocap"](t, state.ee_position)
        return Reading(t, enc[:n_act], vel, enc[n_act:], tensions, ee)
