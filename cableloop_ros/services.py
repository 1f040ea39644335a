"""The suite's std_srvs services (names and types: :mod:`msgs_py.services`):

* ``/cableloop/stop`` (Trigger, kinematics node): brake to rest within the limits and hold;
* ``/cableloop/home`` (Trigger, kinematics node): a goal at the home pose P_o;
* ``/cableloop/enable`` (SetBool, driver): the actuators hold and follow the set-points (true)
  or are released, exerting no force (false).

Each answers ``success`` and a ``message`` saying what happened, and reports it as the node's
status ``services`` (``actuators`` for enable). A call is applied at once, at the node's present
time (a service callback cannot wait for the next cycle on a single-threaded executor).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from msgs_py import services as S
from msgs_py.convert import point_stamped


def add_kinematics_services(node: Any) -> None:
    """``stop`` and ``home`` on the kinematics node."""
    node.create_service(S.STOP.srv_class, S.STOP.name, lambda req, res: _answer(node, res, *_stop(node)))
    node.create_service(S.HOME.srv_class, S.HOME.name, lambda req, res: _answer(node, res, *_home(node)))


def add_driver_services(node: Any) -> None:
    """``enable`` on the driver."""
    node.create_service(S.ENABLE.srv_class, S.ENABLE.name, lambda req, res: _answer(node, res, *_enable(node, req.data),
                                                                                   status="actuators"))


def _answer(node: Any, res: Any, success: bool, message: str, status: str = "services") -> Any:
    res.success, res.message = bool(success), message
    node.report(status, "OK" if success else "WARN", message, always=True)
    node.flush_statuses()
    return res


def _now(node: Any) -> tuple[float, int]:
    """The time a call takes effect: the node's clock, never before the reference's own time."""
    stamp = node.clock.stamp(node.stamp_ns())
    t = max(stamp * 1e-9, node.generator.t or 0.0)
    return t, int(round(t * 1e9))


def _inactive(node: Any) -> str | None:
    why = getattr(node, "inactive_reason", None)
    return why() if callable(why) else None


def _stop(node: Any) -> tuple[bool, str]:
    if node.generator is None:  # inactive it holds already; unconfigured there is nothing to stop
        return False, f"stop refused: {_inactive(node)}"
    node._pending = [item for item in node._pending if item[0] == "payload"]  # inputs not yet applied are dropped
    t, _ = _now(node)
    return True, "stop: " + node.generator.stop(t)


def _home(node: Any) -> tuple[bool, str]:
    if (why := _inactive(node)) is not None:
        return False, f"home refused: {why}"
    t, stamp = _now(node)
    home = node.mech.home
    res = node.generator.set_goal(home, t)
    node._pub_applied["goal"].publish(point_stamped(home, node.frame, stamp))  # recorded as the goal it is
    node.report("goal", "OK" if res.accepted and not res.clamped else "WARN", res.message,
                {"goal": home.tolist(), "target": res.goal.tolist(), "cycle_ns": stamp}, always=True)
    return res.accepted, f"home: {res.message}"


def _enable(node: Any, on: bool) -> tuple[bool, str]:
    sim = node.sim  # active or inactive alike (releasing the actuators must always be possible)
    if sim is None:
        return False, f"enable refused: {_inactive(node)}: no simulated robot"
    if on:
        if node.actuators_enabled:
            return True, "actuators already enabled: holding and following the set-points"
        sim.set_actuator_mode("position")  # the servo's reference at the present position: it holds there
        node.actuators_enabled = True
        node.rejoin_from = (sim.time, sim.state().actuator_positions.copy())
        return True, (f"actuators enabled: holding the present position, then back to the set-points "
                      f"over {REJOIN_TIME:g} s")
    if not node.actuators_enabled:
        return True, "actuators already released (no actuator force)"
    sim.set_actuator_mode("force")
    sim.command(np.zeros(len(node.mech.actuator_names)))
    node.actuators_enabled = False
    return True, "actuators released: no actuator force; set-points are ignored until enabled"


#: Seconds over which re-enabled actuators go from where the released robot came to rest back to
#: the set-points (a jump would be a step of the servo: saturated forces and ringing).
REJOIN_TIME = 0.5


def rejoin(node: Any, position: np.ndarray, t: float) -> np.ndarray:
    """The actuator position to command at simulation time t: the set-point, or after an enable
    the blend q_hold + s (q_set - q_hold), s a quintic smoothstep over REJOIN_TIME."""
    start = getattr(node, "rejoin_from", None)
    if start is None:
        return position
    t0, q_hold = start
    x = (t - t0) / REJOIN_TIME
    if x >= 1.0:
        node.rejoin_from = None
        return position
    s = x**3 * (10 - 15 * x + 6 * x * x) if x > 0 else 0.0
    return q_hold + s * (np.asarray(position) - q_hold)
