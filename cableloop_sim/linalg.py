"""Small batched linear algebra: Cramer's rule for the 2x2 and 3x3 systems of the thesis
(Eqs. 3.38-3.41 and 4.9 are Cramer's rule), faster than a general batched solve."""
from __future__ import annotations

import numpy as np


def det(M: np.ndarray) -> np.ndarray:
    """Determinant of a batch of 2x2 or 3x3 matrices (N, d, d)."""
    d = M.shape[-1]
    if d == 2:
        return M[:, 0, 0] * M[:, 1, 1] - M[:, 0, 1] * M[:, 1, 0]
    if d == 3:
        return np.einsum("ni,ni->n", M[:, :, 0], np.cross(M[:, :, 1], M[:, :, 2]))
    return np.linalg.det(M)


def solve(M: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x with M x = b for a batch, by Cramer's rule: x_i = det(M with column i := b) / det(M).

    Returns (x, det M); rows with det M = 0 get x = 0 and must be rejected by the caller.
    """
    d = M.shape[-1]
    D = det(M)
    safe = np.where(D != 0, D, 1.0)
    if d == 2:
        x0 = b[:, 0] * M[:, 1, 1] - M[:, 0, 1] * b[:, 1]
        x1 = M[:, 0, 0] * b[:, 1] - b[:, 0] * M[:, 1, 0]
        x = np.stack([x0, x1], axis=1)
    elif d == 3:
        c0, c1, c2 = M[:, :, 0], M[:, :, 1], M[:, :, 2]
        x = np.stack([
            np.einsum("ni,ni->n", b, np.cross(c1, c2)),
            np.einsum("ni,ni->n", c0, np.cross(b, c2)),
            np.einsum("ni,ni->n", c0, np.cross(c1, b)),
        ], axis=1)
    else:
        return np.linalg.solve(M, b[..., None])[..., 0], D
    return np.where((D != 0)[:, None], x / safe[:, None], 0.0), D
