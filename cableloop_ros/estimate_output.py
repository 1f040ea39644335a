"""The kinematics node's state estimate and outer loop (issue 12 §1): ROS plumbing only.

The mechanics are :class:`cableloop_sim.estimation.StateEstimator` (stretch-aware forward
kinematics from the encoders of ``/cableloop/joint_states`` and the load cells of
``/cableloop/cable_tensions``; the ``ee_*`` axes and ``/cableloop/ee_position`` are ground truth
and never read) and :class:`cableloop_sim.estimation.OuterLoop`. This module publishes the
estimate on ``/cableloop/ee_estimate`` at ``estimate_rate`` (simulation time of the readings'
stamps) and, with ``outer_loop`` on, feeds the correction to the reference generator. Status
``cableloop_kinematics: estimate`` says what the estimate is computed from, or why there is none.
"""
from __future__ import annotations

import functools
import traceback
from typing import Any, Callable, Mapping

import numpy as np

from cableloop_sim.errors import CableloopError, NotApplicableError
from cableloop_sim.estimation import OuterLoop, StateEstimator
from msgs_py import topics, wire
from msgs_py.convert import joint_state_arrays, pose_with_covariance_stamped, time_ns
from msgs_py.errors import MessageError

from .parameters import Param

PARAMETERS = [
    Param("estimate_rate", 50.0, "how often /cableloop/ee_estimate is computed from the encoders and load cells "
          "(simulation time); 0: no estimate (and no outer loop)", "Hz", 0.0, 1e4),
    Param("outer_loop", False, "slow integral correction of the set-points from the estimate's error while the "
          "reference rests (needs estimate_rate > 0)"),
    Param("outer_loop_gain", 1.0, "integral gain of the outer loop (1/gain: its time constant)", "1/s", 0.0, 100.0),
    Param("outer_loop_limit", 0.005, "largest correction of the commanded position", "m", 0.0, 0.1),
]
NAMES = tuple(p.name for p in PARAMETERS)


def _kept_alive(callback: Callable[..., Any]) -> Callable[..., Any]:
    """No exception of the estimate escapes into the node's executor: a bug is the node's
    ``internal`` ERROR (as ``guarded`` does for the node's own callbacks), the node runs on."""
    @functools.wraps(callback)
    def wrapper(self: "EstimateOutput", *args: Any) -> Any:
        try:
            return callback(self, *args)
        except Exception as exc:  # noqa: BLE001 - a bug: loud, but the set-points keep coming
            self.node.internal_error(f"estimate: {callback.__name__} failed: {type(exc).__name__}: {exc}",
                                     traceback.format_exc())
            return None
    return wrapper


