"""Opening takes (the menu, a drop, the recent files, the command line) and the demo.

Every failure is a message box saying what and why; the window and the session that was
open stay as they were. A take is read in the pool (``background``) so the window paints at
once with a note over it; only the take asked for last opens (an earlier, slower read is cut
off: ``CallSlot``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Literal, overload

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.take import Take
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.window.part import Part
from mocapfill_gui.gui.window.prior_choice import C3D_FILTER, PriorChoice
from mocapfill_gui.gui.window.shell import Shell
from mocapfill_gui.gui.window.take_view import TakeView
from mocapfill_gui.gui.workers import BackgroundCall, CallSlot
from mocapfill_gui.review.session import ReviewSession
from mocapfill_gui.review.store import ReviewStore

if TYPE_CHECKING:
    from mocapfill_gui.demo import DemoFiles

Opened = tuple[Take, ReviewSession, ReviewStore, int, str]  # take, session, store, restored, restore problem


def _read_take(path: str | Path) -> Opened:
    """Load the take and its review session (Qt-free; runs in the pool or the GUI thread)."""
    from mocapfill_gui.core.take import load_take
    from mocapfill_gui.review.store import open_session

    take = load_take(path, accept_truncated=True)  # a take cut short opens, and its warning says so
    return (take, *open_session(take))


class TakeFiles(Part):
    def __init__(self, win: Shell, priors: PriorChoice, take_view: TakeView) -> None:
        super().__init__(win)
        self.priors, self.take_view = priors, take_view
        self.take_read = CallSlot()  # the take being read in the pool: the one asked for last

    def open_take_dialog(self) -> None:
        folder = self.start_folder(keys.OPEN_FOLDER)
        path = dialogs.choose_open_file(self.win, "Open C3D take", folder, C3D_FILTER)
        if path:
            self.win.settings.set(keys.OPEN_FOLDER, str(Path(path).parent))
            self.open_take(Path(path), background=True)

    @overload
    def open_take(self, path: str | Path, demo: bool = ..., background: Literal[False] = ...) -> bool: ...

    @overload
    def open_take(
        self, path: str | Path, demo: bool = ..., *, background: Literal[True], make: Callable[[], Path] | None = ...
    ) -> BackgroundCall: ...

    def open_take(
        self,
        path: str | Path,
        demo: bool = False,
        background: bool = False,
        make: Callable[[], Path] | None = None,
    ) -> bool | BackgroundCall:
        """Open a take; ``background`` reads it in the pool (start-up, menu, drop, recent files)
        and returns the BackgroundCall, else returns whether it opened. Failures are messages.

        ``make``: run first in the same worker (the demo writes its files), returning the path."""
        if not background:
            QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.CursorShape.WaitCursor)
            try:
                result: Opened | Exception = _read_take(path)
            except (TakeError, OSError) as e:
                result = e
            finally:
                QtWidgets.QApplication.restoreOverrideCursor()
            return self._take_read(path, result, demo)

        def work(progress, cancel) -> Opened:
            return _read_take(make() if make is not None else path)

        call = BackgroundCall(work, self.win.workers, self.win)
        call.finished.connect(lambda result: self._take_read(path, result, demo))
        call.failed.connect(lambda message: self._take_read(path, OSError(message), demo))
        name = "the demo" if demo else Path(path).name
        self.say(f"opening {name}…")
        self.win.busy.start("take", f"Opening {name}")
        return self.take_read.start(call)

    def _take_read(self, path: str | Path, result: Opened | Exception, demo: bool) -> bool:
        win, st, s = self.win, self.state, self.win.settings
        win.busy.stop("take")
        if isinstance(result, Exception):
            gone = not Path(path).exists() and str(Path(path)) in s.recent_files()
            if gone:  # a recent file that was moved or deleted leaves the menu
                self.refresh_recent_menu(s.remove_recent(str(Path(path))))
            note = "\n\nIt was removed from the recent files." if gone else ""
            where, why = (result.path, result.problem) if isinstance(result, TakeError) else (path, result)
            dialogs.message(win, "error", "Cannot open take", f"{where}\n\n{why}{note}")
            return False
        take, session, store, restored, problem = result
        st.demo = demo
        if not demo and st.prior.paths is not None and st.prior.is_demo:
            # the demo's prior was for the demo
            self.priors.set_prior(self.priors.remembered_prior(), check=False, remember=False)
        self.take_view.set_take(take, session, store, restored)
        win.fills.load_methods()
        if not demo:
            self.priors.for_take(take)
        self.refresh_recent_menu(s.add_recent(str(take.path)) if not demo else None)
        warnings = list(getattr(take.layout, "warnings", []) or [])
        if warnings:  # e.g. a file cut short: the technician must know frames are missing
            dialogs.message(
                win,
                "warning",
                "Take opened with warnings",
                f"{take.path}\n\n" + "\n\n".join(f"- {w}" for w in warnings),
            )
        if st.read_only:
            dialogs.message(
                win,
                "info",
                "Opened read-only",
                f"{take.path}\n\nis being reviewed by {store.holder.describe()}.\n\n"
                "You see the decisions saved there; fills and decisions are not possible in this window.",
            )
        if problem:
            rest = "Everything else was restored." if restored else "The review starts fresh."
            dialogs.message(win, "warning", "Autosave not fully restored", f"{problem}\n\n{rest}")
        self.priors.check_for_take()
        return True

    def refresh_recent_menu(self, items: list[str] | None = None) -> None:
        menu = self.win.menu_actions.recent_menu
        menu.clear()
        for p in items if items is not None else self.win.settings.recent_files():
            a = menu.addAction(p)
            a.triggered.connect(lambda _=False, p=p: self.open_take(Path(p), background=True))
        menu.setEnabled(bool(menu.actions()))

    @overload
    def open_demo(self, background: Literal[False] = ...) -> bool: ...

    @overload
    def open_demo(self, background: Literal[True]) -> BackgroundCall: ...

    def open_demo(self, background: bool = False) -> bool | BackgroundCall:
        """The synthetic demo with its own prior; ``background`` (at start-up) writes and reads it
        in the pool, so the window paints at once, and returns the BackgroundCall."""
        from mocapfill_gui.demo import demo_cache_dir, make_demo

        if background:
            made: list[DemoFiles] = []

            def make() -> Path:
                made.append(make_demo())
                return made[0].take

            call = self.open_take(demo_cache_dir() / "demo_walk_wave.c3d", demo=True, background=True, make=make)
            call.finished.connect(lambda _r: self._demo_prior(made[0]) if made and self.state.demo else None)
            return call
        try:
            files = make_demo()
        except OSError as e:
            dialogs.message(self.win, "error", "Cannot create the demo", f"The demo files could not be written:\n{e}")
            return False
        if not self.open_take(files.take, demo=True):
            return False
        self._demo_prior(files)
        return True

    def _demo_prior(self, files: DemoFiles) -> None:
        self.priors.set_prior([str(p) for p in files.prior], check=False, remember=False)
        self.state.prior.is_demo = True
        self.win.fill_panel.method.setCurrentText("prior")
