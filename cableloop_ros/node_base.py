"""What every cableloop node shares: the mechanism from its parameters, its parameter table
(validated at start-up and at run time with the same messages), guarded callbacks (bad input
never kills a node), short publisher/subscription helpers, and its own diagnostics.

Statuses ``<node>: <name>`` are published when their level or message changes (or, for an
answer to an input, every time), gathered into one DiagnosticArray per cycle or burst of
callbacks, and all of them again once a second, as diagnostic_updater does: never once per
cycle. Each node also reports ``<node>: mechanism`` with the identity of
the robot it runs (``mechanism_id``, :func:`cableloop_sim.identity.mechanism_identity`), which
the monitor compares across nodes.
"""
from __future__ import annotations

import functools
import time
import traceback
from collections import Counter
from typing import Any, Callable, ClassVar, Mapping

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter

from cableloop_sim import DEFAULT_MECHANISM, CableloopError, ConfigError, Mechanism, load_mechanism
from cableloop_sim.identity import mechanism_identity
from cableloop_sim.registry import flat_keys
from msgs_py import topics
from msgs_py.diagnostics import diagnostic_array, diagnostic_status
from msgs_py.topics import Topic

from .parameters import ParameterTable, ros_value

#: Contract section 1: the flat mechanism overrides accepted as ROS parameters, derived from the
#: config schemas of every family (so a new config key is never missed), aliases included.
OVERRIDE_NAMES: tuple[str, ...] = flat_keys()
#: Wall-clock seconds between two publications of every status of a node.
STATUS_PERIOD = 1.0
#: Wall-clock seconds a reported status may wait to be published with the ones after it.
FLUSH_AFTER = 0.002
#: Wall-clock seconds between two log lines of one WARN/ERROR status.
LOG_PERIOD = 5.0
_MECHANISM_NOTE = "read-only: the robot is fixed when the node starts; restart the node to change it"


#: Largest magnitude of a position (m) or velocity (m/s) accepted in an input message: a larger
#: one is malformed rather than far away (and arithmetic on it would overflow).
INPUT_LIMIT = 1e6


def check_magnitude(field: str, values: Any, limit: float, unit: str) -> None:
    """MessageError if a component of ``values`` (finite) exceeds ``limit``, or, for ``unit``
    ``"N"``, if the vector's norm does (computed without overflow)."""
    import numpy as np

    from msgs_py.errors import MessageError
    values = np.asarray(values, dtype=float)
    big = float(np.abs(values).max(initial=0.0))
    if big > limit:
        k = int(np.argmax(np.abs(values)))
        raise MessageError(f"{field}[{k}] = {values[k]:.4g} {unit} is beyond +-{limit:g} {unit}")
    if unit == "N" and float(np.linalg.norm(values)) > limit:
        raise MessageError(f"|{field}| = {np.linalg.norm(values):.4g} N exceeds {limit:g} N")


