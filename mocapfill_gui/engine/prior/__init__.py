"""The prior fill's databases, as the GUI and the CLI use them: build, save, load, grow, verify,
and resolve what a request names (a database, C3D takes, folders) for a take.

The fill itself runs through ``engine.fill_gaps``; modules here import each other by their full
path, never through this face, which imports a member when it is first used
(``mocapfill_gui.lazy_exports``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mocapfill_gui.lazy_exports import exports

if TYPE_CHECKING:
    from mocapfill_gui.engine.prior.database import (
        MIN_SHARED_FRACTION,
        Mapper,
        MarkerSetMismatch,
        PriorDatabase,
        PriorError,
        Results,
        build_database,
        normalise_file,
        reference_layout,
        usable_labels,
    )
    from mocapfill_gui.engine.prior.resolve import resolve_prior
    from mocapfill_gui.engine.prior.storage import (
        add_to_database,
        check_new_database,
        load_database,
        save_database,
        verify_database,
    )

_DATABASE = "mocapfill_gui.engine.prior.database"
_STORAGE = "mocapfill_gui.engine.prior.storage"
EXPORTS = {
    "PriorDatabase": _DATABASE,
    "PriorError": _DATABASE,
    "MarkerSetMismatch": _DATABASE,
    "MIN_SHARED_FRACTION": _DATABASE,
    "build_database": _DATABASE,
    "reference_layout": _DATABASE,
    "usable_labels": _DATABASE,
    # the batch builds a database from many takes on a cluster, one file per task
    "Mapper": _DATABASE,
    "Results": _DATABASE,
    "normalise_file": _DATABASE,
    "save_database": _STORAGE,
    "load_database": _STORAGE,
    "add_to_database": _STORAGE,
    "check_new_database": _STORAGE,
    "verify_database": _STORAGE,
    "resolve_prior": "mocapfill_gui.engine.prior.resolve",
}
__all__ = sorted(EXPORTS)
__getattr__, __dir__ = exports(__name__, EXPORTS)
