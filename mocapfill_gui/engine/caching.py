"""A bounded cache of values built on demand, safe when the GUI runs fills in parallel.

Neighbour indexes, prior databases read from paths and rigidity tables are expensive to
build and shared across fills. Two fills asking for the same key wait for one build; fills
asking for different keys build in parallel; a build that fails or is cancelled stores
nothing, and the next caller builds again.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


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
        self._building: dict[K, threading.Lock] = {}
        self.hits = 0
        self.misses = 0

    def get(self, key: K, build: Callable[[], V]) -> V:
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                self.hits += 1
                return self._items[key]
            gate = self._building.setdefault(key, threading.Lock())
        with gate:
            with self._lock:
                if key in self._items:  # built by the fill we waited for
                    self.hits += 1
                    return self._items[key]
                self.misses += 1
            try:
                value = build()
            finally:
                with self._lock:
                    self._building.pop(key, None)
            with self._lock:
                self._items[key] = value
                self._evict()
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
