"""Small vector arithmetic of the configuration-data definitions (:mod:`planner.post.abb.config`,
:mod:`planner.post.fanuc.config`), without numpy's per-call overhead for 3-vectors."""

from __future__ import annotations

import numpy as np


def cross3(a, b) -> np.ndarray:
    """``numpy.cross(a, b)`` of two 3-vectors, bit for bit (each component one product minus
    another, rounded as numpy rounds them: tests/post/test_post_configurations_batched.py), some
    twenty times faster."""
    a0, a1, a2 = a.tolist() if isinstance(a, np.ndarray) else a
    b0, b1, b2 = b.tolist() if isinstance(b, np.ndarray) else b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
