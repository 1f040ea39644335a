"""Routing of the conventional cable-spool mechanisms (ch. 5): ``planar_four_spool``,
``spatial_six_spool``.

Each winch is modelled as a slider on a guide (``winch_<cable>``, position servo): the cable goes
P -> its pulley -> a guide pulley -> the winch slider, arriving along the guide from the side the
slider moves away from. Moving the slider by q therefore pays out exactly q of cable behind the
pulley, i.e. reels q in at P: |PA_j| = |P_oA_j| - q_j, the family's q = L0 - L, and the winch
holds f_m = the cable tension (plus its inertia), as ``cableloop_sim.families.spool``.

Layout: planar winches under the table, the cable dropping vertically under its corner pulley
and the guide running radially outwards; spatial winches on the outward radial line of their
octahedron vertex.
"""
from __future__ import annotations

import numpy as np

from .builder import ModelBuilder, unit
from .spring_loaded import travel


def build(b: ModelBuilder) -> None:
    mech = b.mech
    s = b.scale
    b.end_effector()
    q_travel, _ = travel(mech)
    planar = mech.dof == 2
    if planar:
        corners = mech.footprint.vertices
        for k in range(len(corners)):
            b.frame_line(corners[k], corners[(k + 1) % len(corners)])
    for j, (cable, winch) in enumerate(zip(mech.cable_names, mech.actuator_names)):
        first = b.frame_pulley(f"pulley_{cable[0].upper()}{cable[1:]}", j)
        anchor = first.leave  # where the cable leaves the pulley (its centre for a point pulley)
        if planar:
            u = unit(anchor * [1.0, 1.0, 0.0])
            guide_pulley = anchor + [0.0, 0.0, -0.3 * s]
            b.frame_line(anchor, guide_pulley)
        else:
            u = unit(anchor)
            guide_pulley = anchor + 0.2 * s * u
        standoff = float(q_travel[j]) + b.clearance
        g = b.guide(winch, guide_pulley + standoff * u, u, mech.actuator_mass, float(q_travel[j]), "slider")
        b.servo(g)
        b.cable(cable, first).attach(g, +1.0, offset=np.zeros(3))
    b.camera_direction = np.array([0.2, -0.75, 0.65]) if planar else np.array([0.55, -0.7, 0.45])
