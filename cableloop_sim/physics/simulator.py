"""The simulated robot (contract section 2): what the driver node steps in place of the hardware.

``Simulator(mech)`` builds the mechanism's MuJoCo model (:mod:`.builder` and the family's routing
module) and offers:

* ``reset(p=None)``: the robot at pose p (home if None) in a consistent state. Every body is put
  where rigid cables put it (end-effector at p, sliders at the inverse kinematics q(p), spring
  carriages at delta(p), sliders/connectors that follow P), then the guides are shifted by the
  stretch of the static tensions (``mech.statics(p, applied force)``; :meth:`stretch_compensation`),
  so that each cable is already stretched by T L/EA with P at p; the sliders hold that position
  on their servos with the static actuator forces as feed-forward. The model is stepped until
  every joint speed is below ``settle_velocity`` (at most ``settle_time``), so the tensions are
  those of the equilibrium; the clock is then set back to 0 and the actuator mode restored
  (force mode: holding the settled forces). At a pose the cables cannot hold (a model tension
  below 0) that cable goes slack and P leaves p, as the real robot would.
* ``command(position, velocity=None, effort=None)``: position mode: setpoints, optional velocity
  setpoints and feed-forward forces, f = kp (q_d - q) + kv (v_d - q_dot) + effort, where q_d
  advances at v_d until the next command (the drive interpolates its set-point); force mode:
  actuator forces (``position`` is then the force, ``effort`` is added). Ordered by
  ``mech.actuator_names``; forces are clamped to +-``max_actuator_force``.
* ``set_actuator_mode('position' | 'force')``: switching keeps the present actuator force (force
  mode holds it as the command; position mode holds the present position with it as feed-forward).
* ``apply_force(f)``: physical force on the end-effector, world frame, kept until changed.
* ``step(n=1)``: one ``mj_step(m, d, nstep=n)`` call.
* ``state()``: a :class:`SimState` at the current time, evaluated by one ``mj_forward`` after the
  state changed (repeated calls are free). Code that writes ``sim.data`` itself calls
  :meth:`forward` afterwards.
* ``render_png(path, width, height)``: headless picture from the ``overview`` camera, cables
  coloured by tension (red when slack).

Pulley friction (issue 13; :mod:`.builder`): where a frame pulley has friction, the piece over it
is a span and the rest beyond it (``beyond_tensions`` reports the latter's tension), joined by a
feed joint whose dry friction :meth:`step` sets every ``friction_update`` steps from the
neighbouring tensions (the capstan's or bearing's ratio at the present wrap): the tension drops
across a slipping pulley as the law says, and each span goes slack on its own.

A cable is *slack* when it carries no tension: its elastic actuator is clamped at 0, so its
tension is exactly 0; the flag uses ``slack_tension`` (1e-3 N) so that a float residue never
counts as taut. (``min_tension`` of the config is the monitor's stricter working threshold.)

Hardware-like defaults (issue 11): the slider servos are stiff (config ``servo_kp`` 1e6 N/m, so
the cables, not the servos, set the robot's stiffness; their force range is
``max_actuator_force``), the cables have no inertia of their own (:mod:`.builder`), and the
shipped time steps keep every mechanism stable (``notes`` says when a step is too long for the
lightest bodies, from the spectral radius of one linearised step, :func:`.builder.step_stability`).
``state()`` is the exact state; what the robot's sensors report is :mod:`cableloop_sim.sensors`.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._arrays import as_batch
from ..errors import InputError, SolverError
from .routing import build_model
from .builder import STABILITY_TOLERANCE, _mj, step_stability


@dataclass(frozen=True)
class SimState:
    """The robot's measured state; arrays in the mechanism's name order, dicts by cable name."""

    time: float
    ee_position: np.ndarray
    ee_velocity: np.ndarray
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray
    actuator_forces: np.ndarray
    spring_deformations: np.ndarray
    spring_forces: np.ndarray
    cable_tensions: dict[str, float]
    cable_lengths: dict[str, float]  # free span P -> first pulley, as the analytic model
    slack: dict[str, bool]
    piece_lengths: dict[str, float]  # whole cable piece (tendon) length
    #: with pulley friction: the tension of each piece beyond its frame pulley, by cable name
    beyond_tensions: dict[str, float] = field(default_factory=dict)

    def tensions(self, names: list[str]) -> np.ndarray:
        """Cable tensions as an array in the order ``names`` (e.g. ``mech.cable_names``)."""
        return np.array([self.cable_tensions[n] for n in names])


MODES = ("position", "force")


class Simulator:
    """MuJoCo model of a cable-loop mechanism driven like the real robot (see the module doc)."""

    slack_tension = 1e-3  # N
    settle_velocity = 1e-5  # m/s
    settle_time = 3.0  # s

    def __init__(self, mech: Any, timestep: float | None = None):
        if timestep is not None:
            timestep = _positive(timestep, "timestep")
        mj = _mj()
        self._mj = mj
        self.mech = mech
        built = build_model(mech, timestep)
        self.spec, self.model, self.cables = built.spec, built.model, built.cables
        self.notes = list(built.builder.notes)
        self._stop_joints = list(built.builder.stop_joints)
        self.data = mj.MjData(self.model)
        m = self.model
        self.timestep = float(m.opt.timestep)
        self.dof = mech.dof
        self.cable_names = list(mech.cable_names)
        self.actuator_names = list(mech.actuator_names)
        self.spring_names = list(mech.spring_names)
        self._act = np.array([mj.mj_name2id(m, mj.mjtObj.mjOBJ_ACTUATOR, n) for n in self.actuator_names], dtype=int)
        self._ref = m.actuator_actadr[self._act].astype(int)  # the servos' references (mjData.act)
        self._ee_body = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "end_effector")
        joint_adr = lambda n: int(m.jnt_qposadr[mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, n)])  # noqa: E731
        self._q_ee = np.array([joint_adr(j) for j in built.builder.ee_joints], dtype=int)
        self._q_act = np.array([joint_adr(n) for n in self.actuator_names], dtype=int)
        self._q_spring = np.array([joint_adr(n) for n in self.spring_names], dtype=int)
        dof_adr = lambda n: int(m.jnt_dofadr[mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, n)])  # noqa: E731
        self._v_ee = np.array([dof_adr(j) for j in built.builder.ee_joints], dtype=int)
        self._v_act = np.array([dof_adr(n) for n in self.actuator_names], dtype=int)
        self._v_spring = np.array([dof_adr(n) for n in self.spring_names], dtype=int)
        follow = {n: np.asarray(r, dtype=float) for n, r in built.builder.passive.items() if r is not None}
        self._follow_q = np.array([joint_adr(n) for n in follow], dtype=int)
        self._follow_v = np.array([dof_adr(n) for n in follow], dtype=int)
        self._follow_rows = np.array(list(follow.values())).reshape(len(follow), self.dof)
        sensor = lambda n: int(m.sensor_adr[mj.mj_name2id(m, mj.mjtObj.mjOBJ_SENSOR, n)])  # noqa: E731
        #: SimState field -> MuJoCo sensor names (the built model's map; cableloop_sim.sensors)
        self.sensor_names = {k: list(v) for k, v in built.sensors.items()}
        self._s = {k: [sensor(n) for n in names] for k, names in self.sensor_names.items()}
        self._s = {k: np.array(v, dtype=int) for k, v in self._s.items()}
        self._cable_tendons = np.array([mj.mj_name2id(m, mj.mjtObj.mjOBJ_TENDON, f"cable_{c}") for c in self.cable_names], dtype=int)
        self._setup_friction(built)
        # guides: servo ones first, then the passive ones (carriages, connectors ...)
        passive = [g for g in built.builder.guides if g not in self.actuator_names]
        self._guides = self.actuator_names + passive
        self._q_guides = np.array([joint_adr(g) for g in self._guides], dtype=int)
        self._k_cable = np.array([c.stiffness for c in self.cables + self._beyond])
        self._T_home = np.array([c.tension_home for c in self.cables + self._beyond])
        # reported length of a cable without a span tendon: elastic length + stretch
        self._span_offset = np.array([-c.span_offset if c.has_span else c.elastic_length - c.natural_length
                                      for c in self.cables])
        cfg = mech.config
        self.kp, self.kv = float(cfg["servo_kp"]), float(cfg["servo_kv"])
        self.max_actuator_force = float(cfg["max_actuator_force"])
        self.max_tension = float(cfg["max_tension"])
        self._mode = "position"
        self._f_ext = np.zeros(self.dof)
        self._warnings = self._warning_counts()
        self._cache: tuple[float, np.ndarray] | None = None  # (time, sensordata) of the last evaluation
        self.reset()
        rho = step_stability(self.model, self.data)
        if rho > 1.0 + STABILITY_TOLERANCE:
            self.notes.append(f"{mech.name}: a {self.timestep:g} s step is unstable at the reference pose "
                              f"(spectral radius {rho:.4f} > 1): reduce the time step")

    # ------------------------------------------------------------------ properties
    @property
    def actuator_mode(self) -> str:
        return self._mode

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def external_force(self) -> np.ndarray:
        return self._f_ext.copy()

    # ------------------------------------------------------------------ control
    def reset(self, p: Any = None, settle: bool = True) -> SimState:
        """Put the robot at pose ``p`` (home if None) and let it settle (see the module doc).
        The currently applied external force is kept and enters the feed-forward statics; the
        slider setpoints include the stretch compensation of the static tensions
        (:meth:`stretch_compensation`), so that the end-effector settles at p."""
        mech = self.mech
        p = mech.home.copy() if p is None else self._vector(p, self.dof, "p")
        st = mech.statics(p, self._f_ext)  # WorkspaceError outside the footprint
        mode = self._mode
        self._mj.mj_resetData(self.model, self.data)
        self._warnings = self._warning_counts()  # mj_resetData clears MuJoCo's warning counters
        self._set_mode("position")
        q = self.set_configuration(p, np.nan_to_num(st.tensions))
        self.apply_force(self._f_ext)
        self.command(q, effort=np.nan_to_num(st.actuator_forces))
        self.forward()
        if settle:
            self.settle()
        self.data.time = 0.0
        self._cache = None
        if mode == "force":
            self.set_actuator_mode("force")
        return self.state()

    def set_configuration(self, p: Any, tensions: Any = None) -> np.ndarray:
        """Place every body at rest where rigid cables put it for pose ``p`` (inverse kinematics of
        the actuators and springs; sliders and connectors that follow P), then, if ``tensions``
        (by ``mech.cable_names``) are given, shift the guides so that each cable is stretched for
        its tension (:meth:`stretch_compensation`). Returns the actuator positions; the clock,
        commands and actuator mode are untouched (:meth:`reset` does the whole job)."""
        p = self._vector(p, self.dof, "p")
        kin = self.mech.inverse_kinematics(p)  # WorkspaceError outside the footprint
        d = self.data
        d.qvel[:] = 0.0
        d.qpos[self._q_ee] = p
        d.qpos[self._q_act] = kin.actuators
        if self.spring_names:
            d.qpos[self._q_spring] = kin.springs
        d.qpos[self._follow_q] = self._follow_rows @ p
        self._ratios_at = -np.inf  # a new pose: the pulleys' wraps anew
        if tensions is not None:
            d.qpos[self._q_guides] += self._stretch_shift(self._vector(tensions, len(self.cable_names), "tensions"))
        self.forward()
        return d.qpos[self._q_act].copy()

    def settle(self, max_time: float | None = None, velocity: float | None = None) -> float:
        """Step (10 ms at a time) until every joint speed, and the speed every joint would gain
        in the next 10 ms at its present acceleration, are below ``velocity`` (default
        ``settle_velocity``), at most ``max_time`` (default ``settle_time``) s; returns the time
        it took. (The acceleration term keeps a lightly damped mode, the cables' axial one, from
        passing for settled at a turning point of its oscillation.)"""
        max_time = self.settle_time if max_time is None else _positive(max_time, "max_time")
        vtol = self.settle_velocity if velocity is None else _positive(velocity, "velocity")
        chunk = max(1, int(round(0.01 / self.timestep)))
        horizon = chunk * self.timestep
        t0 = self.data.time
        while self.data.time - t0 < max_time:
            self.step(chunk)
            if np.max(np.abs(self.data.qvel) + horizon * np.abs(self.data.qacc)) < vtol:
                break
        return float(self.data.time - t0)

    def command(self, position: Any, velocity: Any = None, effort: Any = None) -> None:
        """Actuator setpoints by ``mech.actuator_names`` (see the module doc for the two modes)."""
        n = len(self.actuator_names)
        x = self._vector(position, n, "position" if self._mode == "position" else "force")
        f = np.zeros(n) if effort is None else self._vector(effort, n, "effort")
        if self._mode == "position":
            v = np.zeros(n) if velocity is None else self._vector(velocity, n, "velocity")
            self._set_reference(x + (self.kv * v + f) / self.kp, v)
        else:
            if velocity is not None:
                raise InputError("velocity setpoints need position mode (the actuators are in force mode)")
            self._set_reference(x + f, np.zeros(n))

    def _set_reference(self, reference: np.ndarray, rate: np.ndarray) -> None:
        """The servos' reference r (their activation) and its rate between commands (ctrl)."""
        self.data.act[self._ref] = reference
        self.data.ctrl[self._act] = rate
        self._cache = None

    def stretch_compensation(self, tensions: Any) -> np.ndarray:
        """Actuator position offsets (by ``mech.actuator_names``) that stretch every cable to
        carry ``tensions`` (by ``mech.cable_names``; negative ones count as 0) with the
        end-effector at the pose of the rigid inverse kinematics: add them to the IK setpoints.
        (The natural lengths are set at P_o, so they are zero there for its tensions.)"""
        shift = self._stretch_shift(self._vector(tensions, len(self.cable_names), "tensions"))
        return shift[: len(self.actuator_names)]

    def _stretch_shift(self, tensions: np.ndarray) -> np.ndarray:
        """Displacement of every guide (servos then passive) giving each cable the stretch of its
        tension at the present pose: least squares on (T - T_home)/k = (dL/dq) dq, with the
        tendon-length Jacobian taken numerically (routings may be nonlinear, ch. 2)."""
        tensions = np.concatenate([tensions, tensions[self._beyond_of]])  # stuck pulleys: the same beyond
        dL = (np.maximum(tensions, 0.0) - self._T_home) / self._k_cable
        return np.linalg.lstsq(self._length_jacobian(), dL, rcond=None)[0]

    def _length_jacobian(self) -> np.ndarray:
        """d(cable tendon lengths)/d(guide positions) at the present qpos, central differences."""
        mj, m, d = self._mj, self.model, self.data
        h = 1e-6 * float(self.mech.footprint.scale)
        rows = np.concatenate([self._cable_tendons, self._beyond_tendons])
        J = np.empty((len(rows), len(self._guides)))
        for k, adr in enumerate(self._q_guides):
            q = d.qpos[adr]
            d.qpos[adr] = q + h
            mj.mj_fwdPosition(m, d)
            plus = d.ten_length[rows].copy()
            d.qpos[adr] = q - h
            mj.mj_fwdPosition(m, d)
            J[:, k] = (plus - d.ten_length[rows]) / (2 * h)
            d.qpos[adr] = q
        mj.mj_fwdPosition(m, d)
        return J

    def set_actuator_mode(self, mode: str) -> None:
        """'position' (servo) or 'force' (constant force); the present actuator force is kept."""
        if mode not in MODES:
            raise InputError(f"unknown actuator mode {mode!r} (use 'position' or 'force')")
        if mode == self._mode:
            return
        self.forward()
        force = self.data.actuator_force[self._act].copy()
        q = self.data.qpos[self._q_act].copy()
        self._set_mode(mode)
        self._set_reference(force if mode == "force" else q + force / self.kp, np.zeros(len(self._act)))

    def _set_mode(self, mode: str) -> None:
        m = self.model
        if mode == "force":
            m.actuator_gainprm[self._act, 0] = 1.0
            m.actuator_biasprm[self._act, :3] = 0.0
        else:
            m.actuator_gainprm[self._act, 0] = self.kp
            m.actuator_biasprm[self._act, 0] = 0.0
            m.actuator_biasprm[self._act, 1] = -self.kp
            m.actuator_biasprm[self._act, 2] = -self.kv
        self._mode = mode
        self._cache = None

    def set_ee_velocity(self, v: Any) -> None:
        """Give the end-effector the velocity ``v`` with every slider and carriage moving with it as
        rigid cables require (q_dot = J v, delta_dot = J_delta v): a clean kick for a free
        oscillation."""
        v = self._vector(v, self.dof, "v")
        p = self.data.qpos[self._q_ee].copy()
        self.data.qvel[self._v_ee] = v
        self.data.qvel[self._v_act] = self.mech.jacobian(p) @ v
        if self.spring_names:
            self.data.qvel[self._v_spring] = self.mech.spring_jacobian(p) @ v
        self.data.qvel[self._follow_v] = self._follow_rows @ v
        self._cache = None

    def apply_force(self, f: Any) -> None:
        """Physical force (N, world frame) on the end-effector, kept until changed."""
        f = self._vector(f, self.dof, "f")
        self._f_ext = f.copy()
        self.data.xfrc_applied[self._ee_body, :] = 0.0
        self.data.xfrc_applied[self._ee_body, : self.dof] = f
        self._cache = None

    def step(self, n: int = 1) -> None:
        """Advance n time steps in one ``mj_step`` call; raises SolverError if MuJoCo diverged."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(f"step count must be a positive integer, got {n!r}")
        if self._feed_dofs.size == 0:
            self._mj.mj_step(self.model, self.data, nstep=int(n))
        else:
            self._step_with_friction(int(n))
        self._cache = None
        counts = self._warning_counts()
        if counts != self._warnings:
            self._warnings = counts
            raise SolverError(f"{self.mech.name}: the simulation diverged at t = {self.data.time:.4f} s "
                              "(MuJoCo reset the state); check masses, stiffness and time step")

    # ------------------------------------------------------------------ pulley friction
    def _setup_friction(self, built: Any) -> None:
        """Index the feed joints and the tendons around each frictional frame pulley."""
        mj, m = self._mj, self.model
        self._beyond = list(built.beyond)
        names = self.cable_names
        self._beyond_of = np.array([names.index(c.name[len("beyond_"):]) for c in self._beyond], dtype=int)
        self._beyond_tendons = np.array([mj.mj_name2id(m, mj.mjtObj.mjOBJ_TENDON, f"cable_{c.name}")
                                         for c in self._beyond], dtype=int)
        feeds = [built.feeds[names[j]] for j in self._beyond_of]
        #: cable name -> its feed joint (the cable fed over its frictional frame pulley into the span)
        self.feed_joints = {names[j]: f for j, f in zip(self._beyond_of, feeds)}
        self._feed_dofs = np.array([m.jnt_dofadr[mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, f)] for f in feeds], dtype=int)
        act = lambda n: mj.mj_name2id(m, mj.mjtObj.mjOBJ_ACTUATOR, n)  # noqa: E731
        self._span_act = np.array([act(f"elastic_{names[j]}") for j in self._beyond_of], dtype=int)
        self._beyond_act = np.array([act(f"elastic_{c.name}") for c in self._beyond], dtype=int)
        #: steps between updates of the pulleys' friction from the tensions (about 1 ms)
        self.friction_update = max(1, int(round(1e-3 / float(m.opt.timestep))))
        self._frictionloss = m.dof_frictionloss  # views, kept: the update runs every few steps
        self._actuator_force = self.data.actuator_force
        self._excess = np.zeros(len(self._beyond))
        self._ratios_at = -np.inf
        self._span_f, self._beyond_f = _contiguous(self._span_act), _contiguous(self._beyond_act)
        self._low = np.zeros(len(self._beyond))

    def friction_ratios(self) -> np.ndarray:
        """T_high / T_low of each frictional frame pulley at the present pose (its law at the
        layout's wrap there), in the order of ``beyond_tensions``."""
        layout = self.mech.layout
        p = np.array(self.data.qpos[self._q_ee])
        return layout.friction_ratios(layout.spans(p[None]))[0, self._beyond_of]

    def _step_with_friction(self, n: int) -> None:
        """n steps, the feed joints' dry friction (ratio - 1) min(T_span, T_beyond) refreshed
        every ``friction_update`` steps (the wrap, and so the ratio, once per call)."""
        mj, m, d = self._mj, self.model, self.data
        if self.data.time - self._ratios_at >= 5e-3 or self.data.time < self._ratios_at:
            # the wrap changes with the pose, slowly: refreshed every 5 ms of simulated time
            self._excess[:] = self.friction_ratios() - 1.0
            self._ratios_at = float(self.data.time)
        f, fl, k, low = self._actuator_force, self._frictionloss, self.friction_update, self._low
        span, beyond, dofs, excess = self._span_f, self._beyond_f, self._feed_dofs, self._excess
        done = 0
        while done < n:
            # the tensions before the step: the elastic actuators' forces (>= 0) of both sides
            np.minimum(f[span], f[beyond], out=low)
            low *= excess
            fl[dofs] = low
            chunk = min(k, n - done)
            mj.mj_step(m, d, nstep=chunk)
            done += chunk

    def _warning_counts(self) -> tuple[int, ...]:
        W = self._mj.mjtWarning
        return tuple(int(self.data.warning[int(w)].number) for w in (W.mjWARN_BADQACC, W.mjWARN_BADQVEL, W.mjWARN_BADQPOS))

    # ------------------------------------------------------------------ readout
    def forward(self) -> None:
        """Evaluate the model at the present state (``mj_forward``): sensors, forces."""
        self._mj.mj_forward(self.model, self.data)
        self._cache = None

    def state(self) -> SimState:
        """The state at the current time (one ``mj_forward`` if it changed since the last call)."""
        if self._cache is None:
            self._mj.mj_forward(self.model, self.data)
            self._cache = (float(self.data.time), np.array(self.data.sensordata))
        t, s = self._cache
        g = self._s
        tension = s[g["cable_tensions"]]
        names = self.cable_names
        return SimState(
            time=t,
            ee_position=s[g["ee_position"]], ee_velocity=s[g["ee_velocity"]],
            actuator_positions=s[g["actuator_positions"]], actuator_velocities=s[g["actuator_velocities"]],
            actuator_forces=s[g["actuator_forces"]],
            spring_deformations=s[g["spring_deformations"]], spring_forces=-s[g["spring_forces"]],
            cable_tensions=dict(zip(names, tension.tolist())),
            cable_lengths=dict(zip(names, (s[g["cable_lengths"]] + self._span_offset).tolist())),
            slack=dict(zip(names, (tension < self.slack_tension).tolist())),
            piece_lengths=dict(zip(names, s[g["piece_lengths"]].tolist())),
            beyond_tensions=dict(zip([names[j] for j in self._beyond_of], s[g["beyond_tensions"]].tolist())),
        )

    def frame_reaction(self) -> np.ndarray:
        """The force (world frame, N) the frame's stops exert on the end-effector now (zero away
        from the frame; :mod:`.stops`): each face pushes along its inward normal."""
        self.state()  # evaluated at the present state (one mj_forward if it changed)
        normals = self.mech.footprint.normals
        f = [float(self.data.sensor(f"stop_frame{k}").data[0]) for k in range(len(normals))]
        return -np.asarray(f) @ normals

    def stop_forces(self) -> dict[str, float]:
        """Reaction of every slider's and carriage's hard stop now (N, along its joint), by name."""
        self.state()
        return {n: float(self.data.sensor(f"stop_{n}").data[0]) for n in self._stop_joints}

    def tensions(self) -> np.ndarray:
        """Cable tensions at the last step (no re-evaluation), in ``mech.cable_names`` order:
        cheap enough to call between steps."""
        return np.array(self.data.sensordata[self._s["cable_tensions"]])

    # ------------------------------------------------------------------ output
    def render_png(self, path: Any, width: int = 640, height: int = 480, camera: str = "overview") -> str:
        """Render the current state headless (``MUJOCO_GL=egl``) to a PNG file; returns the path."""
        width, height = int(width), int(height)
        if not (16 <= width <= 1920 and 16 <= height <= 1080):
            raise InputError(f"image size {width}x{height} outside 16x16..1920x1080")
        st = self.state()
        rgba = self.model.tendon_rgba
        for j, c in zip(self._cable_tendons, self.cable_names):
            t = st.cable_tensions[c]
            if st.slack[c]:
                rgba[j] = [0.9, 0.1, 0.1, 1.0]
            else:
                w = float(np.clip(t / self.max_tension, 0.0, 1.0))
                rgba[j] = [0.95, 0.85 - 0.5 * w, 0.1 + 0.2 * (1 - w), 1.0]
        renderer = self._mj.Renderer(self.model, height=height, width=width)
        try:  # one GL context per picture, closed here (never left to the garbage collector)
            renderer.update_scene(self.data, camera=camera)
            pixels = renderer.render()
        finally:
            renderer.close()
        from PIL import Image

        path = os.fspath(path)
        Image.fromarray(pixels).save(path, format="PNG")
        return path

    def export_xml(self, path: Any = None, keyframe: bool = True) -> str:
        """The MJCF of the model; with ``keyframe``, a ``home`` keyframe holding the present state
        (positions and actuator controls), so MuJoCo's viewer opens with taut cables: load it with
        its "Load key" button or ``mj_resetDataKeyframe``."""
        spec = self.spec
        if keyframe:
            spec = self.spec.copy()
            key = spec.add_key()
            key.name = "home"
            key.qpos = self.data.qpos.copy()
            key.ctrl = self.data.ctrl.copy()
            if self.model.na:
                key.act = self.data.act.copy()
        xml = spec.to_xml()
        if path is not None:
            with open(os.fspath(path), "w", encoding="utf-8") as fh:
                fh.write(xml)
        return xml

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _vector(value: Any, n: int, name: str) -> np.ndarray:
        arr, single = as_batch(value, n, name)
        if not single:
            raise InputError(f"{name} must have shape ({n},), got {np.shape(value)}")
        return arr[0]


def _contiguous(index: np.ndarray) -> Any:
    """A slice for consecutive indices (a view, no copy in the friction update), else the indices."""
    if index.size and np.array_equal(index, np.arange(index[0], index[0] + index.size)):
        return slice(int(index[0]), int(index[0]) + index.size)
    return index


def _positive(value: Any, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number, got {value!r}") from exc
    if not np.isfinite(v) or v <= 0:
        raise InputError(f"{name} must be positive and finite, got {value!r}")
    return v
