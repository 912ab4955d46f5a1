"""Fixed-point JSON numbers (planner/outputs/fixed_json.py): valid JSON, within 1e-15 of the
values, no negative zero, integers exact."""

import json

import numpy as np

from planner.outputs.fixed_json import fixed_field, int_field


def test_fixed_point_numbers_are_json_within_1e_15():
    rng = np.random.default_rng(7)
    x = np.concatenate([rng.normal(size=5000) * 10.0 ** rng.uniform(-20, 4, 5000),
                        [0.0, -0.0, 1.0, -1.0, 0.9999999999999999, -0.9999999999999999, 1e-300, -4e-16, 9999.5]])
    text = [bytes(r).decode() for r in fixed_field(x)]
    assert all("-0.000000000000000" not in s for s in text)
    got = np.array(json.loads("[" + ",".join(text) + "]"))
    np.testing.assert_allclose(got, x, rtol=0, atol=1e-15)
    n = np.array([0, 7, 10, 999_999_999, 12345, 1_767_225_600])
    assert json.loads("[" + ",".join(bytes(r).decode() for r in int_field(n.astype(float))) + "]") == n.tolist()


def test_digits_are_pythons_zero_padded_text():
    """The word-table digits against Python's own formatting, at every width 1..19."""
    from planner.outputs.fixed_json import _digits
    rng = np.random.default_rng(11)
    for width in range(1, 20):
        v = np.concatenate([rng.integers(0, 10 ** min(width, 18), 2000, dtype=np.int64),
                            [0, 10 ** min(width, 18) - 1, 9999, 10_000, 99_999_999]]) % (10 ** min(width, 18))
        got = [bytes(r).decode() for r in _digits(v, width)]
        assert got == [f"{int(x):0{width}d}"[-width:] for x in v]


def _edge_columns(rng, M):
    """Columns of every kind the log holds, and the edges: signs, carries, zeros, wide integers."""
    edge = np.array([0.0, -0.0, 1.0, -1.0, 0.9999999999999999, -0.9999999999999999, 4e-16, -4e-16, 9999.5,
                     -123456.25, 1e-300, 2.0 ** 52])
    cols = [rng.normal(size=M) * 10.0 ** rng.uniform(-20, 6, M), rng.uniform(-1, 1, M),
            np.resize(edge, M), -np.abs(rng.normal(size=M)) * 1e-3, np.full(M, 7.0)]
    return cols


def test_one_pass_render_is_the_column_by_column_render_byte_for_byte():
    """Layout.render (every column in one numpy pass) against render_by_column (fixed_field and
    int_field one column at a time), on random layouts, block sizes and values."""
    from planner.outputs.fixed_json import Layout, slots
    rng = np.random.default_rng(5)
    for trial in range(40):
        M = int(rng.choice([1, 2, 7, 100, 1024]))
        cols = _edge_columns(rng, M)
        K = int(rng.integers(1, 30))
        fl = [cols[int(rng.integers(len(cols)))][rng.permutation(M)] for _ in range(K)]
        ints = [rng.integers(0, 10 ** int(rng.integers(1, 12)), M).astype(float) * rng.choice([-1, 1], M)
                for _ in range(3)]
        values = np.column_stack(ints + fl)
        skel = {"stamp": {"sec": slots(0, 1, "i")[0], "nsec": slots(1, 1, "i")[0]}, "n": slots(2, 1, "i"),
                "v": slots(3, K), "again": slots(3 + K // 2, 2)[: 1 + (K > 1)] if K > 1 else [], "name": "x\"y"}
        lay = Layout(skel)
        a, b = lay.render(values), lay.render_by_column(values)
        assert a.shape == b.shape and np.array_equal(a, b), trial
        msgs = [json.loads(bytes(r)) for r in a[:3]]
        np.testing.assert_allclose([m["v"] for m in msgs], values[:3, 3:], rtol=0, atol=1e-15)


def test_one_pass_render_refuses_what_fixed_field_refuses():
    from planner.outputs.fixed_json import Layout, slots
    lay = Layout({"v": slots(0, 2)})
    for bad in (np.inf, np.nan, 2.0 ** 53):
        values = np.array([[0.5, bad]])
        for render in (lay.render, lay.render_by_column):
            try:
                render(values)
            except ValueError as exc:
                assert "too large (or not finite)" in str(exc)
            else:
                raise AssertionError(f"{bad} accepted")
