"""Errors raised by msgs_py, members of the project's one exception family."""
from __future__ import annotations

from cableloop_sim.errors import InputError


class MessageError(InputError):
    """A message, array, topic or type name does not fit the contract (the text names it)."""


class TypeDefinitionError(MessageError):
    """A message type is unknown, or its .msg / type-description file cannot be found or read."""
