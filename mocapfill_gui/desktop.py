"""Desktop integration on Linux (freedesktop): menu entry, icon, and the C3D file type.

The wheel and the bundle carry ``resources/`` (icon, desktop entry, shared-mime-info type);
``mocapfill-gui --install-desktop`` puts them into the user's data folder with ``Exec=`` set to
the program actually running (a venv or a bundle is rarely on the file manager's PATH), so a
double-click on a ``.c3d`` file opens it in mocapfill (``%f``). Qt-free and stdlib only.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

_HERE = Path(__file__).resolve().parent
# installed (wheel, bundle): inside the package; a source checkout: the repository's resources/
RESOURCES = next((p for p in (_HERE / "resources", _HERE.parent / "resources") if p.is_dir()), _HERE / "resources")
ICON, DESKTOP, MIME = "mocapfill.svg", "mocapfill-gui.desktop", "mocapfill-c3d.xml"
MIME_TYPE = "application/x-c3d"
_RESERVED = set(" \t\n\"'\\><~|&;$*?#()`")


def resource(name: str) -> Path:
    return RESOURCES / name


def launcher() -> list[str]:
    """The command that starts this installation's GUI."""
    if getattr(sys, "frozen", False):
        return [sys.executable]
    script = Path(sys.argv[0]) if sys.argv and sys.argv[0] else None
    if script is not None and script.name.startswith("mocapfill-gui") and script.is_file():
        return [str(script.resolve())]
    found = shutil.which("mocapfill-gui")
    return [found] if found else [sys.executable, "-m", "mocapfill_gui"]


def exec_quote(arg: str) -> str:
    """Quote one argument of a desktop entry's Exec= line (Desktop Entry Specification)."""
    if arg and not (_RESERVED & set(arg)):
        return arg
    escaped = "".join("\\" + c if c in '"`$\\' else c for c in arg)
    return f'"{escaped}"'.replace("%", "%%")


def desktop_entry(command: list[str]) -> str:
    text = resource(DESKTOP).read_text()
    exec_line = " ".join(exec_quote(a) for a in command) + " %f"
    lines = []
    for line in text.splitlines():
        if line.startswith("Exec="):
            line = f"Exec={exec_line}"
        elif line.startswith("TryExec="):
            line = f"TryExec={command[0]}"
        lines.append(line)
    return "\n".join(lines) + "\n"


def data_home() -> Path:
    return Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")


def install(home: Path | None = None, command: list[str] | None = None) -> list[Path]:
    """Install entry, icon and MIME type for this user; returns the files written."""
    home = Path(home) if home else data_home()
    targets = {
        home / "applications" / DESKTOP: desktop_entry(command or launcher()).encode(),
        home / "icons" / "hicolor" / "scalable" / "apps" / ICON: resource(ICON).read_bytes(),
        home / "mime" / "packages" / MIME: resource(MIME).read_bytes(),
    }
    for path, data in targets.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    for tool, folder in (("update-mime-database", home / "mime"), ("update-desktop-database", home / "applications")):
        if shutil.which(tool):  # optional: desktops rescan by themselves, only later
            subprocess.run([tool, str(folder)], capture_output=True, timeout=60)
    return list(targets)
