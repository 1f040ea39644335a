"""Routing of the redundantly actuated 3-loop slider mechanism (ch. 2, Fig. 2.1):
``planar_three_loop``.

Loop i is one tendon ``cable_loop<i>``: P -> A_i1 -> B_i -> A_i2 -> P, through sites at the fixed
pulleys A_ij and at B_i on the slider ``slider<i>``, whose joint runs along s_i through R_i and
reads rho_i (r_Bi = r_Ri + rho_i s_i, Eq. 2.1; the joint's reference is the home extension
rho_i0, so MuJoCo's reference configuration is the home pose). The tendon's length is then
|PA_i1| + |PA_i2| + |A_i1B_i| + |A_i2B_i| exactly, the left side of the loop closure (2.2); its
tension is the loop tension t_i, it pulls P along -u_i (2.19) and the slider with
-t_i s_i^T(v_i1 + v_i2), which the servo balances (f_B of 2.16). The reported cable length is
|PA_i1| + |PA_i2| (the family's ``cable_lengths``), a two-branch tendon.
"""
from __future__ import annotations

import numpy as np

from .builder import ModelBuilder
from .stops import guide_stops


def build(b: ModelBuilder) -> None:
    mech = b.mech
    s = b.scale
    P = b.end_effector(mech.home)
    kin = mech.inverse_kinematics(_samples(mech))
    lo, hi = kin.actuators.min(axis=0), kin.actuators.max(axis=0)
    rho_max = np.maximum(np.abs(lo), np.abs(hi))
    verts = mech.footprint.vertices
    for k in range(len(verts)):
        b.frame_line(verts[k], verts[(k + 1) % len(verts)])
    for i, (cable, slider) in enumerate(zip(mech.cable_names, mech.actuator_names)):
        A1 = b.pulley(f"pulley_A{i + 1}1", mech.pulleys[i, 0])
        A2 = b.pulley(f"pulley_A{i + 1}2", mech.pulleys[i, 1])
        g = b.guide(slider, mech.guide_origins[i], mech.guide_directions[i], mech.actuator_mass,
                    float(rho_max[i]), "slider", home=float(mech.home_extensions[i]),
                    rail=(float(lo[i]) - 0.05 * s, float(hi[i]) + 0.05 * s),
                    limits=guide_stops(mech, "travel", i))
        b.servo(g)
        B = b.guide_site(g, f"pulley_B{i + 1}", np.zeros(3))
        route = b.cable(cable, span=[[P, A1], [A2, P]])
        route.through(P).through(A1).through(B).through(A2).through(P).end()
    b.camera_direction = np.array([0.1, -0.45, 0.9])


def _samples(mech) -> np.ndarray:
    lo, hi = mech.footprint.lower, mech.footprint.upper
    axes = [np.linspace(l, h, 41) for l, h in zip(lo, hi)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
    grid = grid[mech.footprint.margin(grid) > 1e-3 * mech.footprint.scale]
    return grid[mech.reachable(grid)]
