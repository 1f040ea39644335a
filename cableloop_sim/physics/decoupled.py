"""Routing of the decoupled slider mechanism (ch. 7, Fig. 7.1): ``planar_decoupled``.

Bodies, each on its own slide joint whose coordinate moves like P when the cables are rigid
(Eqs. 7.5/7.6): the actuators ``actuator_x`` (A1) and ``actuator_y`` (A2) on position servos;
the edge sliders S1, S2 (on y = +-s_y, moving in x) and S3, S4 (on x = +-s_x, moving in y); the
connectors C1, C2 (x) and C3, C4 (y). 14 tendons, the mechanism's 14 cables:

* the y drive belt, five pieces in belt order A2 -> S4 -> C4 -> S3 -> C3 -> A2: a piece leaves
  its body X along X's axis and arrives at the next body Y along Y's axis, so its length is
  const - q_X + q_Y and its tension f_o1 + (EA/L)(q_Y - q_X) (7.63)-(7.67);
* the y assist loop, clamped to C3 and C4, in two halves: half 1 (``y_ps1``) runs C3 -> S1 ->
  round a pulley on P -> S1 -> C4, i.e. two strands of the vertical span P-S1 (7.41's factor 2),
  entering and leaving S1 along x from opposite sides (S1's own motion cancels); its length is
  const + q_C3 + q_C4 + 2|PS_1|, |PS_1| = s_y - y, so it holds with l_c3 + l_c4 = -2y (7.6) and
  its elongation is e = y_c3 + y_c4 - 2y; half 2 (``y_ps2``) does the same through S2 with the
  opposite signs;
* the x axis is the mirror image of y (``cableloop_sim.families.decoupled``: x' = -x, A1 S2 C2 S1
  C1 play A2 S4 C4 S3 C3 and the half through S4 plays half 1): the same routing with every
  coefficient of a body coordinate flipped.

The tendons' drawn lengths are schematic; each piece's stiffness and damping belong to its
configured length (``drive_lengths_*`` for the drive pieces, ``assist_length_*`` = l_2 for each
assist half, so k_2 = EA/l_2 as Eq. 7.38). With the actuators held, the end-effector's static
deflection is then that of the routing's compliance (the ``corrected`` reading of 7.31/7.32),
and the actuator force is -f_e (7.13). A drive piece reports its configured length plus its
stretch, an assist half the span |PS_i| (the family's ``cable_lengths``).
"""
from __future__ import annotations

import numpy as np

from .builder import ModelBuilder
from .stops import guide_stops


def build(b: ModelBuilder) -> None:
    mech = b.mech
    cfg = mech.config
    s = b.scale
    sx, sy = mech.half_width, mech.half_height
    b.end_effector()
    corners = mech.footprint.vertices
    for k in range(len(corners)):
        b.frame_line(corners[k], corners[(k + 1) % len(corners)])
    ms, mc = float(cfg["slider_mass"]), float(cfg["connector_mass"])
    ex, ey = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    zby, zbx, zay, zax = -0.15 * s, -0.3 * s, 0.04 * s, 0.08 * s  # belt and assist planes
    e = 0.02 * s  # in/out site offsets on a body
    w = 0.02 * s  # half width of the pulleys on P and on the edge sliders

    def body(name, origin, axis, mass, travel, kind="slider"):
        # the edge sliders and connectors run on rails as long as the frame's edges
        g = b.guide(name, origin, axis, mass, travel, kind, limits=(-travel, travel))
        b.passive[name] = (axis[:2] if kind != "actuator" else None)
        return g

    # y chain (axis +y) and x chain (axis +x)
    A2 = b.guide("actuator_y", [sx + 0.6 * s, 0.0, zby], ey, mech.actuator_mass, sy, "slider",
                 limits=guide_stops(mech, "travel", 1))
    S3 = body("S3", [sx, 0.0, 0.0], ey, ms, sy)
    S4 = body("S4", [-sx, 0.0, 0.0], ey, ms, sy)
    C3 = body("C3", [sx + 0.3 * s, 0.0, zby], ey, mc, sy, "carriage")
    C4 = body("C4", [-sx - 0.3 * s, 0.0, zby], ey, mc, sy, "carriage")
    A1 = b.guide("actuator_x", [0.0, -sy - 0.6 * s, zbx], ex, mech.actuator_mass, sx, "slider",
                 limits=guide_stops(mech, "travel", 0))
    S1 = body("S1", [0.0, sy, 0.0], ex, ms, sx)
    S2 = body("S2", [0.0, -sy, 0.0], ex, ms, sx)
    C1 = body("C1", [0.0, -sy - 0.3 * s, zbx], ex, mc, sx, "carriage")
    C2 = body("C2", [0.0, sy + 0.3 * s, zbx], ex, mc, sx, "carriage")
    b.servo(A1)
    b.servo(A2)
    names = mech.cable_names
    axes = {
        "x": dict(belt=[A1, S2, C2, S1, C1], sense=-1.0, lengths=cfg["drive_lengths_x"], l2=cfg["assist_length_x"],
                  names=names[:7], axis=ex, zb=zbx, za=zax,
                  half1=(C1, S4, C2), half2=(C2, S3, C1)),  # the half through S4 plays half 1
        "y": dict(belt=[A2, S4, C4, S3, C3], sense=1.0, lengths=cfg["drive_lengths_y"], l2=cfg["assist_length_y"],
                  names=names[7:], axis=ey, zb=zby, za=zay,
                  half1=(C3, S1, C4), half2=(C4, S2, C3)),
    }
    for ax, a in axes.items():
        sg, axis = a["sense"], a["axis"]
        belt = a["belt"]

        def belt_z(g):
            return a["zb"] - g.origin[2]  # sites of a belt in its plane

        for k in range(5):
            X, Y = belt[k], belt[(k + 1) % 5]
            r = b.cable(a["names"][k], span=None, elastic_length=float(a["lengths"][k]))
            r.leave(X, -sg, e * axis + [0, 0, belt_z(X)])
            r.enter(Y, +sg, -e * axis + [0, 0, belt_z(Y)])
            r.end()
        # assist halves: connector -> edge slider -> pulley on P -> edge slider -> connector
        for half, name, sign in ((a["half1"], a["names"][6 if ax == "x" else 5], 1.0),
                                 (a["half2"], a["names"][5 if ax == "x" else 6], -1.0)):
            Cs, S, Ce = half
            across = S.axis  # the pulley on P and on S spans the edge slider's axis
            r = b.cable(name, elastic_length=float(a["l2"]))
            r.leave(Cs, sg * sign, -2 * e * axis * sign + [0, 0, a["za"] - Cs.origin[2]])
            s_in = r.enter(S, +1.0, -w * across + [0, 0, a["za"]])
            p_in = b.ee_site(f"{name}_P1", -w * across + [0, 0, a["za"]])
            p_out = b.ee_site(f"{name}_P2", w * across + [0, 0, a["za"]])
            r.through(p_in).through(p_out)
            r.leave(S, -1.0, w * across + [0, 0, a["za"]])
            r.enter(Ce, sg * sign, 2 * e * axis * sign + [0, 0, a["za"] - Ce.origin[2]])
            r.end()
            r.span = [[p_in, s_in]]
    b.cables.sort(key=lambda c: names.index(c.name))
    b.camera_direction = np.array([0.15, -0.55, 0.82])