class EstimateOutput:
    """Composed into the kinematics node (``node``): call :meth:`on_joint_states` with every
    ``/cableloop/joint_states`` message; it subscribes to the load cells itself."""

    def __init__(self, node: Any):
        self.node = node
        self.mech = node.mech
        self.estimator: StateEstimator | None = None
        self.unavailable: str | None = None
        self.loop = OuterLoop(self.mech.dof, node.params["outer_loop_gain"], node.params["outer_loop_limit"])
        self.tensions: np.ndarray | None = None
        self._tensions_ns: int | None = None
        self._pending: Any = None  # encoder reading waiting for its load cells
        self._decode = wire.JointStateDecoder()
        self.last: Any = None  # the latest Estimate
        self.last_ns: int | None = None
        self.count = 0
        self._names = list(self.mech.actuator_names) + list(self.mech.spring_names)
        self._pub = node.publisher(topics.EE_ESTIMATE)
        node.subscribe(topics.CABLE_TENSIONS, self._on_tensions)
        self._report_state()

    # -- parameters -------------------------------------------------------------------
    def apply_parameters(self, changed: Mapping[str, Any]) -> None:
        p = self.node.params
        if {"outer_loop_gain", "outer_loop_limit"} & set(changed):
            self.loop.set_gains(p["outer_loop_gain"], p["outer_loop_limit"])
        if "outer_loop" in changed and not p["outer_loop"]:
            self.loop.reset()
        if {"estimate_rate", "outer_loop"} & set(changed):
            if p["estimate_rate"] == 0:
                self.loop.reset()
            self._report_state()
        self._apply_correction()

    def configured(self) -> None:
        """The node has (re)built its reference generator (lifecycle configure): the outer loop
        starts again from zero on it."""
        self.loop.reset()
        self._apply_correction()

    def _apply_correction(self) -> None:
        if self.node.generator is None:  # not configured (lifecycle): nothing to correct yet
            return
        on = self.node.params["outer_loop"] and self.node.params["estimate_rate"] > 0
        self.node.generator.correction = self.loop.correction.copy() if on else np.zeros(self.mech.dof)

    def _report_state(self) -> None:
        p = self.node.params
        if p["estimate_rate"] == 0:
            self.node.report("estimate", "OK", "no state estimate (estimate_rate 0); outer loop off")
        elif self.unavailable:
            self.node.report("estimate", "OK", f"no state estimate: {self.unavailable}")
        else:
            loop = (f"outer loop on (gain {p['outer_loop_gain']:g}/s, limit {p['outer_loop_limit'] * 1e3:g} mm)"
                    if p["outer_loop"] else "outer loop off")
            self.node.report("estimate", "OK", f"estimate from the encoders and load cells at "
                             f"{p['estimate_rate']:g} Hz; {loop}")

    # -- inputs -----------------------------------------------------------------------
    # The driver publishes the encoders (joint states) and then the load cells of one step with
    # one stamp: an estimate pairs the two of the same stamp (a moving robot's tensions of the
    # step before would mis-state the stretch). Sensors that are not synchronised (stamps never
    # equal) pair each encoder reading with the next load-cell reading.
    @_kept_alive
    def _on_tensions(self, msg) -> None:
        try:
            self.tensions = joint_state_arrays(msg, self.mech.cable_names).effort
        except MessageError:
            self.tensions = None  # the estimate then waits for a valid reading
            return
        self._tensions_ns = time_ns(msg.header.stamp)
        pending, self._pending = self._pending, None
        if pending is not None and self.tensions is not None and self._tensions_ns >= time_ns(pending.header.stamp):
            self._estimate(pending)

    @_kept_alive
    def on_joint_states(self, msg) -> None:
        p = self.node.params
        if p["estimate_rate"] <= 0:
            return
        raw = isinstance(msg, bytes)  # the node subscribes to joint states as CDR bytes
        stamp = wire.stamp_ns_of(msg) if raw else time_ns(msg.header.stamp)
        period = int(round(1e9 / p["estimate_rate"]))
        if self.last_ns is not None and 0 <= stamp - self.last_ns < period:
            return
        if raw:
            msg = self._decode(msg)  # only the readings an estimate uses
        if self.tensions is not None and self._tensions_ns == stamp:
            self._estimate(msg)
        else:
            self._pending = msg

    def _build(self) -> StateEstimator | None:
        if self.estimator is None and self.unavailable is None:
            try:  # shares the compensation's stretch model (elastic lengths, EA, T_o)
                comp = getattr(self.node, "_compensation", None)
                self.estimator = StateEstimator(self.mech, comp)
            except NotApplicableError as exc:
                self.unavailable = str(exc)
                self._report_state()
        return self.estimator

    def _estimate(self, msg) -> None:
        p = self.node.params
        stamp = time_ns(msg.header.stamp)
        est = self._build()
        if est is None:
            return
        try:
            arrays = joint_state_arrays(msg, self._names)
            if arrays.position is None:
                return
            q = arrays.position[: len(self.mech.actuator_names)]
            delta = arrays.position[len(self.mech.actuator_names):] if self.mech.spring_names else None
            e = est.estimate(q, delta, self.tensions)
        except (MessageError, CableloopError, np.linalg.LinAlgError) as exc:
            self.node.report("estimate", "WARN", f"no state estimate from this reading: {exc}")
            est.reset()
            return
        if self.node.status_level("estimate") == "WARN":
            self._report_state()
        dt = 0.0 if self.last_ns is None else (stamp - self.last_ns) * 1e-9
        self.last, self.last_ns = e, stamp
        self.count += 1
        self._pub.publish(pose_with_covariance_stamped(e.position, e.covariance, self.node.frame, stamp))
        if p["outer_loop"] and self.node.generator is not None:
            gen = self.node.generator
            resting = gen.mode == "hold" and not np.any(gen.v)
            self.loop.update(gen.p, e.position, dt, resting)
            self._apply_correction()
