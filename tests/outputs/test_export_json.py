"""plan.json's layout (planner/outputs/export.json_lines): the same data as the standard
library's indenting encoder (json.dumps(..., indent=2), the reference) for any nesting of dicts,
lists, tuples, strings, numbers, booleans and None, numpy scalars and non-finite floats treated
alike; each item of a list of containers on a line of its own."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.outputs.export import _nan_to_none, json_lines


def reference(obj) -> str:
    return json.dumps(obj, indent=2, allow_nan=False, default=_nan_to_none)


keys = st.one_of(st.text(max_size=8), st.integers(-5, 5), st.booleans(), st.none(),
                 st.floats(allow_nan=False, allow_infinity=False, width=32))
leaves = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20),
                   st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=12))
trees = st.recursive(leaves, lambda kids: st.one_of(st.lists(kids, max_size=5), st.tuples(kids, kids),
                                                     st.dictionaries(keys, kids, max_size=5)), max_leaves=40)


@settings(max_examples=400, deadline=None)
@given(trees)
def test_the_same_data_as_the_indenting_encoder(obj):
    text = json_lines(obj)
    assert json.loads(text) == json.loads(reference(obj))
    for line in text.splitlines():
        assert line == line.rstrip()          # no trailing blanks


def test_numpy_scalars_and_non_finite_floats_as_the_reference():
    obj = {"a": np.float64(1.5), "b": [np.int64(3), {"c": np.float32(0.25)}], "d": (1, 2)}
    assert json.loads(json_lines(obj)) == json.loads(reference(obj)) == {"a": 1.5, "b": [3, {"c": 0.25}], "d": [1, 2]}
    for bad in ({"x": math.nan}, [1.0, [math.inf]], {"y": {"z": -math.inf}}):
        with pytest.raises(ValueError):
            reference(bad)
        with pytest.raises(ValueError):
            json_lines(bad)
    with pytest.raises(TypeError, match="not JSON serialisable: object"):
        json_lines({"o": object()})


def test_the_layout_a_container_of_a_list_a_line():
    obj = {"name": "j", "empty": {}, "none": [], "nums": [1, 2.5, 3],
           "waypoints": [{"i": 0, "q": [1.0, 2.0]}, {"i": 1, "q": [3.0, 4.0]}], "mixed": [1, [2, 3]]}
    assert json_lines(obj) == (
        '{\n'
        '  "name": "j",\n'
        '  "empty": {},\n'
        '  "none": [],\n'
        '  "nums": [1, 2.5, 3],\n'
        '  "waypoints": [\n'
        '    {"i": 0, "q": [1.0, 2.0]},\n'
        '    {"i": 1, "q": [3.0, 4.0]}\n'
        '  ],\n'
        '  "mixed": [\n'
        '    1,\n'
        '    [2, 3]\n'
        '  ]\n'
        '}')


def test_plan_json_of_the_paper_plan_is_the_reference_data(paper_plan_for_json, monkeypatch):
    from planner.outputs import export
    text = export.plan_json(paper_plan_for_json)
    d = json.loads(text)
    monkeypatch.setattr(export, "json_lines", reference)          # the same plan through the indenting encoder
    assert d == json.loads(export.plan_json(paper_plan_for_json))
    assert len(d["selection"]["waypoints"]) == len(paper_plan_for_json.selection.job.waypoints)
    # every waypoint and move row on one line of its own
    lines = text.splitlines()
    assert sum(1 for ln in lines if ln.lstrip().startswith('{"') and '"time_s"' in ln) == len(d["selection"]["waypoints"])


@pytest.fixture(scope="module")
def paper_plan_for_json():
    from conftest import ROOT
    from planner.job import load_job
    from planner.pipeline import plan
    return plan(load_job(str(ROOT / "experiments" / "jobs" / "paper_box.toml")))
