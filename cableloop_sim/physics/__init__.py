"""MuJoCo physics of the cable-loop mechanisms (issue 3): one model builder per routing family
and a :class:`Simulator` that the driver node uses in place of the hardware.

``build_spec(mech)`` returns the ``mujoco.MjSpec`` of a mechanism, ``export_xml(mech, path)``
writes it as MJCF for MuJoCo's viewer, ``Simulator(mech)`` steps it. MuJoCo is imported on first
use, so importing this package (or :mod:`cableloop_sim`) stays cheap and ROS-free.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from .simulator import SimState, Simulator

__all__ = ["ROUTINGS", "SimState", "Simulator", "build_model", "build_spec", "export_xml"]

from .routing import ROUTINGS, build_model


def build_spec(mech: Any, timestep: float | None = None):
    """The compiled ``mujoco.MjSpec`` of ``mech`` (``spec.to_xml()`` gives its MJCF)."""
    return build_model(mech, timestep).spec


def export_xml(mech: Any, path: Any = None, timestep: float | None = None) -> str:
    """Write the MJCF of ``mech`` to ``path`` (if given) and return it, with a ``home`` keyframe
    of the settled state at the reference pose (cables at their static tensions)."""
    from .simulator import Simulator

    sim = Simulator(mech, timestep)
    sim.reset()
    return sim.export_xml(path)


def __getattr__(name: str):
    if name in ("Simulator", "SimState"):
        from . import simulator

        return getattr(simulator, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
