"""Every message box and file chooser goes through these functions, so tests can replace them.

A test monkeypatches ``message``/``ask``/``choose_*`` in this module; widgets call them as
``dialogs.message(...)`` (module attribute lookup at call time), never ``QMessageBox`` directly.

With ``MOCAPFILL_FAIL_ON_DIALOG`` set (smoke tests, ``--self-test``) any dialog ends the program
with exit code 3 and its text on stderr: unattended, a modal dialog would wait forever.
"""

from __future__ import annotations

import os
import sys

from PySide6 import QtWidgets

Box = QtWidgets.QMessageBox
FAIL_ON_DIALOG = "MOCAPFILL_FAIL_ON_DIALOG"
DIALOG_EXIT = 3


def _unattended(title: str, text: str = "") -> None:
    if os.environ.get(FAIL_ON_DIALOG):
        if sys.stderr is not None:
            print(f"mocapfill-gui: a dialog opened in unattended mode: {title}: {text}", file=sys.stderr, flush=True)
        os._exit(DIALOG_EXIT)


def message(parent, level: str, title: str, text: str) -> None:
    """level: "info", "warning" or "error"."""
    _unattended(title, text)
    icon = {"info": Box.Icon.Information, "warning": Box.Icon.Warning, "error": Box.Icon.Critical}.get(
        level, Box.Icon.Information
    )
    box = Box(icon, title, text, Box.StandardButton.Ok, parent)
    box.exec()


def ask(parent, title: str, text: str, default: bool = False) -> bool:
    _unattended(title, text)
    buttons = Box.StandardButton.Yes | Box.StandardButton.No
    answer = Box.question(parent, title, text, buttons, Box.StandardButton.Yes if default else Box.StandardButton.No)
    return answer == Box.StandardButton.Yes


def choose(parent, title: str, text: str, choices: list[str]) -> str | None:
    """One of ``choices`` (button texts), or None when cancelled."""
    _unattended(title, text)
    box = Box(Box.Icon.Question, title, text, Box.StandardButton.Cancel, parent)
    buttons = [(box.addButton(c, Box.ButtonRole.AcceptRole), c) for c in choices]
    box.exec()
    clicked = box.clickedButton()
    return next((c for button, c in buttons if button is clicked), None)


def run_dialog(dialog: QtWidgets.QDialog) -> bool:
    """Show a dialog of our own; True when accepted (tests replace this to drive it)."""
    return dialog.exec() == QtWidgets.QDialog.DialogCode.Accepted


def choose_open_file(parent, title: str, folder: str, filters: str) -> str:
    _unattended(title)
    path, _ = QtWidgets.QFileDialog.getOpenFileName(parent, title, folder, filters)
    return path


def choose_open_files(parent, title: str, folder: str, filters: str) -> list[str]:
    _unattended(title)
    paths, _ = QtWidgets.QFileDialog.getOpenFileNames(parent, title, folder, filters)
    return list(paths)


def choose_folder(parent, title: str, folder: str) -> str:
    _unattended(title)
    return QtWidgets.QFileDialog.getExistingDirectory(parent, title, folder)


def choose_save_file(parent, title: str, suggestion: str, filters: str) -> str:
    _unattended(title)
    # the caller asks about replacing a file itself (and differently for the input take)
    opts = QtWidgets.QFileDialog.Option.DontConfirmOverwrite
    path, _ = QtWidgets.QFileDialog.getSaveFileName(parent, title, suggestion, filters, options=opts)
    return path


SHORTCUTS = [
    ("Ctrl+O", "Open a C3D take"),
    ("Ctrl+E", "Export cleaned C3D (accepted fills only)"),
    ("Ctrl+Z / Ctrl+Shift+Z", "Undo / redo a fill or decision"),
    ("A / R", "Accept / reject the selected fill, with the gaps that vanished together with it"),
    ("Shift+A / Shift+R", "Accept / reject the selected gap only"),
    ("N / P", "Next / previous gap (a group of gaps is one step)"),
    ("F", "Fill the selected gap(s), each with its whole group"),
    ("Shift+F", "Fill the selected gap only"),
    ("B", "Switch to the gap's other candidate (the one a refill replaced) and back"),
    ("Ctrl+1 / Ctrl+2 / Ctrl+3", "Neighbour poses overlaid on the actor / side by side / hidden"),
    ("Space", "Play / pause"),
    ("Left / Right", "Step one frame back / forward"),
    ("L", "Loop over the selected gap"),
    ("T", "Show the selected fill's local tests on the curves (its method on nearby data hidden on purpose)"),
    ("G", "Frame the gap: the 3-D camera centred and zoomed on the selected markers at the playhead"),
    ("X", "Cut the frames picked on the timeline (Ctrl+drag across marker rows): they become gaps"),
    ("F1", "This list"),
    ("Timeline: wheel / Ctrl+wheel", "Zoom time / zoom the marker rows"),
    ("Timeline: Shift+wheel, drag", "Scroll the marker rows / pan"),
    ("Timeline: click", "Select the gap under the cursor (with its group) and move the playhead there"),
    ("Timeline: Shift+click", "Select that gap alone"),
    ("Timeline: Ctrl+drag", "Pick frames of the markers whose rows it crosses, for a hand cut (X)"),
    ("3-D view: drag / wheel", "Orbit / zoom the camera"),
    ("3-D view: hover / click", "Name the marker / review its gap at the playhead"),
    ('3-D view: Shift+click on "trail"', "Trails of every selected marker (or of the marker under review again)"),
    ("Fill dock: wheel", "Scrolls the dock; it changes a field only once you clicked into it"),
    ("Drop a .c3d file on the window", "Open it"),
]
SHORTCUT_NOTE = "Single-key shortcuts do not act while you type in a number field."


def shortcuts_text() -> str:
    rows = "".join(f"<tr><td><b>{k}</b></td><td>&nbsp;&nbsp;{v}</td></tr>" for k, v in SHORTCUTS)
    return f"<table>{rows}</table><p>{SHORTCUT_NOTE}</p>"