def guarded(status: str, rejected: str = "{error}", clears: bool = True) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Run a callback so that no exception escapes into the executor. An input the project
    refuses (a :class:`CableloopError`) is reported as ``status`` ERROR with the message
    ``rejected.format(error=...)``, once per bad input; once a later call succeeds, the ERROR is
    cleared (``clears``; a callback whose answer comes later, like a goal's, passes False). Any
    other exception is a bug: logged with its traceback and reported as ``internal`` ERROR."""
    def decorate(callback: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(callback)
        def wrapper(self: "CableloopNode", *args: Any, **kwargs: Any) -> Any:
            try:
                result = callback(self, *args, **kwargs)
            except CableloopError as exc:
                self.report(status, "ERROR", rejected.format(error=exc), always=True)
                self._guard_errors.add(status)
                return None
            except Exception as exc:  # a bug: keep the node alive, but make it loud
                self.internal_error(f"{callback.__name__} failed: {type(exc).__name__}: {exc}", traceback.format_exc())
                return None
            if clears and status in self._guard_errors:
                self._guard_errors.discard(status)
                if self.status_level(status) == "ERROR":
                    self.report(status, "OK", f"valid {status} input again")
            return result
        return wrapper
    return decorate


class CableloopNode(Node):
    """A node of the suite: loads its mechanism from the ``mechanism`` parameter and overrides,
    declares ``PARAMETERS`` (a :class:`ParameterTable`) into ``self.params``."""

    PARAMETERS: ClassVar[ParameterTable | None] = None

    def __init__(self, name: str, *, mechanism: Mechanism | None = None, **node_kwargs: Any):
        super().__init__(name, **node_kwargs)
        self._statuses: dict[str, Any] = {}
        self._guard_errors: set[str] = set()
        self._refusals: dict[str, str] = {}
        self.internal_errors: list[str] = []
        self.reported: Counter[tuple[str, str]] = Counter()  # (status, level) -> publications
        self._logged: dict[str, float] = {}
        self._outbox: list[Any] = []  # statuses reported, not yet published
        self._flush_due = False
        self._flush_timer = self.create_timer(FLUSH_AFTER, self.flush_statuses, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._flush_timer.cancel()  # armed by report()
        self._diag_pub = self.publisher(topics.DIAGNOSTICS)
        self.mech = self._mechanism(mechanism)
        self.identity = mechanism_identity(self.mech)
        self.params: dict[str, Any] = self._declare_table(self.PARAMETERS) if self.PARAMETERS else {}
        self.add_pre_set_parameters_callback(self._pre_set)
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(STATUS_PERIOD, self._republish, clock=self._steady)

    # -- plumbing -------------------------------------------------------------------
    def publisher(self, topic: Topic) -> Any:
        """A publisher of a contract topic (its type and QoS from ``msgs_py.topics``)."""
        return self.create_publisher(topic.msg_class, topic.name, topic.qos)

    def subscribe(self, topic: Topic, callback: Callable[[Any], None], raw: bool = False) -> Any:
        """A subscription to a contract topic (its type and QoS from ``msgs_py.topics``);
        ``raw``: the callback gets the CDR bytes (for :mod:`msgs_py.wire`'s decoders)."""
        return self.create_subscription(topic.msg_class, topic.name, callback, topic.qos, raw=raw)

    def stamp_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    # -- the mechanism --------------------------------------------------------------
    def _override(self, name: str) -> Any:
        param = self._parameter_overrides.get(name)
        return None if param is None else param.value

    def _mechanism(self, given: Mechanism | None) -> Mechanism:
        """The mechanism (given by the suite, or loaded from the ``mechanism`` parameter and the
        overrides); then ``mechanism`` and every config key ROS can represent are declared
        read-only with the values the node really runs."""
        if given is not None:
            mech = given
        else:
            overrides = {k: self._override(k) for k in OVERRIDE_NAMES if self._override(k) is not None}
            mech = load_mechanism(self._override("mechanism") or DEFAULT_MECHANISM, **overrides)
        name = self._override("mechanism") or mech.name
        if not isinstance(name, str):
            raise ConfigError(f"{self.get_name()}: parameter 'mechanism' must be a mechanism name or YAML path, got {name!r}")
        self._force_override("mechanism", name)
        self.declare_parameter("mechanism", name, ParameterDescriptor(
            description="the mechanism: a name in config/mechanisms/ or a YAML path", read_only=True,
            additional_constraints=_MECHANISM_NOTE))
        schema = type(mech).full_schema()
        for fields in schema.values():
            for key, spec in fields.items():
                value = ros_value(mech.config.get(key))
                if value is None:
                    continue  # a nested list (pulley coordinates...): not a ROS parameter type
                self._force_override(key, value)
                d = ParameterDescriptor(description=spec.doc, read_only=True,
                                        additional_constraints=f"{_MECHANISM_NOTE}; accepted: {spec.rule or spec.kind.__name__}")
                if spec.kind is float:  # the schema's rule as a range (standard tools show it)
                    low = 0.0 if spec.rule in ("> 0", ">= 0") else -float("inf")
                    d.floating_point_range = [FloatingPointRange(from_value=low, to_value=float("inf"), step=0.0)]
                self.declare_parameter(key, value, d)
        return mech

    def _force_override(self, name: str, value: Any) -> None:
        """Make the declared value ``value`` whatever the overrides said (in the type declared)."""
        self._parameter_overrides[name] = Parameter(name, value=value)

    # -- parameters -----------------------------------------------------------------
    def _declare_table(self, table: ParameterTable) -> dict[str, Any]:
        """Validate every start-up value (override or default) with the table, then declare it
        with its descriptor; a bad value is a :class:`ConfigError` naming node and parameter."""
        values = {}
        for p in table.params:
            given = self._override(p.name)
            value = table.check(p.name, p.default if given is None else given)
            if given is not None:
                self._force_override(p.name, value)  # e.g. ``rate: 250`` becomes 250.0
            values[p.name] = self.declare_parameter(p.name, p.default, p.descriptor()).value
        table.check_relations(values)
        return values

    def _pre_set(self, parameters: list[Parameter]) -> list[Parameter]:
        """Run-time sets, before rclpy's own checks: integers become floats where a float is
        expected, and a value the table refuses is replaced by the present one, its reason kept
        for :meth:`_on_set` to return (so the caller reads the same message as at start-up)."""
        self._refusals = {}
        table = self.PARAMETERS
        out = []
        for param in parameters:
            if table is None or param.name not in table or table[param.name].read_only:
                out.append(param)
                continue
            value, problem = table[param.name].problem(param.value)
            if problem is not None:
                self._refusals[param.name] = f"{table.where(param.name)} {problem}"
                out.append(Parameter(param.name, value=self.params[param.name]))
            else:
                out.append(Parameter(param.name, value=value))
        return out

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        refusals = [self._refusals[p.name] for p in parameters if p.name in self._refusals]
        self._refusals = {}
        if refusals:
            return SetParametersResult(successful=False, reason="; ".join(refusals))
        table = self.PARAMETERS
        if table is not None:
            proposed = {**self.params, **{p.name: p.value for p in parameters if p.name in table}}
            try:
                table.check_relations(proposed)
                self.check_parameters(proposed)
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _post_set(self, parameters: list[Parameter]) -> None:
        table = self.PARAMETERS
        if table is None:
            return
        changed = {p.name: p.value for p in parameters if p.name in table and p.value != self.params.get(p.name)}
        if not changed:
            return
        self.params.update(changed)
        try:
            self.apply_parameters(changed)
        except Exception as exc:  # noqa: BLE001 - a bug in applying: loud, node alive
            self.internal_error(f"applying {sorted(changed)} failed: {type(exc).__name__}: {exc}", traceback.format_exc())
            return
        text = ", ".join(f"{k}={v!r}" for k, v in changed.items())
        self.get_logger().info(f"parameters applied: {text}")
        self.report("parameters", "OK", f"applied {text}")

    def check_parameters(self, proposed: Mapping[str, Any]) -> None:
        """Node-specific checks of a proposed set of values (raise :class:`ConfigError`)."""

    def apply_parameters(self, changed: Mapping[str, Any]) -> None:
        """Make changed parameters take effect (``self.params`` already holds them)."""

    # -- statuses -------------------------------------------------------------------
    def report(self, status: str, level: str, message: str, values: Mapping[str, Any] | None = None,
               *, always: bool = False) -> None:
        """Set status ``<node name>: <status>``; published if its level or message changed, or
        ``always`` (the answer to an input, even if it repeats the previous one)."""
        s = diagnostic_status(f"{self.get_name()}: {status}", level, message, values)
        prev = self._statuses.get(status)
        self._statuses[status] = s
        if always or prev is None or prev.level != s.level or prev.message != s.message:
            self._outbox.append(s)
            self.reported[(status, level)] += 1
            if level in ("WARN", "ERROR"):
                self._log(status, f"{status}: {message}")
            if not self._flush_due:
                self._flush_due = True
                self._flush_timer.reset()

    def flush_statuses(self) -> None:
        """Publish the statuses reported since the last flush, in one DiagnosticArray. The
        nodes flush at the end of each cycle (kinematics) or publication (driver); otherwise a
        one-shot timer flushes FLUSH_AFTER later, so a burst of bad inputs makes one message,
        not one each."""
        self._flush_due = False
        self._flush_timer.cancel()
        if self._outbox:
            out, self._outbox = self._outbox, []
            self._diag_pub.publish(diagnostic_array(out, self.stamp_ns()))

    def _log(self, status: str, text: str) -> None:
        """A WARN/ERROR status to the log, at most once every ``LOG_PERIOD`` per status (a stream
        of bad inputs must not flood /rosout; /diagnostics has every one). Throttled here rather
        than with the logger's ``throttle_duration_sec``: rclpy's logger inspects the caller's
        frame and source on every call, throttled or not (milliseconds each)."""
        now = time.monotonic()
        last = self._logged.get(status)
        if last is None or now - last >= LOG_PERIOD:
            self._logged[status] = now
            self.get_logger().warning(text)

    def status_level(self, status: str) -> str | None:
        from msgs_py.diagnostics import level_name
        s = self._statuses.get(status)
        return None if s is None else level_name(s.level)

    def internal_error(self, message: str, trace: str = "") -> None:
        """A bug caught in a callback: kept in ``internal_errors`` (the pytest plugin fails the
        test), logged with its traceback, and reported as ``internal`` ERROR."""
        self.internal_errors.append(message)
        self.get_logger().error(message + ("\n" + trace if trace else ""))
        self.report("internal", "ERROR", message, always=True)

    def report_mechanism(self) -> None:
        self.report("mechanism", "OK", f"running {self.mech.name} (id {self.identity})",
                    {"mechanism": self.mech.name, "mechanism_id": self.identity, "source": self.mech.config.source})

    def _republish(self) -> None:
        if self._statuses:
            self._diag_pub.publish(diagnostic_array(list(self._statuses.values()), self.stamp_ns()))


def node_parameters(params: Mapping[str, Any]) -> list[Parameter]:
    """rclpy Parameters from a plain dict (for ``parameter_overrides``)."""
    return [Parameter(k, value=v) for k, v in params.items()]
