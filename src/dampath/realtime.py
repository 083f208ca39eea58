"""The Python process of a real-time loop: the cyclic garbage collector paused.

A tick frees what it allocates by reference counting alone: it makes no reference cycles
(``tests/test_realtime.py``), so the cyclic collector finds nothing in it, and its passes
only land inside ticks (a full pass over a long run's recording took 34 ms, measured on the
demo). :func:`gc_paused` runs a loop with the collector off and everything alive before it
frozen out of any later pass, and collects once after it. ``dampath simulate``, ``dampath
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
    frozen (``gc.freeze``); after it, they are unfrozen, the collector is on again if it
    was, and one collection runs."""
    enabled = gc.isenabled()
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        yield
    finally:
        gc.unfreeze()
        if enabled:
            gc.enable()
        gc.collect()
