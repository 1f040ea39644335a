"""Managed (lifecycle) nodes: the driver and the kinematics node, as ROS 2 hardware drivers are.

The standard lifecycle services of :mod:`rclpy.lifecycle` (lifecycle_msgs:
``/<node>/get_state``, ``/<node>/change_state``, ``/<node>/get_available_states``,
``/<node>/get_available_transitions``, ``/<node>/get_transition_graph``) and the
``/<node>/transition_event`` topic. The states mean:

* unconfigured: parameters declared, publishers and services there, no model loaded;
* configure (-> inactive): the node loads its model (the driver its MuJoCo simulation, started
  at home and holding there; the kinematics node its reference generator and stretch
  compensation);
* activate (-> active): the motion starts (the driver follows the set-points, the kinematics
  node takes goals, twists and paths);
* deactivate (-> inactive): the node holds (the driver's servos hold the present position; the
  kinematics reference brakes to rest within its limits and holds; inputs are refused with a
  status);
* cleanup (-> unconfigured): the model is released; shutdown likewise.

``cableloop run``, the suite (and so the pytest fixtures) and ``python -m cableloop_ros.<node>``
take both nodes to active at start-up (:func:`activate`). Each transition is reported as the
node's status ``lifecycle``.
"""
from __future__ import annotations

import traceback
from typing import Any

from rclpy.lifecycle import LifecycleNodeMixin, LifecycleState, TransitionCallbackReturn

from cableloop_sim import CableloopError

OK, FAIL = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


class ManagedNode(LifecycleNodeMixin):
    """The lifecycle of a cableloop node: mix in after :class:`CableloopNode` and call
    :meth:`init_lifecycle` at the end of ``__init__``. The node implements ``load_model``,
    ``release_model``, ``start_motion`` and ``hold`` (each returns what it did, in words)."""

    def init_lifecycle(self) -> None:
        LifecycleNodeMixin.__init__(self, enable_communication_interface=True)
        self.lifecycle_state = "unconfigured"  # reported from the first transition on

    def _LifecycleNodeMixin__change_state(self, transition_id: int) -> TransitionCallbackReturn:
        """rclpy's transition, refused (``success: false`` and a status) when the present state
        has no such transition: rclpy itself raises inside the ``change_state`` service callback."""
        available = {t[0]: t[1] for t in self._state_machine.available_transitions}
        if transition_id not in available:
            here = self._state_machine.current_state[1]
            self.report("lifecycle", self.status_level("lifecycle") or "OK",
                        f"{here}: transition {transition_id} refused (available here: "
                        f"{', '.join(sorted(available.values())) or 'none'})", always=True)
            self.flush_statuses()
            return FAIL
        return LifecycleNodeMixin._LifecycleNodeMixin__change_state(self, transition_id)

    @property
    def active(self) -> bool:
        return self.lifecycle_state == "active"

    def inactive_reason(self) -> str | None:
        """None when active, else why inputs and commands are refused."""
        if self.active:
            return None
        return f"the node is {self.lifecycle_state} (activate it: lifecycle_msgs change_state)"

    def _transition(self, state: str, level: str, step: Any) -> TransitionCallbackReturn:
        try:
            said = step()
        except CableloopError as exc:
            self.report("lifecycle", "ERROR", f"{state} failed: {exc}", always=True)
            self.flush_statuses()
            return FAIL
        except Exception as exc:  # a bug: loud, and the transition fails rather than the node
            self.internal_error(f"{state} failed: {type(exc).__name__}: {exc}", traceback.format_exc())
            return FAIL
        self.lifecycle_state = state
        # not flushed here: at start-up the statuses go out with the first cycle (or the flush
        # timer), once the node spins and its subscribers can have matched
        self.report("lifecycle", level, f"{state}: {said}", always=True)
        return OK

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._transition("inactive", "OK", self.load_model)  # a normal step: not logged

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._transition("active", "OK", self.start_motion)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._transition("inactive", "WARN", self.hold)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._transition("unconfigured", "WARN", self.release_model)

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        def release() -> str:
            if self.lifecycle_state == "active":
                self.hold()
            return self.release_model() if self.lifecycle_state != "unconfigured" else "nothing loaded"
        return self._transition("finalized", "WARN", release)

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        return OK  # back to unconfigured


def activate(node: Any) -> None:
    """Configure and activate a managed node (no-op for others); a failed transition is a
    :class:`CableloopError` with the node's own words."""
    if not isinstance(node, ManagedNode):
        return
    for name, trigger in (("configure", node.trigger_configure), ("activate", node.trigger_activate)):
        if trigger() != OK:
            status = node._statuses.get("lifecycle")
            raise CableloopError(f"{node.get_name()}: {name} failed"
                                 + (f": {status.message}" if status is not None else ""))
