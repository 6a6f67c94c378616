"""A rotating log file per program in the user's log folder, so a failure a technician
reports can be diagnosed afterwards; ``verbose`` also writes debug lines to stderr.

Modules log through ``logging.getLogger(__name__)``; only the front ends call ``setup``.
A log folder that cannot be written never stops the program: it then logs nowhere.
"""

from __future__ import annotations

import logging
import logging.handlers
import sys
from pathlib import Path

from mocapfill_gui.core.paths import log_dir

ROOT = "mocapfill_gui"
FORMAT = "%(asctime)s %(process)d %(threadName)s %(levelname)s %(name)s: %(message)s"
MAX_BYTES = 2 * 2**20
BACKUPS = 3


def setup(program: str, verbose: bool = False) -> Path | None:
    """Log to ``<log dir>/<program>.log`` (INFO, DEBUG when verbose); returns its path or None."""
    root = logging.getLogger(ROOT)
    root.setLevel(logging.DEBUG)
    for h in list(root.handlers):  # a second setup (tests, a restarted window) replaces the first
        if getattr(h, "_mocapfill", False):
            root.removeHandler(h)
            h.close()
    path: Path | None = log_dir() / f"{program}.log"
    try:
        assert path is not None
        path.parent.mkdir(parents=True, exist_ok=True)
        handler: logging.Handler = logging.handlers.RotatingFileHandler(
            path, maxBytes=MAX_BYTES, backupCount=BACKUPS, encoding="utf-8", delay=True
        )
        handler.setLevel(logging.DEBUG if verbose else logging.INFO)
        handler.setFormatter(logging.Formatter(FORMAT))
        handler._mocapfill = True  # type: ignore[attr-defined]
        root.addHandler(handler)
    except OSError:
        path = None
    if verbose:
        err = logging.StreamHandler(sys.stderr)
        err.setLevel(logging.DEBUG)
        err.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
        err._mocapfill = True  # type: ignore[attr-defined]
        root.addHandler(err)
    return path
