"""Application settings in an INI file where each OS keeps them (QStandardPaths: Linux
``~/.config/mocapfill/mocapfill/``, macOS ``~/Library/Preferences/mocapfill/mocapfill/``,
Windows ``%LOCALAPPDATA%\\mocapfill\\mocapfill\\``); ``MOCAPFILL_CONFIG_DIR`` moves it (tests, portable use)."""

from __future__ import annotations

import os
from pathlib import Path

from PySide6 import QtCore

MAX_RECENT = 8


def settings_path() -> Path:
    env = os.environ.get("MOCAPFILL_CONFIG_DIR")
    if env:
        return Path(env) / "mocapfill-gui.ini"
    loc = QtCore.QStandardPaths.writableLocation(QtCore.QStandardPaths.AppConfigLocation)
    if not loc:  # Qt found no home: the same place by platformdirs
        import platformdirs

        loc = platformdirs.user_config_dir("mocapfill", appauthor=False)
    return Path(loc) / "mocapfill-gui.ini"


def make_settings() -> QtCore.QSettings:
    return QtCore.QSettings(str(settings_path()), QtCore.QSettings.IniFormat)


def recent_files(s: QtCore.QSettings) -> list[str]:
    v = s.value("recent", [])
    if isinstance(v, str):
        v = [v]
    return [p for p in (v or []) if p]


def add_recent(s: QtCore.QSettings, path: str) -> list[str]:
    items = [path] + [p for p in recent_files(s) if p != path]
    s.setValue("recent", items[:MAX_RECENT])
    return items[:MAX_RECENT]


def remove_recent(s: QtCore.QSettings, path: str) -> list[str]:
    items = [p for p in recent_files(s) if p != path]
    s.setValue("recent", items)
    return items
