"""Per-user folders, as each OS expects them (platformdirs), each movable by an environment
variable for tests and portable installs.

- data: review autosaves of takes whose own folder is read-only (``MOCAPFILL_DATA_DIR``)
- cache: the built-in demo's files (``MOCAPFILL_CACHE_DIR``)
- logs: the rotating log a technician can send with a report (``MOCAPFILL_LOG_DIR``)
"""

from __future__ import annotations

import os
from pathlib import Path

import platformdirs

APP = "mocapfill"


def _dir(env: str, default: str) -> Path:
    value = os.environ.get(env)
    return Path(value) if value else Path(default)


def data_dir() -> Path:
    return _dir("MOCAPFILL_DATA_DIR", platformdirs.user_data_dir(APP, appauthor=False))


def cache_dir() -> Path:
    return _dir("MOCAPFILL_CACHE_DIR", platformdirs.user_cache_dir(APP, appauthor=False))


def log_dir() -> Path:
    return _dir("MOCAPFILL_LOG_DIR", platformdirs.user_log_dir(APP, appauthor=False))
