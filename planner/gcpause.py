"""Python's cyclic garbage collector held off for one call (:func:`collector_paused`).

A plan allocates hundreds of thousands of container objects (the job's models, the selection's
rungs, the time law's segments) and frees almost all of them by reference counting; the
collector, triggered by allocation counts alone, meanwhile walks everything alive: a 10,000-
waypoint ``plan()`` spent 13-15% of its time in it, most in one full collection that walked the
job's 100,000 tracked objects (issue 17's notes, measured with ``gc.callbacks``). Holding it off
for a bounded piece of work is the field's habit for exactly this (Mercurial's ``util.nogc``:
"disable GC while building complex (huge) containers"). A plan leaves little cyclic garbage
(none for a point-to-point plan, ~20 objects for a smooth one: counted with ``gc.collect()``
after five plans with the collector off), which the next collections find as usual.

The way back. Re-enabling the collector starts with a young collection over what generation 0
holds: everything the block made and kept. After a library ``plan()`` that is the plan itself
(1.0-1.3 ms after a 10,000-waypoint one: measured), and the default way back is plain
``gc.enable()``. A block that *imports* (``sixr plan``: numpy, pydantic, the job's models) keeps
far more, for the process's life (27-38 ms of that collection after a cold plan of the paper
job). ``untraversed=True`` then moves every tracked object into the oldest generation instead,
unvisited (:func:`gc.freeze` then :func:`gc.unfreeze`: two list splices), as if it had survived
the collections it skipped. The price: cyclic garbage moved there waits for a full collection,
which a loop that does little else between such blocks may not set off for a long time; so it
is for one-off blocks, not for a call a caller repeats. It is skipped when the caller has frozen
objects itself (``gc.get_freeze_count() > 0``), which unfreeze would hand back too. A caller
that turned the collector off keeps it off, and nothing is done then.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator


@contextlib.contextmanager
def collector_paused(*, untraversed: bool = False) -> Iterator[None]:
    """No cyclic garbage collection inside the ``with`` block (or the decorated call); the
    collector on again after it if it was on, with the block's objects moved into the oldest
    generation unvisited when ``untraversed`` (module docstring: for one-off blocks)."""
    if not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        if untraversed and gc.get_freeze_count() == 0:
            gc.freeze()
            gc.unfreeze()
        gc.enable()
