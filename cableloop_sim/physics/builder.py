"""Shared MjSpec helpers: the pieces every routing family is made of.

A model is built procedurally (``mujoco.MjSpec``, no XML templates) from a mechanism:

* the end-effector P, a point mass on slide joints ``ee_x ee_y [ee_z]`` with a site ``P``;
* fixed pulleys (world sites, ``pulley_A1`` ...) and the pulleys of the transmission;
* *guides*: bodies on one slide joint (sliders, winches, spring carriages, connectors), each
  named after the mechanism's actuator or spring (``slider1``, ``spring1``), with a position
  servo or a spring actuator on the joint;
* *cables*: spatial tendons ``cable_<name>`` from P through the fixed pulleys and around the
  moving pulleys, one tendon per cable piece of constant length, and a second tendon
  ``span_<name>`` from P to the first pulley only (the free span the analytic model reports).

Exact routing (physics-notes 1). A tendon's force acts through its length derivative, so only the
length function matters. Every segment that touches a moving body is laid exactly along that
body's slide axis, from a fixed site placed on the axis line through the moving site: going
around a moving pulley (:meth:`CableRoute.around`) adds exactly ``coeff * q`` (``coeff = +-2``)
to the length, a terminal attachment (:meth:`CableRoute.attach`) exactly ``+-q``. Segments between
fixed sites are constant. So a piece has length ``|P - first pulley| + const + sum coeff_g q_g``,
which is the routing relation of the thesis by construction.

One-sided elastic cables (issue 11). A cable piece is a spatial tendon (its geometry) driven by
a tendon actuator ``elastic_<name>`` that *is* its elasticity: with gear -1 and an affine bias,
the actuator force is the tension

    T = clamp(EA/L_n (L - L_n) + c/L_n L_dot, 0, inf)

(L the tendon length, L_n its natural length, config ``cable_stiffness`` EA and
``cable_damping`` c), applied as -T dL/dq: a Kelvin-Voigt cable that pulls and never pushes
(the force range [0, inf) clamps it; a slack cable carries exactly 0, and so does its damper).
No constraint is involved, so the cable adds no inertia: the stretch modes are those of the
bodies' own masses (the earlier tendon-limit formulation added d/((1 - d) A0) of fictitious
stretch inertia per cable to stay stable, 0.03-0.33 kg against a 0.5 kg end-effector).

Time step. The cable's stiffness is integrated explicitly; its damping implicitly by
``implicitfast`` (MuJoCo includes the actuator's velocity derivative while it is not clamped),
but only the part of that derivative inside one kinematic tree, and every guide is its own
tree. The dropped cross terms act like an extra inertia h c/L per joint in motions that do not
stretch the cable (a rigid loop motion), which is why the shipped damping is the realistic
2.5 N s (about 2 % of critical for the end-effector's axial mode; 0.2 % frequency error of the
rigid modes at 0.5 ms, 4 % at the former 50 N s), and why light bodies between stiff cables
(5 g carriages, ch. 7's 10 g connectors) need a 0.5 ms step: :func:`step_stability` measures a
step's stability and the simulator notes a step that is unstable at the reference pose. The one
approximation of the clamp: while a slack cable is being pulled straight fast enough that
c L_dot > EA |L - L_n| it already pulls, i.e. within c/EA (0.13 ms at the default cable) of its
becoming taut; that force is dissipative.

Natural lengths: the robot is assembled at the reference pose P_o with its static tensions, i.e.
``L_n = L(P_o) / (1 + T(P_o)/EA)``, so the rigid inverse kinematics is exact at P_o. A route drawn
schematically can carry its physical length instead (``elastic_length``, ch. 7's configured
piece lengths): its stiffness is then EA/elastic_length and ``L_n = L(P_o) - T(P_o)
elastic_length/EA``.

Pulley friction (issue 13). With friction on a frame pulley (config ``pulleys.friction_*``), the
piece over it is two tendons, each its own one-sided elastic cable: the span ``cable_<name>``
(P -> the pulley) and the rest of the piece beyond it, ``beyond_<name>``, joined by a
cable-transport coordinate ``feed_<name>``: a slide joint s (the cable fed over the pulley into
the span) whose body both tendons reach along its axis, the span's length shrinking by s and the
rest's growing by s (the exact routing above), so that s moves cable from one side to the other.
The joint's net force is T_span - T_beyond, and its dry friction (MuJoCo's ``frictionloss``, a
soft constraint: sticking, and slipping at the limit) is set by the simulator from the
neighbouring tensions, (ratio - 1) min(T_span, T_beyond) with the ratio of the pulley's law at
the present wrap (the layout's, :mod:`cableloop_sim.friction`), so the tension ratio across a
slipping pulley is the capstan's or the bearing's. The feed body's mass ``feed_mass`` (cable
inertia the model would otherwise not have) keeps its stretch mode, between two stiff cables,
within the explicit step (omega h <= 1). Without friction the piece is one tendon, as always.

MJCF export (``spec.to_xml()``) writes numbers with 6 significant digits; reloaded, the model's
tensions differ from the simulator's by up to ~0.1 N (rounded natural lengths of stiff cables).
The simulator always uses the in-memory model.
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..mechanism import GRAVITY, Mechanism
from . import stops

#: The cables' force range upper bound, N: no breaking strength is modelled.
CABLE_FORCE_MAX = 1e12
#: Time constant of the guides' hard stops (joint limits), in time steps (MuJoCo advises >= 2).
STOP_TIMECONST_STEPS = 2.0
#: Constraint impedance of the feed joints' dry friction (MuJoCo's largest, mjMAXIMP)
FEED_IMPEDANCE = 0.9999
#: Actuator group of the cables' elasticity (hidden in MuJoCo's viewer, which shows groups 0-2).
CABLE_GROUP = 3

COLOURS = {
    "ee": [0.85, 0.2, 0.1, 1.0], "pulley": [0.3, 0.3, 0.35, 1.0], "slider": [0.15, 0.45, 0.8, 1.0],
    "carriage": [0.2, 0.65, 0.3, 1.0], "cable": [0.95, 0.75, 0.1, 1.0], "span": [0.95, 0.75, 0.1, 0.0],
    "rail": [0.55, 0.55, 0.6, 0.6], "frame": [0.5, 0.5, 0.5, 0.5], "spring": [0.2, 0.65, 0.3, 1.0],
}


def set_joint_damping(joint: Any, damping: float) -> None:
    """Set a single-dof joint's viscous damping in an MjSpec: a per-dof array in MuJoCo 4.x, a
    number in 3.3 (the last release for Python 3.10)."""
    if np.ndim(joint.damping) == 0:
        joint.damping = damping
    else:
        joint.damping[0] = damping


def _mj():
    """MuJoCo, imported on first use (``import cableloop_sim`` never loads it). Headless Linux
    defaults to EGL rendering (``MUJOCO_GL=egl``) unless the user chose a backend."""
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    return mujoco


def unit(v: Any) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if n == 0:
        raise ConfigError("zero direction in a model layout")
    return v / n


def perpendicular(axis: np.ndarray, hint: Any = (0.0, 0.0, 1.0)) -> np.ndarray:
    """A unit vector perpendicular to ``axis``, as close to ``hint`` as possible."""
    h = np.asarray(hint, dtype=float)
    w = h - axis * (h @ axis)
    if np.linalg.norm(w) < 1e-9:
        w = np.cross(axis, [1.0, 0.0, 0.0])
        if np.linalg.norm(w) < 1e-9:
            w = np.cross(axis, [0.0, 1.0, 0.0])
    return unit(w)


def look_at_quat(pos: np.ndarray, target: np.ndarray, up: Any = (0.0, 0.0, 1.0)) -> np.ndarray:
    """Quaternion of a camera at ``pos`` looking at ``target`` (MuJoCo cameras look along -z)."""
    f = unit(np.asarray(target, float) - np.asarray(pos, float))
    right = np.cross(f, up)
    if np.linalg.norm(right) < 1e-9:
        right = np.cross(f, [0.0, 1.0, 0.0])
    right = unit(right)
    upv = np.cross(right, f)
    mat = np.stack([right, upv, -f], axis=1)
    quat = np.zeros(4)
    _mj().mju_mat2Quat(quat, mat.reshape(-1))
    return quat


@dataclass
class Guide:
    """A body on one slide joint (slider, winch, spring carriage, connector): joint = body name.
    Site offsets are in the body frame, which sits at ``origin + home * axis`` when q = home."""

    name: str
    body: Any
    origin: np.ndarray  # world position of the body frame at q = 0
    axis: np.ndarray  # unit slide direction (world)
    travel: float  # the largest |q| the routing must allow
    kind: str
    home: float = 0.0  # q at the reference pose (the joint's ref, MuJoCo's qpos0)

    def at_zero(self, offset: Any) -> np.ndarray:
        """World position, at q = 0, of the body point at ``offset``."""
        return self.origin + np.asarray(offset, dtype=float)


@dataclass(frozen=True)
class FramePulley:
    """What :meth:`ModelBuilder.frame_pulley` adds: the pulley's name, the tendon path items
    from P's side to where the cable leaves it (sites, or ``("geom", cylinder, side site)``),
    the world point ``leave`` from which the routing continues, and the span offset."""

    name: str
    wrap: list[Any]
    leave: np.ndarray
    span_offset: float


def _wrap(tendon: Any, item: Any) -> None:
    if isinstance(item, tuple):
        _, geom, side = item
        tendon.wrap_geom(geom, side)
    else:
        tendon.wrap_site(item)


@dataclass
class CableRoute:
    """Sites of one cable piece (one tendon); built by :class:`ModelBuilder`.

    ``span``: branches of sites whose summed length is the cable's reported length (the free
    span P -> first pulley by default); None reports ``elastic_length`` + stretch instead.
    ``elastic_length``: the length whose EA/L is the cable's stiffness (None: its natural
    length in the model)."""

    name: str
    builder: "ModelBuilder"
    sites: list[str] = field(default_factory=list)
    coefficients: dict[str, float] = field(default_factory=dict)  # guide name -> dL/dq
    closed: bool = False
    span: list[list[str]] | None = None
    elastic_length: float | None = None
    #: subtracted from the span tendon's length (a round pulley's span ends at a site beyond
    #: its exit point E: the reported length is P -> tangent -> arc -> E)
    span_offset: float = 0.0

    def via(self, pos: Any, name: str | None = None, visual: bool = True) -> "CableRoute":
        """Pass through a fixed point (a pulley of the transmission)."""
        self._open()
        self.sites.append(self.builder.fixed_site(name or f"{self.name}_via{len(self.sites)}", pos, visual))
        return self

    def through(self, site: str) -> "CableRoute":
        """Pass through an existing site (a fixed pulley, the end-effector, a moving body)."""
        self._open()
        self.sites.append(site)
        return self

    def enter(self, guide: Guide, coeff: float, offset: Any, tag: str = "in") -> str:
        """Arrive at the body point ``offset`` of ``guide`` along its axis, from a fixed site on
        the axis line through that point, on the side that makes the segment's length change
        exactly ``coeff * q`` (coeff = +-1). Returns the body site."""
        self._open()
        side = self._side(guide, coeff)
        b = self.builder
        name = f"{self.name}_{guide.name}_{tag}"
        self.sites.append(b.fixed_site(f"{name}_guide", guide.at_zero(offset) + side * b.standoff(guide) * guide.axis))
        site = b.guide_site(guide, name, offset)
        self.sites.append(site)
        return site

    def leave(self, guide: Guide, coeff: float, offset: Any, tag: str = "out") -> str:
        """Leave the body point ``offset`` of ``guide`` along its axis (see :meth:`enter`)."""
        self._open()
        side = self._side(guide, coeff)
        b = self.builder
        name = f"{self.name}_{guide.name}_{tag}"
        site = b.guide_site(guide, name, offset)
        self.sites.append(site)
        self.sites.append(b.fixed_site(f"{name}_guide", guide.at_zero(offset) + side * b.standoff(guide) * guide.axis))
        return site

    def around(self, guide: Guide, coeff: float, offset: Any, width: Any) -> "CableRoute":
        """Go around a moving pulley on ``guide``: in along the axis to the body point ``offset``,
        across by ``width`` (perpendicular to the axis), out along the axis again; both axial
        segments on the side that makes the length change exactly ``coeff * q`` (coeff = +-2)."""
        if abs(abs(coeff) - 2.0) > 1e-12:
            raise ConfigError(f"cable {self.name}: a pulley wrap changes the length by +-2 q, not {coeff}")
        width = np.asarray(width, dtype=float)
        if abs(width @ guide.axis) > 1e-12 * max(1.0, np.linalg.norm(width)):
            raise ConfigError(f"cable {self.name}: the wrap on {guide.name} must be across its axis")
        x1 = np.asarray(offset, dtype=float)
        self.enter(guide, coeff / 2, x1, "1")
        self.leave(guide, coeff / 2, x1 + width, "2")
        return self

    def attach(self, guide: Guide, coeff: float, offset: Any) -> "CableRoute":
        """End on ``guide`` at ``offset``, arriving along its axis (length change exactly
        ``coeff * q``, coeff = +-1). Closes the route."""
        self.enter(guide, coeff, offset, "end")
        self.closed = True
        return self

    def end(self) -> "CableRoute":
        """Close a route that ends at a site already added (e.g. back at P for a ch. 2 loop)."""
        self.closed = True
        return self

    def _side(self, guide: Guide, coeff: float) -> float:
        if abs(abs(coeff) - 1.0) > 1e-12:
            raise ConfigError(f"cable {self.name}: an axial segment on {guide.name} changes the length by +-q, not {coeff}")
        self.coefficients[guide.name] = self.coefficients.get(guide.name, 0.0) + coeff
        return -float(np.sign(coeff))  # fixed site on the -axis side: the segment lengthens with +q

    def _open(self) -> None:
        if self.closed:
            raise ConfigError(f"cable {self.name}: route already closed")


class ModelBuilder:
    """Adds the common elements to a ``mujoco.MjSpec`` for one mechanism; the routing module of
    the family adds guides and cable routes, then :meth:`finish` calibrates the cables."""

    def __init__(self, mech: Mechanism, timestep: float | None = None):
        mj = _mj()
        self.mj = mj
        self.mech = mech
        self.dim = mech.dof
        self.scale = float(mech.footprint.scale)  # footprint diameter
        self.clearance = 0.1 * self.scale
        self.timestep = float(mech.config.get("timestep", 0.001) if timestep is None else timestep)
        spec = mj.MjSpec()
        spec.modelname = mech.name
        spec.compiler.inertiafromgeom = mj.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        spec.compiler.autolimits = True
        spec.compiler.saveinertial = True  # the MJCF keeps the explicit masses
        opt = spec.option
        opt.timestep = self.timestep
        opt.integrator = mj.mjtIntegrator.mjINT_IMPLICITFAST
        opt.disableflags |= int(mj.mjtDisableBit.mjDSBL_CONTACT)
        g = np.zeros(3)
        if mech.config.get("gravity", False):
            g[self.dim - 1] = -GRAVITY  # -y planar, -z spatial, as mech.gravity_vector
        opt.gravity = g
        spec.visual.global_.offwidth = 1920
        spec.visual.global_.offheight = 1080
        spec.stat.extent = 2.0 * self.scale
        spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
        self.spec = spec
        self.guides: dict[str, Guide] = {}
        self.cables: list[CableRoute] = []
        #: the rest of each piece beyond a frictional frame pulley (``beyond_<name>``), by cable index
        self.beyond: dict[int, CableRoute] = {}
        self.feeds: dict[int, str] = {}  # cable index -> its feed joint (friction)
        self.servos: list[str] = []  # actuator names, in mech.actuator_names order
        self.springs: list[str] = []  # spring names, in mech.spring_names order
        self.ee_joints: list[str] = []
        #: passive guides (not servos, not springs) that follow P rigidly as q = row . p
        self.passive: dict[str, np.ndarray] = {}
        self.notes: list[str] = []
        self.stop_joints: list[str] = []  # guides with hard stops (travel, stroke; physics/stops.py)
        self.frame_tendons: list[str] = []  # the end-effector's frame stops
        self._sites: set[str] = set()
        #: the overview camera looks along -camera_direction at the model's bounding sphere
        self.camera_direction = np.array([0.2, -0.75, 0.65])
        self._points: list[np.ndarray] = []  # every fixed point and rail end, for the camera

    # ------------------------------------------------------------------ geometry helpers
    def to3(self, p: Any) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        return np.concatenate([p, np.zeros(3 - p.shape[-1])]) if p.shape[-1] < 3 else p.copy()

    def fixed_site(self, name: str, pos: Any, visual: bool = True) -> str:
        self._unique(name)
        size = 0.012 * self.scale if visual else 0.004 * self.scale
        rgba = COLOURS["pulley"] if visual else [0, 0, 0, 0]
        self._points.append(self.to3(pos))
        self.spec.worldbody.add_site(name=name, pos=self.to3(pos), size=[size, 0, 0], rgba=rgba,
                                     group=2 if visual else 4)
        return name

    def pulley(self, name: str, pos: Any) -> str:
        """A fixed pulley at ``pos`` (a first pulley of the mechanism: ``pulley_A1``, ...)."""
        name = self.fixed_site(name, pos)
        self.spec.worldbody.add_geom(name=name, type=self.mj.mjtGeom.mjGEOM_SPHERE, pos=self.to3(pos),
                                     size=[0.02 * self.scale, 0, 0], rgba=COLOURS["pulley"],
                                     contype=0, conaffinity=0, group=1)
        return name

    def frame_pulley(self, name: str, j: int) -> "FramePulley":
        """Frame pulley ``j`` of the mechanism's layout (``mech.layout``), named ``name``: a site
        (a point pulley, as drawn in the thesis) or, with a radius, a cylinder geom normal to the
        plane that the cable wraps on the layout's side (a side site), leaving along the layout's
        exit direction to a fixed site ``exit_clearance`` beyond the exit point E."""
        layout = self.mech.layout
        r = float(layout.radii[j])
        if r == 0:
            site = self.pulley(name, layout.centres[j])
            return FramePulley(site, [site], self.to3(layout.centres[j]), 0.0)
        mj = self.mj
        c = self.to3(layout.centres[j])
        d = self.to3(layout.exits[j])
        sigma = float(layout.senses[j])
        radial_exit = np.array([sigma * d[1], -sigma * d[0], 0.0])  # n = R(-sigma 90 deg) d
        exit_point = c + r * radial_exit
        self._unique(name)
        self.spec.worldbody.add_geom(name=name, type=mj.mjtGeom.mjGEOM_CYLINDER, pos=c, size=[r, 0.01 * self.scale, 0],
                                     rgba=COLOURS["pulley"], contype=0, conaffinity=0, group=1)
        side = self.fixed_site(f"{name}_side", c + 2.0 * r * radial_exit, visual=False)
        clearance = 0.05 * self.scale
        leave = self.fixed_site(f"{name}_exit", exit_point + clearance * d, visual=False)
        self._points.append(c)
        return FramePulley(name, [("geom", name, side), leave], exit_point + clearance * d, clearance)

    def guide_site(self, guide: Guide, name: str, offset: Any) -> str:
        self._unique(name)
        guide.body.add_site(name=name, pos=np.asarray(offset, float), size=[0.008 * self.scale, 0, 0],
                            rgba=COLOURS["pulley"], group=2)
        return name

    def _unique(self, name: str) -> None:
        if name in self._sites:
            raise ConfigError(f"model layout: duplicate site {name!r}")
        self._sites.add(name)

    # ------------------------------------------------------------------ bodies
    def end_effector(self, pos: Any = None) -> str:
        """The end-effector: a point mass m_p on slide joints ee_x, ee_y[, ee_z] whose positions
        are P's coordinates, site ``P``; placed at ``pos`` (the reference pose) in qpos0."""
        mj = self.mj
        pos = np.zeros(3) if pos is None else self.to3(pos)
        m = self.mech.end_effector_mass
        body = self.spec.worldbody.add_body(name="end_effector", pos=pos, mass=m,
                                            inertia=[1e-6 * m * self.scale**2] * 3)
        body.explicitinertial = True  # so that the MJCF keeps the mass
        self._ee_body = body
        for k, axis in enumerate("xyz"[: self.dim]):
            ax = np.zeros(3)
            ax[k] = 1.0
            name = f"ee_{axis}"
            body.add_joint(name=name, type=mj.mjtJoint.mjJNT_SLIDE, axis=ax, ref=float(pos[k]))  # qpos = p
            self.ee_joints.append(name)
        body.add_geom(name="end_effector", type=mj.mjtGeom.mjGEOM_SPHERE, size=[0.03 * self.scale, 0, 0],
                      rgba=COLOURS["ee"], contype=0, conaffinity=0, group=1)
        self._unique("P")
        body.add_site(name="P", pos=[0, 0, 0], size=[0.01 * self.scale, 0, 0], rgba=COLOURS["ee"])
        return "P"

    def standoff(self, guide: Guide) -> float:
        """Distance along the axis from a moving site (at q = 0) to its fixed guide pulley."""
        return guide.travel + self.clearance

    def guide(self, name: str, origin: Any, axis: Any, mass: float, travel: float, kind: str,
              home: float = 0.0, rail: tuple[float, float] | None = None,
              limits: tuple[float, float] | None = None) -> Guide:
        """A body on a slide joint through ``origin`` (q = 0) along ``axis``, at q = ``home`` in
        the reference configuration (the joint's ``ref``, so that qpos0 is the reference pose);
        a rail is drawn over ``rail`` = (q_lo, q_hi) (default +-(travel + clearance/2)), and the
        joint has hard stops (:mod:`.stops`): at ``limits`` = (q_lo, q_hi) when the config gives the
        guide's travel/stroke (``travel`` is widened to reach them), else at the rail's ends (the
        guide pulleys sit a further clearance/2 beyond, so a cable segment never shrinks to
        nothing). A massless guide gets
        1e-4 m_p so that MuJoCo can integrate it. Gravity is compensated on guides
        (``gravcomp``): as in the analytic model, only the end-effector has weight."""
        mj = self.mj
        origin, axis = self.to3(origin), unit(self.to3(axis))
        if mass <= 0:
            mass = 1e-4 * self.mech.end_effector_mass
            self.notes.append(f"{name}: zero mass raised to {mass:g} kg")
        body = self.spec.worldbody.add_body(name=name, pos=origin + home * axis, mass=mass,
                                            inertia=[1e-6 * mass * self.scale**2] * 3, gravcomp=1.0)
        body.explicitinertial = True
        joint = body.add_joint(name=name, type=mj.mjtJoint.mjJNT_SLIDE, axis=axis, ref=float(home))
        if limits is not None:  # the configured travel/stroke (``limits``: q range)
            travel = stops.reach(limits, travel, home)
        lo, hi = (-travel - 0.5 * self.clearance, travel + 0.5 * self.clearance) if rail is None else rail
        # hard stops, as stiff as the step resolves; outside the workspace's needs by default,
        # so inactive while the robot works
        stops.limit_joint(self, joint, *(limits if limits is not None else (lo, hi)))
        half = 0.025 * self.scale
        body.add_geom(name=name, type=mj.mjtGeom.mjGEOM_BOX, size=[half, half, half],
                      rgba=COLOURS["carriage" if kind == "carriage" else "slider"], contype=0,
                      conaffinity=0, group=1)
        self._points += [origin + lo * axis, origin + hi * axis]
        self.spec.worldbody.add_geom(name=f"{name}_rail", type=mj.mjtGeom.mjGEOM_CAPSULE,
                                     fromto=np.concatenate([origin + lo * axis, origin + hi * axis]),
                                     size=[0.004 * self.scale, 0, 0], rgba=COLOURS["rail"],
                                     contype=0, conaffinity=0, group=1)
        g = Guide(name, body, origin, axis, float(travel), kind, float(home))
        self.guides[name] = g
        return g

    def frame_line(self, a: Any, b: Any) -> None:
        """A thin static line (the footprint's outline, supports)."""
        self.spec.worldbody.add_geom(type=self.mj.mjtGeom.mjGEOM_CAPSULE,
                                     fromto=np.concatenate([self.to3(a), self.to3(b)]),
                                     size=[0.002 * self.scale, 0, 0], rgba=COLOURS["frame"],
                                     contype=0, conaffinity=0, group=1)

    # ------------------------------------------------------------------ actuators
    def servo(self, guide: Guide) -> None:
        """Position servo on a slider (a drive that interpolates its set-point):
        f = kp (r - q) - kv q_dot, clamped to +-max_actuator_force, with the reference r the
        actuator's activation, integrating ctrl: the simulator writes r at each command (the
        position set-point with the velocity and force feed-forward folded in) and ctrl = the
        velocity set-point, so that r advances at that velocity between commands instead of
        standing still (at kp = 1e6 N/m a set-point held for a 4 ms publish period while the
        slider moves at 0.1 m/s would be a 400 N step). In force mode the same actuator is a
        pure force actuator (gain 1, no bias, r = the force).

        Stability: kp = 1e6 N/m on a 50 g slider rings at 4.5 krad/s, beyond an explicit 0.5 ms
        step (omega h = 2.2); MuJoCo's implicit integrators take kv implicitly, which keeps it
        stable for omega h < 2 zeta + 2 sqrt(1 + zeta^2) (3.0 at the shipped zeta = 0.4). While
        the force saturates MuJoCo drops that derivative (the force is then constant), so a
        saturated servo is explicit; kv h / m_slider < 2 keeps its damping stable then."""
        mj = self.mj
        cfg = self.mech.config
        kp, kv, fmax = float(cfg["servo_kp"]), float(cfg["servo_kv"]), float(cfg["max_actuator_force"])
        act = self.spec.add_actuator(name=guide.name, trntype=mj.mjtTrn.mjTRN_JOINT, target=guide.name)
        act.dyntype = mj.mjtDyn.mjDYN_INTEGRATOR
        act.actlimited = mj.mjtLimited.mjLIMITED_FALSE
        act.gaintype = mj.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = kp
        act.biastype = mj.mjtBias.mjBIAS_AFFINE
        act.biasprm[0], act.biasprm[1], act.biasprm[2] = 0.0, -kp, -kv
        act.forcelimited = mj.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-fmax, fmax]
        act.ctrllimited = mj.mjtLimited.mjLIMITED_FALSE
        self.servos.append(guide.name)

    def spring(self, guide: Guide, preload: float, stiffness: float, anchor: Any | None = None) -> None:
        """The spring on a carriage: generalised force -(f_o + k delta) on its joint (delta = q),
        an actuator with an affine bias (so k may be zero or negative). ``anchor`` draws it.

        The carriage's losses (config ``carriage_damping`` c_s, N s/m) are viscous damping on its
        joint, -c_s delta_dot: zero at rest, so every equilibrium stays the thesis's frictionless
        statics (a Coulomb pulley friction would shift the settled tensions), and integrated
        implicitly (no step limit). They are what stops the robot after a push beyond its force
        set: with one piece of each loop slack, the carriage takes up the taut piece (it pulls
        with f_s/beta whatever the pose: a V-shaped potential around P_o) and no cable stretches,
        so the cables' dampers see the motion only at the bounces (2 % of critical) and the
        end-effector would roam for tens of seconds."""
        mj = self.mj
        set_joint_damping(self.spec.joint(guide.name), float(self.mech.config.get("carriage_damping", 0.0)))
        act = self.spec.add_actuator(name=guide.name, trntype=mj.mjtTrn.mjTRN_JOINT, target=guide.name)
        act.gaintype = mj.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = 0.0
        act.biastype = mj.mjtBias.mjBIAS_AFFINE
        act.biasprm[0], act.biasprm[1], act.biasprm[2] = -preload, -stiffness, 0.0
        act.ctrllimited = mj.mjtLimited.mjLIMITED_FALSE
        self.springs.append(guide.name)
        if anchor is not None:  # drawn as a tendon without physics
            a = self.fixed_site(f"{guide.name}_anchor", anchor)
            b = self.guide_site(guide, f"{guide.name}_hook", np.zeros(3))
            t = self.spec.add_tendon(name=f"{guide.name}_coil")
            t.wrap_site(a)
            t.wrap_site(b)
            t.width = 0.012 * self.scale
            t.rgba = COLOURS["spring"]

    # ------------------------------------------------------------------ cables
    def cable(self, name: str, first_pulley: str | None = None, start: str = "P", **kw: Any) -> CableRoute:
        """A new cable piece named after the mechanism's cable (tendon ``cable_<name>``). With a
        ``first_pulley`` it leaves ``start`` (the end-effector site) for it, and its reported length
        is that free span; without, the route is built from scratch (``span`` and
        ``elastic_length`` keywords as in :class:`CableRoute`)."""
        if isinstance(first_pulley, FramePulley):
            route = CableRoute(name, self, [start, *first_pulley.wrap], span=[[start, *first_pulley.wrap]],
                               span_offset=first_pulley.span_offset, **kw)
        elif first_pulley is not None:
            route = CableRoute(name, self, [start, first_pulley], span=[[start, first_pulley]], **kw)
        else:
            route = CableRoute(name, self, **kw)
        self.cables.append(route)
        return route

    def over_pulley(self, route: CableRoute, pulley: FramePulley, j: int) -> CableRoute:
        """The route that continues cable ``route`` (index j in ``mech.cable_names``) beyond its
        frame pulley: ``route`` itself without friction on pulley j; else ``route`` is closed as
        the span (ending on a new feed body, ``feed_<name>``) and a new route ``beyond_<name>``
        leaves the feed body and passes the pulley (see the module docstring)."""
        layout = getattr(self.mech, "layout", None)
        if layout is None or layout.frictionless or layout.friction[j].frictionless:
            return route
        name = route.name
        up = np.zeros(3)
        up[2 if self.dim == 2 else 0] = 1.0  # drawn beside the pulley, out of the robot's plane
        axis = perpendicular(up, [1.0, 0.0, 0.0] if self.dim == 2 else [0.0, 1.0, 0.0])
        origin = self.to3(layout.centres[j]) + 0.25 * self.scale * up
        travel = float(self.scale)  # more cable than any span's change over the footprint
        feed = self.guide(f"feed_{name}", origin, axis, self.feed_mass(), travel, "feed")
        # its dry friction as stiff as the step resolves (MuJoCo's default 20 ms time constant would
        # let a stuck pulley creep, and a slipping one fall short of its ratio, at slow slip)
        joint = self.spec.joint(feed.name)
        joint.solref_friction = [STOP_TIMECONST_STEPS * self.timestep, 1.0]
        # and as hard as MuJoCo allows: a soft dry friction creeps at a speed proportional to
        # (1 - d)/d under a load below its limit, and a stuck pulley would let its tensions relax
        joint.solimp_friction = [FEED_IMPEDANCE, FEED_IMPEDANCE, 0.001, 0.5, 2.0]
        g = 0.01 * self.scale * perpendicular(axis, up)
        route.attach(feed, -1.0, -g)
        beyond = CableRoute(f"beyond_{name}", self)
        beyond.leave(feed, 1.0, g)
        beyond.via(pulley.leave + 0.02 * self.scale * up, name=f"beyond_{name}_pulley", visual=False)
        self.beyond[j] = beyond
        self.feeds[j] = feed.name
        return beyond

    def feed_mass(self) -> float:
        """Mass of a feed body: omega h = 1 for its mode between two spans of the home length
        (k = EA/L each), so that the explicit cable stiffness stays stable at the time step."""
        EA = float(self.mech.config["cable_stiffness"])
        L = float(np.min(self.mech.inverse_kinematics(self.mech.home).cable_lengths))
        return 2.0 * EA / max(L, 1e-9) * self.timestep ** 2

    def ee_site(self, name: str, offset: Any) -> str:
        """An extra site on the end-effector (a pulley on P)."""
        self._unique(name)
        body = self._ee_body
        body.add_site(name=name, pos=np.asarray(offset, float), size=[0.006 * self.scale, 0, 0], rgba=COLOURS["ee"])
        return name

    # ------------------------------------------------------------------ finish
    def finish(self) -> "BuiltModel":
        """Add tendons and sensors, calibrate the one-sided cables (natural length, stiffness,
        damping; see the module docstring), return the compiled model and its metadata."""
        mj = self.mj
        mech = self.mech
        names = [c.name for c in self.cables]
        if names != list(mech.cable_names):
            raise ConfigError(f"{mech.name}: the model's cables {names} are not the mechanism's {mech.cable_names}")
        if self.servos != list(mech.actuator_names):
            raise ConfigError(f"{mech.name}: the model's actuators {self.servos} are not {mech.actuator_names}")
        if self.springs != list(mech.spring_names):
            raise ConfigError(f"{mech.name}: the model's springs {self.springs} are not {mech.spring_names}")
        routes = self.cables + [self.beyond[j] for j in sorted(self.beyond)]
        for c in routes:
            if not c.closed:
                raise ConfigError(f"cable {c.name}: route not closed")
        spec = self.spec
        elastic = []
        for c in routes:
            t = spec.add_tendon(name=f"cable_{c.name}")
            for s in c.sites:
                _wrap(t, s)
            t.width = 0.004 * self.scale
            t.rgba = COLOURS["cable"]
            elastic.append(self._elastic(c.name))
            if c.span is not None:
                span = spec.add_tendon(name=f"span_{c.name}")
                for k, branch in enumerate(c.span):
                    if k:
                        span.wrap_pulley(1.0)
                    for site in branch:
                        _wrap(span, site)
                span.rgba = COLOURS["span"]
        stops.frame(self)  # before the sensors: each stop has a reaction sensor
        sensors = self._sensors()
        self._camera()
        model = spec.compile()  # a first compile for the tendon lengths at qpos0
        data = mj.MjData(model)
        mj.mj_forward(model, data)
        EA = float(mech.config["cable_stiffness"])
        c_damp = float(mech.config["cable_damping"])
        T0 = np.asarray(mech.statics(mech.home).tensions, dtype=float)
        cables: list[CableConstants] = []
        tension_of = list(range(len(self.cables))) + sorted(self.beyond)  # the beyond part: its cable's at home
        for k, (c, act) in enumerate(zip(routes, elastic)):
            j = tension_of[k]
            tid = mj.mj_name2id(model, mj.mjtObj.mjOBJ_TENDON, f"cable_{c.name}")
            L_geom = float(data.ten_length[tid])
            T_home = max(T0[j], 0.0)
            if c.elastic_length is None:
                L_nat = L_geom / (1.0 + T_home / EA)
                L_el = L_nat
            else:  # a schematic route: the stiffness belongs to the configured length
                L_el = float(c.elastic_length)
                L_nat = L_geom - T_home * L_el / EA
            k, b = EA / L_el, c_damp / L_el
            # gear -1: actuator length -L, velocity -L_dot; bias = k (L - L_n) + b L_dot = T
            act.biasprm[0], act.biasprm[1], act.biasprm[2] = -k * L_nat, -k, -b
            cables.append(CableConstants(c.name, L_geom, L_nat, T_home, L_el, k, b, dict(c.coefficients),
                                         c.span is not None, c.span_offset))
        model = spec.compile()
        n = len(self.cables)
        return BuiltModel(spec, model, self, cables[:n], sensors, cables[n:],
                          {self.cables[j].name: self.feeds[j] for j in sorted(self.feeds)})

    def _elastic(self, name: str) -> Any:
        """The actuator that is cable ``name``'s elasticity (see the module docstring); its bias
        is calibrated in :meth:`finish`."""
        mj = self.mj
        act = self.spec.add_actuator(name=f"elastic_{name}", trntype=mj.mjtTrn.mjTRN_TENDON, target=f"cable_{name}")
        act.gear[0] = -1.0
        act.gaintype = mj.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = 0.0
        act.biastype = mj.mjtBias.mjBIAS_AFFINE
        act.ctrllimited = mj.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mj.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [0.0, CABLE_FORCE_MAX]
        act.group = CABLE_GROUP
        return act

    def _sensors(self) -> dict[str, list[str]]:
        """MuJoCo sensors for every reading of the simulator, returned as the map
        ``SimState field -> sensor names`` (in the mechanism's name order) that the simulator
        reads and :mod:`cableloop_sim.sensors` refers to."""
        mj = self.mj
        S, O = mj.mjtSensor, mj.mjtObj
        out: dict[str, list[str]] = {}

        def add(field: str, name: str, kind: Any, objtype: Any, objname: str) -> None:
            self.spec.add_sensor(name=name, type=kind, objtype=objtype, objname=objname)
            out.setdefault(field, []).append(name)

        for j in self.ee_joints:
            add("ee_position", f"{j}_pos", S.mjSENS_JOINTPOS, O.mjOBJ_JOINT, j)
            add("ee_velocity", f"{j}_vel", S.mjSENS_JOINTVEL, O.mjOBJ_JOINT, j)
        for a in self.servos:
            add("actuator_positions", f"{a}_pos", S.mjSENS_JOINTPOS, O.mjOBJ_JOINT, a)
            add("actuator_velocities", f"{a}_vel", S.mjSENS_JOINTVEL, O.mjOBJ_JOINT, a)
            add("actuator_forces", f"{a}_force", S.mjSENS_ACTUATORFRC, O.mjOBJ_ACTUATOR, a)
        for sp in self.springs:
            add("spring_deformations", f"{sp}_pos", S.mjSENS_JOINTPOS, O.mjOBJ_JOINT, sp)
            add("spring_forces", f"{sp}_force", S.mjSENS_ACTUATORFRC, O.mjOBJ_ACTUATOR, sp)
        for c in self.cables:
            add("cable_tensions", f"tension_{c.name}", S.mjSENS_ACTUATORFRC, O.mjOBJ_ACTUATOR, f"elastic_{c.name}")
            add("piece_lengths", f"length_{c.name}", S.mjSENS_TENDONPOS, O.mjOBJ_TENDON, f"cable_{c.name}")
            if c.span is not None:
                add("span_lengths", f"span_{c.name}", S.mjSENS_TENDONPOS, O.mjOBJ_TENDON, f"span_{c.name}")
        out["cable_lengths"] = [f"span_{c.name}" if c.span is not None else f"length_{c.name}" for c in self.cables]
        for j in sorted(self.beyond):  # the tension beyond a frictional frame pulley
            c = self.beyond[j]
            add("beyond_tensions", f"tension_{c.name}", S.mjSENS_ACTUATORFRC, O.mjOBJ_ACTUATOR, f"elastic_{c.name}")
        for field in ("spring_deformations", "spring_forces", "span_lengths", "beyond_tensions"):
            out.setdefault(field, [])
        stops.sensors(self)  # reactions of the hard stops (Simulator.frame_reaction, stop_forces)
        return out

    def _camera(self, fovy: float = 45.0) -> None:
        """The ``overview`` camera: framing the bounding sphere of every fixed point and rail."""
        spec = self.spec
        pts = np.array(self._points + [np.zeros(3)])
        target = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        radius = float(np.max(np.linalg.norm(pts - target, axis=1))) + 0.03 * self.scale
        distance = radius / np.sin(np.radians(0.5 * fovy)) * 0.95
        pos = target + distance * unit(self.camera_direction)
        spec.worldbody.add_camera(name="overview", pos=pos, quat=look_at_quat(pos, target), fovy=fovy)
        spec.worldbody.add_light(name="sun", pos=target + [0, 0, 2 * distance], dir=[0, 0, -1],
                                 diffuse=[0.8, 0.8, 0.8], castshadow=False)
        spec.worldbody.add_light(name="fill", pos=pos, dir=unit(target - pos), diffuse=[0.4, 0.4, 0.4], castshadow=False)


