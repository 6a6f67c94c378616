"""Application settings: each one's key, type and default defined once, in a versioned file.

The file is an INI where each OS keeps such files (QStandardPaths: Linux
``~/.config/mocapfill/mocapfill/``, macOS ``~/Library/Preferences/mocapfill/mocapfill/``,
Windows ``%LOCALAPPDATA%\\mocapfill\\mocapfill\\``); ``MOCAPFILL_CONFIG_DIR`` moves it (tests,
portable use). An INI file gives back strings ("true", "12.5") and a one-item list as a plain
string, so every ``Setting`` parses what it reads; a value that does not parse is its default.

``settings/version`` says which layout a file has; opening an older file runs the migrations
from its version up (``MIGRATIONS``, one function per step), so nothing saved by an earlier
release is misread. A file written by a newer release is read as it is, never migrated down.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, TypeVar

from PySide6 import QtCore

from mocapfill_gui.engine import FillOptions
from mocapfill_gui.review import provenance

log = logging.getLogger(__name__)
T = TypeVar("T")
MAX_RECENT = 8
VERSION_KEY = "settings/version"


# -- reading what an INI file gives back -----------------------------------------------------
def as_bool(v: object) -> bool:
    if isinstance(v, bool):
        return v
    text = str(v).strip().lower()
    if text in ("true", "1", "yes", "on"):
        return True
    if text in ("false", "0", "no", "off"):
        return False
    raise ValueError(f"not a yes/no value: {v!r}")


def as_int(v: object) -> int:
    return int(str(v).strip())


def as_float(v: object) -> float:
    return float(str(v).strip())


def as_str(v: object) -> str:
    return str(v)


def as_names(v: object) -> list[str]:
    """A list of texts (paths, column names); one item comes back from INI as a plain string."""
    items = [v] if isinstance(v, str) else list(v) if isinstance(v, list | tuple) else None
    if items is None:
        raise ValueError(f"not a list: {v!r}")
    return [str(p) for p in items if p]


def as_bytes(v: object) -> QtCore.QByteArray:
    if isinstance(v, QtCore.QByteArray):
        return v
    if isinstance(v, bytes):
        return QtCore.QByteArray(v)
    raise ValueError(f"not saved window state: {type(v).__name__}")


def as_records(v: object) -> list[dict[str, Any]]:
    """JSON text holding a list of objects (kept as text: INI has no nested values)."""
    items = json.loads(str(v)) if v else []
    if not isinstance(items, list):
        raise ValueError("not a list")
    return [e for e in items if isinstance(e, dict)]


@dataclass(frozen=True)
class Setting(Generic[T]):
    key: str
    default: T
    parse: Callable[[object], T]
    dump: Callable[[T], object] = lambda v: v  # as QSettings stores it


# -- every setting -----------------------------------------------------------------------------
_OPTIONS = FillOptions()
WEIGHT_NAMES = tuple(f for f, _ in provenance.WEIGHTS)  # FillOptions fields, one weight control each

# the window's layout, kept per screen size ("1600x1000"): a laptop's and a monitor's do not mix
LAYOUT_GROUP = "layout"
LAYOUT_PARTS = {
    "geometry": "the window's place and size",
    "docks": "docks and toolbar",
    "split": "the timeline over the bottom row",
    "bottom": "the 3-D view beside the curves",
    "side": "the 3-D view beside its neighbour poses",
}


def layout_setting(screen: str, part: str) -> Setting[QtCore.QByteArray | None]:
    """One part of the layout saved for screens of size ``screen``."""
    if part not in LAYOUT_PARTS:
        raise KeyError(part)
    return Setting[QtCore.QByteArray | None](f"{LAYOUT_GROUP}/{screen}/{part}", None, as_bytes)


FOLLOW = Setting("view/follow", True, as_bool)  # the 3-D camera follows the actor
LOCAL_TESTS = Setting("view/local_tests", False, as_bool)  # the local tests on the curves (T)
NEIGHBOURS = Setting("view/neighbours", "overlay", as_str)  # overlay, side or off
TRAIL = Setting("view/trail", True, as_bool)
TRAIL_ALL = Setting("view/trail_all", False, as_bool)  # every selected marker's trail, not only the one under review
BONE_TOLERANCE = Setting("view/bone_tolerance", 0.10, as_float)  # a filled stick this far off its length is red

FILL_METHOD = Setting("fill/method", "", as_str)  # "": the fill panel's first method
FILL_K = Setting("fill/k", _OPTIONS.k, as_int)
WEIGHTS = {name: Setting(f"fill/{name}", float(getattr(_OPTIONS, name)), as_float) for name in WEIGHT_NAMES}
OWN_TAKE = Setting("fill/own_take", _OPTIONS.self_prior, as_bool)
MAX_GAP_FRAMES = Setting("fill/max_gap_frames", 0, as_int)  # Fill all leaves longer gaps alone; 0: any length

OPEN_FOLDER = Setting("paths/open", "", as_str)  # where the last file dialog of each kind ended
PRIOR_FOLDER = Setting("paths/prior", "", as_str)
EXPORT_FOLDER = Setting("paths/export", "", as_str)
RECENT = Setting("recent", list[str](), as_names)  # most recent first, at most MAX_RECENT
LAST_PRIOR = Setting("prior/last", list[str](), as_names)  # the prior chosen last, for the next start
PRIOR_SETS = Setting("prior/sets", list[dict[str, Any]](), as_records, dump=json.dumps)  # ``prior_memory``

QUALITY_GREEN = Setting("quality/green_mm", 10.0, as_float)  # the quality light: green up to this
QUALITY_AMBER = Setting("quality/amber_mm", 30.0, as_float)  # amber up to this, red beyond
ACCEPT_BETTER = Setting("review/accept_better_mm", 5.0, as_float)  # "Accept all better than" (upper end, mm)
HINT_DONE = Setting("hints/first_use_done", False, as_bool)  # the first-use hint was dismissed
TABLE_HIDDEN = Setting[list[str] | None]("table/hidden", None, as_names)  # None: the table's defaults


# -- migrations: MIGRATIONS[n] turns a version n file into version n + 1 -------------------------
def _drop_clipped_weights(s: QtCore.QSettings) -> None:
    """Version 0 to 1: weights saved before ``fill/weights_version`` 2 were clipped at 10 by the
    old linear sliders (the default smoothness 1000 came back as 10), so they are dropped and
    the defaults apply; the marker key itself is not needed any more."""
    if str(s.value("fill/weights_version", "")) != "2":
        for setting in WEIGHTS.values():
            s.remove(setting.key)
    s.remove("fill/weights_version")


def _layout_per_screen(s: QtCore.QSettings) -> None:
    """Version 1 to 2: the one saved layout (``window/...``, whatever screen it was made on) goes;
    layouts are now kept per screen size, and a screen without one starts with the review
    layout, where the 3-D view and the curves take half the window."""
    for key in ("window/geometry", "window/state", "window/split", "window/bottom"):
        s.remove(key)


MIGRATIONS: tuple[Callable[[QtCore.QSettings], None], ...] = (_drop_clipped_weights, _layout_per_screen)
VERSION = len(MIGRATIONS)


def migrate(s: QtCore.QSettings) -> int:
    """Bring ``s`` to ``VERSION``; returns the version the file had (0: before versioning)."""
    try:
        found = as_int(s.value(VERSION_KEY, 0))
    except (TypeError, ValueError):
        found = 0
    if found > VERSION:
        log.warning("%s: settings of a newer version (%d); read as they are", s.fileName(), found)
        return found
    for step in MIGRATIONS[found:]:
        step(s)
    if found < VERSION:
        s.setValue(VERSION_KEY, VERSION)
    return found


class AppSettings:
    """Typed access to one settings file: ``get(FOLLOW)`` is a bool, ``get(RECENT)`` a list."""

    def __init__(self, qs: QtCore.QSettings):
        self.qs = qs
        self.found_version = migrate(qs)

    def get(self, setting: Setting[T]) -> T:
        raw = self.qs.value(setting.key)
        if raw is None:
            return setting.default
        try:
            return setting.parse(raw)
        except (TypeError, ValueError) as e:
            log.warning("%s: %s is not read (%s); using %r", self.qs.fileName(), setting.key, e, setting.default)
            return setting.default

    def set(self, setting: Setting[T], value: T) -> None:
        self.qs.setValue(setting.key, setting.dump(value))

    def saved(self, setting: Setting[Any]) -> bool:
        return self.qs.contains(setting.key)

    def remove(self, setting: Setting[Any]) -> None:
        self.qs.remove(setting.key)

    def forget_layouts(self) -> None:
        """Every screen's saved layout: the next window starts as on a first start."""
        self.qs.remove(LAYOUT_GROUP)

    def sync(self) -> None:
        self.qs.sync()

    # -- the recent files --------------------------------------------------------------------
    def recent_files(self) -> list[str]:
        return self.get(RECENT)

    def add_recent(self, path: str) -> list[str]:
        items = ([path] + [p for p in self.recent_files() if p != path])[:MAX_RECENT]
        self.set(RECENT, items)
        return items

    def remove_recent(self, path: str) -> list[str]:
        items = [p for p in self.recent_files() if p != path]
        self.set(RECENT, items)
        return items


def settings_path() -> Path:
    env = os.environ.get("MOCAPFILL_CONFIG_DIR")
    if env:
        return Path(env) / "mocapfill-gui.ini"
    loc = QtCore.QStandardPaths.writableLocation(QtCore.QStandardPaths.StandardLocation.AppConfigLocation)
    if not loc:  # Qt found no home: the same place by platformdirs
        import platformdirs

        loc = platformdirs.user_config_dir("mocapfill", appauthor=False)
    return Path(loc) / "mocapfill-gui.ini"


def make_settings() -> AppSettings:
    return AppSettings(QtCore.QSettings(str(settings_path()), QtCore.QSettings.Format.IniFormat))
