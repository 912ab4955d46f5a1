"""The batched number formats the writers use (:func:`planner.post._numbers.fig17_text`,
:func:`fixed_text`) against the per-number formats they replace (:func:`fig17`, :func:`fixed`),
on random numbers, halfway cases (k / 2^n), negative zeros, tiny, huge and non-finite values; and
the Fig. 17 rule itself against hand-written strings."""

import numpy as np

from planner.post._numbers import F4, fig17, fig17_text, fixed, fixed_text


def _values():
    rng = np.random.default_rng(20261225)
    vals = [*rng.uniform(-400, 400, 20000), *rng.normal(0, 1e-4, 5000), *np.round(rng.uniform(-400, 400, 5000), 4),
            *np.round(rng.uniform(-1, 1, 5000), 5), *(k / 2 ** n for n in range(1, 18) for k in range(-200, 200)),
            *(k * s for k in range(0, 300) for s in (1e-4, -1e-4, 1e-3, -1e-2, 0.1, 10.0)),
            0.0, -0.0, 5e-5, -5e-5, 4.99999e-5, -4.99999e-5, 1e20, -1e20, 1e300, float("nan"), float("inf"), float("-inf")]
    return [float(v) for v in vals]


def test_fig17_text_is_fig17_per_number():
    vals = _values()
    got = fig17_text(" ".join(("C1=" + F4 + ";") % v for v in vals)).split(" ")
    assert got == [f"C1={fig17(v)};" for v in vals]


def test_fixed_text_6_is_fixed_per_number():
    vals = _values()
    got = fixed_text("|".join("A1 %.6f," % v for v in vals), 6).split("|")
    assert got == [f"A1 {fixed(v, 6)}," for v in vals]


def test_fig17_text_by_hand():
    # trailing zeros dropped, one decimal kept, no negative zero, half to even on the exact binary value
    nums = [0.0, -0.0, -0.00004, 180.0, -38.533, 0.1227, 44.89821, 0.03125, -0.03125, 0.00015, 10.001, 1000.0, 0.5]
    want = ["0.0", "0.0", "0.0", "180.0", "-38.533", "0.1227", "44.8982", "0.0312", "-0.0312", "0.0001", "10.001",
            "1000.0", "0.5"]
    assert fig17_text(" ".join(F4 % v for v in nums)).split(" ") == want


def test_shortest_is_numpys_positional_format():
    from planner.post._numbers import _shortest_numpy, shortest
    rng = np.random.default_rng(1717)
    bits = rng.integers(0, 2 ** 63, 12000, dtype=np.uint64) | (rng.integers(0, 2, 12000, dtype=np.uint64) << np.uint64(63))
    vals = [*bits.view(np.float64).tolist(), *rng.uniform(-1e4, 1e4, 4000).tolist(), *rng.normal(0, 1e-5, 1000).tolist(),
            *(float(k) for k in range(-300, 300)), *(k / 8 for k in range(-100, 100)), 0.0, -0.0, 1e15, 1e16, 1e17, 1e22,
            2.0 ** 53, 2.0 ** 60, 5e-324, 1e-5, 1e-4, 0.1, 0.3, float("inf"), float("-inf"), float("nan")]
    for trim in ("0", "-", ".", "k"):
        assert [shortest(v, trim) for v in vals] == [_shortest_numpy(v, trim) for v in vals], trim
    assert [shortest(v) for v in (1e-5, 1.5e16, -0.0, 250.0, 0.25)] == ["0.00001", "15000000000000000.0", "0.0", "250.0", "0.25"]
    assert [shortest(v, "-") for v in (1e-5, -0.0, 250.0, 0.25)] == ["0.00001", "0", "250", "0.25"]


def test_fixed_is_the_format_without_negative_zero():
    rng = np.random.default_rng(1718)
    vals = [*rng.integers(0, 2 ** 64 - 1, 20000, dtype=np.uint64).view(np.float64).tolist(),
            *rng.normal(0, 1e-6, 20000).tolist(), 0.0, -0.0, float("nan"), float("inf"), float("-inf")]
    for nd in (0, 1, 6, 9, 12):
        want = [(lambda s: s[1:] if s.startswith("-") and float(s) == 0 else s)(f"{v:.{nd}f}") for v in vals]
        assert [fixed(v, nd) for v in vals] == want
    assert [fixed(v, 6) for v in (-0.0, -1e-7, -5e-7, -6e-7, 2.5)] == ["0.000000", "0.000000", "0.000000", "-0.000001", "2.500000"]


def test_fixed_text_is_fixed_per_number():
    from planner.post._numbers import fixed_text
    vals = _values()
    for nd in (0, 3, 12):
        assert fixed_text("|".join(f"q%.{nd}f]" % v for v in vals), nd).split("|") == [f"q{fixed(v, nd)}]" for v in vals]


def test_fixed_text_padded_is_the_right_aligned_fixed():
    from planner.post._numbers import fixed_text
    vals = _values()
    got = fixed_text("|".join("J1=%14.6f deg" % v for v in vals), 6, padded=True).split("|")
    assert got == [f"J1={fixed(v, 6):>14} deg" for v in vals]
