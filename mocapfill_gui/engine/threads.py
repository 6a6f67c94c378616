"""One BLAS thread while the engine runs: its parallelism is elsewhere.

The fills' linear algebra is many small products (a 240 x 240 covariance, 32-neighbour
alignments), where OpenBLAS threads cost more than they give; the kd-tree queries already
use both cores, and the GUI runs fills beside its own thread. On a 2-core machine with
anything else running, two BLAS threads per call made an SVD 15-35x slower than one
(3-7 s against 0.2 s on a 4000 x 240 sample). The limit is process-wide (threadpoolctl sets
the library's own count), so it is reference-counted: fills running in parallel share it,
and the count is restored when the last one ends.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

from threadpoolctl import threadpool_limits

_lock = threading.Lock()
_users = 0
_limit: threadpool_limits | None = None


@contextmanager
def single_blas_thread() -> Iterator[None]:
    global _users, _limit
    with _lock:
        if _users == 0:
            _limit = threadpool_limits(limits=1, user_api="blas")
        _users += 1
    try:
        yield
    finally:
        with _lock:
            _users -= 1
            if _users == 0 and _limit is not None:
                _limit.restore_original_limits()
                _limit = None


def active() -> bool:
    """True while some fill holds the limit (for tests)."""
    with _lock:
        return _users > 0
