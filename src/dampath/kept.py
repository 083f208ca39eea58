"""Values made once per object and kept while it is among the last used: coal's twin of a
scene solid, the pairs a held payload is not watched against (a planner builds hundreds of
candidate jobs from the same plant and payloads)."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Generic, TypeVar

V = TypeVar("V")


class KeptByIdentity(Generic[V]):
    """``make(*objects)``, made once per tuple of objects (by identity, not equality: numpy
    arrays have none) while it is among the last ``size`` used. Each entry keeps its
    objects alive, so that no other object takes their ``id`` while it is kept. Safe to
    call from several threads (one lock; ``make`` runs outside it)."""

    def __init__(self, make: Callable[..., V], size: int) -> None:
        self.make, self.size = make, size
        self._kept: OrderedDict[tuple[int, ...], tuple[tuple[object, ...], V]] = OrderedDict()
        self._lock = threading.Lock()

    def __call__(self, *objects: object) -> V:
        key = tuple(id(o) for o in objects)
        with self._lock:
            kept = self._kept.get(key)
            if kept is not None and all(a is b for a, b in zip(kept[0], objects, strict=True)):
                self._kept.move_to_end(key)
                return kept[1]
        value = self.make(*objects)
        with self._lock:
            self._kept[key] = (objects, value)
            while len(self._kept) > self.size:
                self._kept.popitem(last=False)
        return value
