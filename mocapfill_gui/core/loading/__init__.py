"""Reading takes in a child process whose time and memory are bounded (``guard``), many small
files per child (``batch``); ``child`` is the process itself and ``protocol`` what both sides
share. The face imports a member when it is first used (``mocapfill_gui.lazy_exports``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mocapfill_gui.lazy_exports import exports

if TYPE_CHECKING:
    from mocapfill_gui.core.loading.batch import LoadCancelled, load_takes
    from mocapfill_gui.core.loading.guard import load_in_child, sweep_stale_folders

EXPORTS = {
    "load_in_child": "mocapfill_gui.core.loading.guard",
    "sweep_stale_folders": "mocapfill_gui.core.loading.guard",
    "LoadCancelled": "mocapfill_gui.core.loading.batch",
    "load_takes": "mocapfill_gui.core.loading.batch",
}
__all__ = ["LoadCancelled", "load_in_child", "load_takes", "sweep_stale_folders"]
__getattr__, __dir__ = exports(__name__, EXPORTS)
