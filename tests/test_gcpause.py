"""planner.gcpause.collector_paused: no cyclic GC inside, the collector as it was after (with
``untraversed``, the block's objects in the oldest generation unvisited), nothing leaked;
plan() runs inside it."""

import gc
import weakref

import pytest

from planner.gcpause import collector_paused


class _Node:
    pass


@pytest.fixture
def collector_on():
    was = gc.isenabled()
    gc.enable()
    yield
    (gc.enable if was else gc.disable)()


def _cycle():
    a, b = _Node(), _Node()
    a.other, b.other = b, a
    return weakref.ref(a)


def test_untraversed_moves_the_blocks_objects_to_the_oldest_generation(collector_on):
    seen = []
    with collector_paused(untraversed=True):
        seen.append(gc.isenabled())
        junk = [[i] for i in range(20000)]      # far past generation 0's threshold of 700
        seen.append(gc.get_count()[0] > 700)    # nothing collected them
    oldest = {id(o) for o in gc.get_objects(generation=2)}
    assert id(junk) in oldest and id(junk[0]) in oldest     # moved there untraversed, not left young
    assert seen == [False, True]
    assert gc.isenabled()
    assert gc.get_freeze_count() == 0           # and nothing stays frozen
    assert all(gc.is_tracked(x) for x in junk[:10])


def test_by_default_the_way_back_is_plain_enable(collector_on):
    with collector_paused():
        assert not gc.isenabled()
        junk = [[i] for i in range(20000)]
    oldest = {id(o) for o in gc.get_objects(generation=2)}
    assert gc.isenabled() and id(junk[0]) not in oldest and gc.get_freeze_count() == 0


@pytest.mark.parametrize("untraversed", [False, True])
def test_the_cyclic_garbage_made_inside_is_collected_later(collector_on, untraversed):
    with collector_paused(untraversed=untraversed):
        ref = _cycle()
        assert ref() is not None                # not collected inside
    gc.collect()
    assert ref() is None


def test_a_caller_that_turned_the_collector_off_keeps_it_off_and_untouched():
    was = gc.isenabled()
    gc.disable()
    try:
        before = gc.get_count()[0]
        with collector_paused(untraversed=True):
            assert not gc.isenabled()
            junk = [[i] for i in range(1000)]
        assert not gc.isenabled()
        assert gc.get_count()[0] >= before + 900        # no freeze and unfreeze: left young
        del junk
    finally:
        (gc.enable if was else gc.disable)()


def test_a_callers_frozen_objects_stay_frozen(collector_on):
    keep = [[i] for i in range(100)]
    gc.freeze()
    try:
        frozen = gc.get_freeze_count()
        with collector_paused(untraversed=True):
            junk = [[i] for i in range(5000)]
        assert gc.isenabled()
        assert frozen <= gc.get_freeze_count() <= frozen + 10   # not handed back, none of the block's added
        del junk, keep
    finally:
        gc.unfreeze()


def test_an_error_inside_gives_the_collector_back_and_propagates(collector_on):
    with pytest.raises(KeyError, match="inside"):
        with collector_paused(untraversed=True):
            raise KeyError("inside")
    assert gc.isenabled() and gc.get_freeze_count() == 0


def test_nested_pauses_restore_once_at_the_outermost(collector_on):
    with collector_paused():
        with collector_paused():
            pass
        assert not gc.isenabled()
    assert gc.isenabled()


def test_plan_runs_without_the_collector_and_gives_it_back(collector_on, monkeypatch):
    import planner.pipeline as P
    from planner.job import load_job
    from conftest import ROOT
    seen = []
    orig = P.select

    def spy(*a, **k):
        seen.append(gc.isenabled())
        return orig(*a, **k)
    monkeypatch.setattr(P, "select", spy)
    p = P.plan(load_job(str(ROOT / "experiments" / "jobs" / "paper_box.toml")))
    assert seen == [False] and gc.isenabled() and len(p.trajectory.t) > 100
