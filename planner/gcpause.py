"""Python's cyclic garbage collector held off for one call (:func:`collector_paused`).

A plan allocates hundreds of thousands of container objects (the job's models, the selection's
rungs, the time law's segments) and frees almost all of them by reference counting; the
collector, triggered by allocation counts alone, meanwhile walks everything alive: a 10,000-
waypoint ``plan()`` spent 13-15% of its time in it, most in one full collection that walked the
job's 100,000 tracked objects (issue 17's notes, measured with ``gc.callbacks``). Holding it off
for a bounded piece of work is the field's habit for exactly this (Mercurial's ``util.nogc``:
"disable GC while building complex (huge) containers"); what differs here is the way back.

Re-enabling the collector after such a call would start with a young collection over
everything the call made, since generation 0 still holds all of it (27-38 ms after a cold
``sixr plan`` of the paper job). :func:`gc.freeze` then :func:`gc.unfreeze` move every tracked
object into the oldest generation instead, untraversed (two list splices), as if it had
survived the collections it skipped; the next full collection sees it as usual. That is done
only when the caller has frozen nothing itself (``gc.get_freeze_count() == 0``): unfreeze would
hand the caller's frozen objects back to the collector too. A caller that turned the collector
off keeps it off; the call changes nothing then.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """No cyclic garbage collection inside the ``with`` block (or the decorated call); the
    collector as it was after it, its objects in the oldest generation (module docstring)."""
    if not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        if gc.get_freeze_count() == 0:
            gc.freeze()
            gc.unfreeze()
        gc.enable()
