"""``kinematics.variants.expand_variants`` (issue 17: computed joint by joint) against a brute
force written from its docstring: for each row to expand, every ``q_j + 2 pi m`` for ``m`` from
``ceil((lo_j - q_j) / 2 pi)`` to ``floor((hi_j - q_j) / 2 pi)`` (the limits widened by
LIMIT_TOL_RAD), enumerated with itertools.product (the last joint's ``m`` changing fastest), bit for bit (the same one rounding of
``q_j + 2 pi m`` per joint) and the same row indices, in order.

Rows are drawn to reach every case: joints with one choice, two or three (robots with 540-720 deg
of travel), a joint value within 1e-13 of a limit (``ceil`` / ``floor`` exactly at an integer),
rows outside the limits (no variant), rows not asked for, no row at all.
"""

from __future__ import annotations

import math
from itertools import product

import numpy as np
import pytest

from conftest import load
from kinematics.tolerances import LIMIT_TOL_RAD
from kinematics.variants import TWO_PI, expand_variants


def brute(chain, q, ok):
    lo = chain.lower - LIMIT_TOL_RAD
    hi = chain.upper + LIMIT_TOL_RAD
    rows, out = [], []
    for p in np.flatnonzero(ok):
        per = []
        for j in range(6):
            x = float(q[p, j])
            # the docstring's range of m, in Python floats (the same IEEE operations)
            ms = range(math.ceil((float(lo[j]) - x) / TWO_PI), math.floor((float(hi[j]) - x) / TWO_PI) + 1)
            per.append([x + TWO_PI * float(m) for m in ms])
        for v in product(*per):
            rows.append(int(p))
            out.append(v)
    return np.array(rows, dtype=np.int64), np.array(out, dtype=float).reshape(-1, 6)


def random_rows(chain, P, rng):
    lo, hi = chain.lower, chain.upper
    q = rng.uniform(lo - 0.3, hi + 0.3, (P, 6))            # some outside the limits: no variant
    near = rng.random((P, 6)) < 0.05                       # a few exactly at a limit, or 1e-13 beyond
    edge = np.where(rng.random((P, 6)) < 0.5, lo - LIMIT_TOL_RAD, hi + LIMIT_TOL_RAD)
    q[near] = (edge + rng.choice([0.0, 1e-13, -1e-13], (P, 6)))[near]
    return q


@pytest.mark.parametrize("name", ["lai6r", "ur5e", "kuka_kr6_r700_sixx", "abb_irb1200"])
def test_expand_variants_equals_the_brute_force(name):
    chain = load(name).chain
    rng = np.random.default_rng(sum(map(ord, name)))
    for P in (0, 1, 7, 400):
        q = random_rows(chain, P, rng)
        for ok in (np.ones(P, dtype=bool), rng.random(P) < 0.6, np.zeros(P, dtype=bool)):
            rows, qs = expand_variants(chain, q, ok)
            want_rows, want = brute(chain, q, ok)
            assert rows.dtype == np.int64 and qs.shape == (len(rows), 6)
            np.testing.assert_array_equal(rows, want_rows)
            np.testing.assert_array_equal(qs, want)


def test_expand_variants_of_rows_in_the_limits_have_one_or_more_each():
    """Rows inside the limits (IK's wrapped values) all expand, wide joints several times: the
    count per row is the product of each joint's choices (here for lai6r: J1 and J6 span 720 deg)."""
    chain = load("lai6r").chain
    q = np.random.default_rng(2).uniform(np.maximum(chain.lower, -math.pi), np.minimum(chain.upper, math.pi), (300, 6))
    rows, qs = expand_variants(chain, q, np.ones(len(q), dtype=bool))
    counts = np.bincount(rows, minlength=len(q))
    assert (counts >= 1).all() and counts.max() >= 4
    np.testing.assert_array_equal(rows, brute(chain, q, np.ones(len(q), dtype=bool))[0])
