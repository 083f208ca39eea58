"""The Python process of a real-time loop: the cyclic garbage collector paused.

A tick frees what it allocates by reference counting alone: it makes no reference cycles
(``tests/test_realtime.py``), so the cyclic collector finds nothing in it, and its passes
only land inside ticks (a full pass over a long run's recording took 34 ms, measured on the
demo). :func:`gc_paused` runs a loop with the collector off and everything alive before it
frozen out of any pass, and collects once after it, before unfreezing: that pass looks at
the loop's own objects only, so that a planner running thousands of short loops in a large
heap does not traverse the whole heap for each (two full passes per loop took a tenth of
a plan's time). ``dampath simulate``, ``dampath
serve`` and ``dampath bench`` run their loops in it; a controller embedding the library
should do the same (``docs/qp.md``, "Timing").
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """The block runs with the cyclic collector off and the objects alive at its start
    frozen (``gc.freeze``); after it, one collection of what the block made runs, the
    frozen objects are unfrozen and the collector is on again if it was."""
    enabled = gc.isenabled()
    gc.freeze()
    gc.disable()
    try:
        yield
    finally:
        gc.collect()  # the frozen objects are not traversed
        gc.unfreeze()
        if enabled:
            gc.enable()
