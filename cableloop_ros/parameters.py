"""The nodes' ROS parameters, each declared from one table row: its default, meaning, unit, range
and whether it can change while the node runs.

The same row validates a value wherever it comes from (a parameter file, ``--ros-args -p``, a
suite's overrides at start-up, or ``set_parameters`` at run time), with the same message; the
row also fills the ``ParameterDescriptor`` (description, unit, ``FloatingPointRange`` /
``IntegerRange``, read-only) that standard tools show. A read-only parameter is fixed when the
node starts; every other one takes effect at once (the node's ``apply_parameters``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Sequence

from cableloop_sim import ConfigError

INF = float("inf")


@dataclass(frozen=True)
class Param:
    """One parameter. ``low``/``high`` bound numbers (inclusive; ``low_open`` makes the lower one
    strict); ``choices`` lists the accepted strings."""

    name: str
    default: Any
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    choices: tuple[str, ...] = ()
    read_only: bool = False

    @property
    def kind(self) -> type:
        return type(self.default)

    def rule(self) -> str:
        """The accepted values in words, e.g. ``> 0 m/s`` or ``one of reject, clamp``."""
        unit = f" {self.unit}" if self.unit else ""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.kind in (int, float):
            lo, hi = self.low, self.high
            if lo is not None and hi is not None and hi < INF:
                return f"{'>' if self.low_open else '>='} {lo:g} and <= {hi:g}{unit}"
            if lo is not None:
                return f"{'>' if self.low_open else '>='} {lo:g}{unit}"
            if hi is not None:
                return f"<= {hi:g}{unit}"
            return f"a finite number{unit}"
        return {bool: "true or false", str: "a string"}.get(self.kind, self.kind.__name__)

    def problem(self, value: Any) -> tuple[Any, str | None]:
        """(the value as the parameter's type, None) or (value, what is wrong with it)."""
        kind = self.kind
        unit = f" ({self.unit})" if self.unit else ""
        if kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return value, f"must be a number{unit}, got {value!r}"
            value = float(value)  # an integer where a float is expected (``rate: 250``) is fine
            if not math.isfinite(value):
                return value, f"must be finite{unit}, got {value!r}"
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                return value, f"must be an integer{unit}, got {value!r}"
        elif kind is bool:
            if not isinstance(value, bool):
                return value, f"must be true or false, got {value!r}"
        elif kind is str:
            if not isinstance(value, str):
                return value, f"must be a string, got {value!r}"
        if self.choices and value not in self.choices:
            return value, f"must be {self.rule()}, got {value!r}"
        if kind in (int, float):
            below = self.low is not None and (value <= self.low if self.low_open else value < self.low)
            above = self.high is not None and value > self.high
            if below or above:
                return value, f"must be {self.rule()}, got {value!r}"
        return value, None

    def descriptor(self) -> Any:
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
        unit = f" [{self.unit}]" if self.unit else ""
        notes = [f"unit: {self.unit}" if self.unit else "", f"accepted: {self.rule()}",
                 "read-only: fixed when the node starts" if self.read_only else "changes take effect at once"]
        d = ParameterDescriptor(name=self.name, description=self.description + unit,
                                additional_constraints="; ".join(n for n in notes if n), read_only=self.read_only)
        if self.kind is float and (self.low is not None or self.high is not None):
            d.floating_point_range = [FloatingPointRange(
                from_value=-INF if self.low is None else float(self.low),
                to_value=INF if self.high is None else float(self.high), step=0.0)]
        elif self.kind is int and (self.low is not None or self.high is not None):
            d.integer_range = [IntegerRange(from_value=int(self.low if self.low is not None else -(2**63)),
                                            to_value=int(self.high if self.high is not None else 2**63 - 1), step=1)]
        return d


Relation = Callable[[Mapping[str, Any]], "str | None"]


@dataclass(frozen=True)
class ParameterTable:
    """A node's parameters, and the rules between them (each returns a problem or None)."""

    node: str
    params: Sequence[Param]
    relations: Sequence[Relation] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        names = [p.name for p in self.params]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.node}: duplicate parameter names in {names}")

    def __getitem__(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    def __contains__(self, name: object) -> bool:
        return any(p.name == name for p in self.params)

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.params]

    @property
    def defaults(self) -> dict[str, Any]:
        return {p.name: p.default for p in self.params}

    def check(self, name: str, value: Any, where: str | None = None) -> Any:
        """The value as its parameter's type; :class:`ConfigError` naming ``where`` (default: the
        node and parameter) if it is not accepted."""
        value, problem = self[name].problem(value)
        if problem is not None:
            raise ConfigError(f"{where or self.where(name)} {problem}")
        return value

    def where(self, name: str) -> str:
        return f"{self.node}: parameter '{name}'"

    def check_relations(self, values: Mapping[str, Any], source: str | None = None) -> None:
        for relation in self.relations:
            problem = relation(values)
            if problem is not None:
                raise ConfigError(f"{source or self.node}: {problem}")


def ordered(low: str, high: str, unit: str = "") -> Relation:
    """A relation: parameter ``low`` must not exceed parameter ``high``."""
    u = f" {unit}" if unit else ""

    def rule(values: Mapping[str, Any]) -> str | None:
        if values[low] > values[high]:
            return f"'{low}' ({values[low]:g}{u}) must not exceed '{high}' ({values[high]:g}{u})"
        return None
    return rule


def known_keys(tables: Iterable[ParameterTable]) -> set[str]:
    return {name for table in tables for name in table.names}


def ros_value(value: Any) -> Any:
    """A config value or override as a ROS parameter value: bools, integers (a seed, a count
    stays an INTEGER parameter), floats and strings as they are; a flat, non-empty list of
    strings, of bools or of numbers (as floats: ``travel=[0, 0.1]``); None for what ROS
    parameters cannot hold (a per-slider ``travel`` is a list of lists; in-process nodes get
    the mechanism itself, so nothing is lost)."""
    if isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, list) and value:
        if all(isinstance(v, str) for v in value) or all(isinstance(v, bool) for v in value):
            return list(value)
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return [float(v) for v in value]
    return None

