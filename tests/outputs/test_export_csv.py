"""The trajectory CSV's rows (planner/outputs/export.py csv_rows) are numpy's savetxt text with
fmt="%.10g", byte for byte, on random data and the edges (signed zero, tiny and huge numbers,
integers, non-finite values)."""

import io

import numpy as np

from planner.outputs.export import csv_rows


def _savetxt(data):
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", fmt="%.10g")
    return buf.getvalue()


def test_csv_rows_are_savetxts_text():
    rng = np.random.default_rng(3)
    edge = np.array([0.0, -0.0, 1e-300, -1e300, 123456789012.0, 0.1, 2.5, -7.0, 1e16, np.nan, np.inf, -np.inf])
    for shape in ((1, 1), (1, 23), (7, 3), (1999, 23), (50, 12)):
        data = rng.normal(size=shape) * 10.0 ** rng.uniform(-12, 12, shape)
        data.ravel()[: min(data.size, edge.size)] = edge[: min(data.size, edge.size)]
        assert csv_rows(data) == _savetxt(data), shape
    assert csv_rows(np.zeros((0, 23))) == _savetxt(np.zeros((0, 23)))
