"""A bounded cache of values built on demand, safe when the GUI runs fills in parallel.

Neighbour indexes, prior databases read from paths and rigidity tables are expensive to
build and shared across fills. Two fills asking for the same key wait for one build; fills
asking for different keys build in parallel; a build that fails or is cancelled stores
nothing, and one of the callers that waited for it builds again. A caller waiting for
another's build hears its own Cancel: it stops waiting, and the build goes on for the others.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

from mocapfill_gui.engine.api import Cancelled

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")
CANCEL_POLL_S = 0.05  # how often a waiting caller asks its cancel()


class _Build:
    """A build in progress; ``done`` is set when it stored its value or gave up."""

    __slots__ = ("done",)

    def __init__(self) -> None:
        self.done = threading.Event()


class BuildCache(Generic[K, V]):
    """LRU bounded by item count and/or by a total ``weight`` (e.g. tree rows); the newest
    item is always kept, however heavy."""

    def __init__(
        self, max_items: int | None = None, max_weight: int | None = None, weight: Callable[[V], int] | None = None
    ):
        self.max_items = max_items
        self.max_weight = max_weight
        self._weight = weight or (lambda _v: 1)
        self._items: OrderedDict[K, V] = OrderedDict()
        self._lock = threading.Lock()
        self._building: dict[K, _Build] = {}
        self.hits = 0
        self.misses = 0

    def get(self, key: K, build: Callable[[], V], cancel: Callable[[], bool] | None = None) -> V:
        """The value of ``key``, built by ``build()`` when no one has it or is building it.

        The value is stored and the key's build given up in one locked step, so a caller never
        finds neither (and builds the key twice). ``cancel()`` is asked while waiting for
        another caller's build: ``Cancelled`` then, leaving that build to finish."""
        while True:
            with self._lock:
                if key in self._items:
                    self._items.move_to_end(key)
                    self.hits += 1
                    return self._items[key]
                running = self._building.get(key)
                if running is None:
                    running = self._building[key] = _Build()
                    self.misses += 1
                    break
            _wait(running, cancel)  # then look again: its value, or the key is free to build
        try:
            value = build()
        except BaseException:
            with self._lock:
                del self._building[key]
            running.done.set()
            raise
        with self._lock:
            self._items[key] = value
            self._evict()
            del self._building[key]
        running.done.set()
        return value

    def _evict(self) -> None:
        while len(self._items) > 1:
            over_count = self.max_items is not None and len(self._items) > self.max_items
            over_weight = self.max_weight is not None and sum(map(self._weight, self._items.values())) > self.max_weight
            if not (over_count or over_weight):
                break
            self._items.popitem(last=False)

    def __contains__(self, key: object) -> bool:
        with self._lock:
            return key in self._items

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)

    def clear(self) -> None:
        with self._lock:
            self._items.clear()


def _wait(running: _Build, cancel: Callable[[], bool] | None) -> None:
    if cancel is None:
        running.done.wait()
        return
    while not running.done.wait(CANCEL_POLL_S):
        if cancel():
            raise Cancelled()
