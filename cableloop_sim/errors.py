"""One exception family for the whole project (contract section 2).

Every message names the bad value, key or file, so that a user can fix the input
without reading the source.
"""
from __future__ import annotations


class CableloopError(Exception):
    """Base of every error raised on purpose by cableloop."""


class ConfigError(CableloopError, ValueError):
    """A mechanism or parameter file is missing, malformed, or non-physical."""


class InputError(CableloopError, ValueError):
    """A pose, force, shape or name passed to the API is not acceptable (NaN, wrong shape...)."""


class WorkspaceError(InputError):
    """A pose lies outside the footprint of the mechanism (or on a pulley)."""


class NotApplicableError(CableloopError, TypeError):
    """The mechanism has no such concept (e.g. springs of a spool mechanism)."""


class SolverError(CableloopError, RuntimeError):
    """A numerical procedure did not converge or has no solution."""


class BagError(CableloopError, OSError):
    """A bag is missing, truncated, not MCAP, or carries an unknown schema."""