@dataclass(frozen=True)
class CableConstants:
    """How one cable was calibrated: lengths (m), its tension at P_o (N), EA/L (N/m) and c/L
    (N s/m) of its elastic length, and dL/dq per guide."""

    name: str
    length_home: float
    natural_length: float
    tension_home: float
    elastic_length: float
    stiffness: float
    damping: float
    coefficients: dict[str, float]
    has_span: bool
    span_offset: float = 0.0  # subtracted from the span tendon's length


@dataclass
class BuiltModel:
    spec: Any
    model: Any
    builder: ModelBuilder
    cables: list[CableConstants]
    #: SimState field -> the MuJoCo sensors it is read from, in the mechanism's name order
    sensors: dict[str, list[str]] = field(default_factory=dict)
    #: the pieces beyond frictional frame pulleys (``beyond_<name>``), and each cable's feed joint
    beyond: list[CableConstants] = field(default_factory=list)
    feeds: dict[str, str] = field(default_factory=dict)


#: Spectral radius above 1 that :func:`step_stability` still calls stable (finite differences).
STABILITY_TOLERANCE = 1e-6


def step_stability(model: Any, data: Any = None) -> float:
    """Spectral radius of one time step's linearised transition (``mjd_transitionFD``, centred
    differences) at the state of ``data`` (default: qpos0 at rest with zero controls): above 1, a
    small perturbation grows from step to step, i.e. the step is too long for the model's
    stiffest, lightest mode. (Rigid-body modes give 1.)"""
    mj = _mj()
    if data is None:
        data = mj.MjData(model)
    n = 2 * model.nv + model.na
    A = np.zeros((n, n))
    mj.mjd_transitionFD(model, data, 1e-7, True, A, None, None, None)
    return float(np.max(np.abs(np.linalg.eigvals(A))))
