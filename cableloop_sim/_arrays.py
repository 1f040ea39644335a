"""Input checks shared by every public function: shapes, finiteness, batch handling."""
from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InputError


def as_batch(value: Any, width: int, name: str) -> tuple[np.ndarray, bool]:
    """``value`` as a float array of shape (N, width), and whether it was a single row.

    Raises :class:`InputError` naming ``name`` for a wrong shape, a non-number or NaN/inf.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numeric, got {value!r}") from exc
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != width:
        raise InputError(f"{name} must have shape ({width},) or (N, {width}), got {np.shape(value)}")
    if arr.shape[0] == 0:
        raise InputError(f"{name} is empty")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        where = f"[{bad[1]}]" if single else f"[{bad[0]}, {bad[1]}]"
        raise InputError(f"{name}{where} is not finite ({arr[tuple(bad)]!r})")
    return arr, single


def broadcast_rows(value: Any, n: int, width: int, name: str) -> np.ndarray:
    """A (width,) or (N, width) array broadcast to (n, width), checked like :func:`as_batch`."""
    arr, single = as_batch(value, width, name)
    if single or arr.shape[0] == 1:
        return np.broadcast_to(arr[0], (n, width)).copy()
    if arr.shape[0] != n:
        raise InputError(f"{name} has {arr.shape[0]} rows but there are {n} poses")
    return arr


def finite_scalar(value: Any, name: str, minimum: float | None = None) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number, got {value!r}") from exc
    if not np.isfinite(out):
        raise InputError(f"{name} must be finite, got {value!r}")
    if minimum is not None and out < minimum:
        raise InputError(f"{name} must be >= {minimum}, got {out}")
    return out


def unbatch(arr: np.ndarray, single: bool) -> np.ndarray:
    """Drop the leading batch axis of a result computed for a single pose."""
    return arr[0] if single else arr


def require_finite(arr: np.ndarray, what: str) -> np.ndarray:
    """Guard for results: nothing leaves the library as NaN silently."""
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{what} is not finite at this input (singular configuration?)")
    return arr
