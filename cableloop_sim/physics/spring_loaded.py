"""Routing of the spring-loaded cable loops (ch. 3 and 4): ``planar_symmetric``,
``spatial_symmetric`` and ``planar_nonsymmetric``, and the concept of Fig. 3.1(a)
(``planar_simple_spool``: piece a on the slider alone, piece b on the spring carriage alone).

Loop i has a slider ``slider<i>`` (position servo) and a spring carriage ``spring<i>`` (the spring
f_o + k delta on its joint, delta = the joint position), both on guides parallel to the block's
axis u_i, and two cable pieces, each one tendon of constant length:

* piece a (``cable_a<i>``): P -> A_i -> (guide pulleys) -> around the carriage if beta_a != 0
  -> the slider, arriving from its -u side;
* piece b (``cable_b<i>``): P -> B_i -> (guide pulleys) -> around the carriage -> the slider,
  arriving from its +u side.

Going around the carriage from its +u side shortens a piece by 2 delta, the slider attachments
lengthen piece a by l_m and shorten piece b by l_m. With the thesis routing
n_a = alpha_a l_m + beta_a delta, n_b = alpha_b l_m + beta_b delta (``mech.routing``) each
piece's length is therefore |PA_i| - alpha_a l_m - beta_a delta + const (resp. B_i), so
Eqs. 3.24/3.25 (symmetric, 4.1/4.2 spatial) and 3.2/3.3 (non-symmetric) hold by construction, and
the carriage balances f_s = beta_a f_a + beta_b f_b (3.32: 2 f_a + 2 f_b; 3.9: 2 f_b), the slider
f_m = -(alpha_a f_a + alpha_b f_b) (3.42). A piece with alpha = 0 ends on the carriage instead
(beta = +-1: Fig. 3.1a, f_s = f_b, f_m = f_a).

Layout (drawing only; lengths are what count): the planar loops' blocks lie in horizontal
planes under the table, one depth per loop, reached by vertical drops under the corner pulleys;
the spatial loops' blocks stand outside the octahedron beyond a_i, and piece b goes round the
outside of the octahedron to reach it.
"""
from __future__ import annotations

import numpy as np

from .builder import ModelBuilder, perpendicular, unit
from .stops import guide_stops


def travel(mech) -> tuple[np.ndarray, np.ndarray | None]:
    """Largest |q| per actuator and |delta| per spring (None without springs) over the footprint
    (sampled, pulleys approached to 0.1 %), for the guide standoffs."""
    lo, hi = mech.footprint.lower, mech.footprint.upper
    n = 41 if mech.dof == 2 else 17
    axes = [np.linspace(l, h, n) for l, h in zip(lo, hi)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, mech.dof)
    grid = np.concatenate([grid, mech.home + 0.999 * (mech.anchors - mech.home)])
    grid = grid[mech.footprint.contains(grid)]
    kin = mech.inverse_kinematics(grid)
    deltas = kin.spring_deformations
    return np.abs(kin.actuators).max(axis=0), None if deltas is None else np.abs(deltas).max(axis=0)


def build(b: ModelBuilder) -> None:
    mech = b.mech
    s = b.scale
    b.end_effector()
    q_travel, d_travel = travel(mech)
    aa, ba, ab, bb = mech.routing
    planar = mech.dof == 2
    if planar:
        corners = mech.footprint.vertices
        for k in range(len(corners)):
            b.frame_line(corners[k], corners[(k + 1) % len(corners)])
    for i in range(mech.dof):
        A = b.frame_pulley(f"pulley_A{i + 1}", 2 * i)  # layout order a1 b1 a2 b2 ...
        B = b.frame_pulley(f"pulley_B{i + 1}", 2 * i + 1)
        a3, b3 = A.leave, B.leave  # where the cable leaves the pulley (its centre for a point pulley)
        if planar:
            depth = -(0.35 + 0.3 * i) * s
            origin = np.array([0.0, 0.0, depth])
            u, nrm = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
            vias_a = [a3 + [0, 0, depth]]
            vias_b = [b3 + [0, 0, depth]]
            for p3 in (a3, b3):
                b.frame_line(p3, p3 + [0, 0, depth])
        else:
            e = unit(mech.pulleys_b[i] - mech.pulleys_a[i])
            nrm = np.eye(3)[(i + 2) % 3]
            u = unit(np.cross(nrm, e))
            origin = a3 - 0.85 * s * e  # outside the octahedron, beyond a_i
            out = 0.75 * s * perpendicular(e, nrm)  # piece b goes round the outside
            vias_a = []
            vias_b = [b3 + out, origin + out + 0.3 * s * nrm]
        carriage = None
        if ba != 0 or bb != 0:
            carriage = b.guide(f"spring{i + 1}", origin + 0.3 * s * nrm, u, mech.carriage_mass,
                               float(d_travel[i]), "carriage", limits=guide_stops(mech, "stroke", i))
            anchor = carriage.origin - (carriage.travel + b.clearance) * u
            b.spring(carriage, mech.preload, mech.stiffness, anchor=anchor)
        slider = b.guide(f"slider{i + 1}", origin - 0.3 * s * nrm, u, mech.actuator_mass,
                         float(q_travel[i]), "slider", limits=guide_stops(mech, "travel", i))
        b.servo(slider)
        g = 0.025 * s
        for side, first, vias, alpha, beta, sign in (("a", A, vias_a, aa, ba, 1.0), ("b", B, vias_b, ab, bb, -1.0)):
            j = 2 * i + (side == "b")  # cable order a1 b1 a2 b2 ...
            route = b.over_pulley(b.cable(f"{side}{i + 1}", first), first, j)  # friction: span + the rest
            for k, v in enumerate(vias):
                route.via(v, name=f"{side}{i + 1}_guide{k}")
            if alpha == 0:  # Fig. 3.1a: the piece ends on the spring carriage (n_b = delta)
                route.attach(carriage, -beta, offset=sign * g * nrm)
                continue
            if beta != 0:
                route.around(carriage, -beta, offset=sign * g * nrm, width=sign * 2 * g * nrm)
            route.attach(slider, -alpha, offset=sign * g * nrm)
    b.camera_direction = np.array([0.2, -0.75, 0.65]) if planar else np.array([0.55, -0.7, 0.45])
