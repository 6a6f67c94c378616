"""``mocapfill-gui --self-test FOLDER [TAKE.c3d]``: check an installation end to end, then quit.

For lab IT after installing the standalone application, and for the bundle's smoke test in CI:
opens the demo, then opens a take as a technician would (the demo's take file unless one is
given; through the guarded reader, i.e. the bundle's own loader mode), fills every gap with
each method in turn, accepts the fills, exports a cleaned file into FOLDER and reads it back.
Prints one JSON line (also written to FOLDER/self-test.json) and exits 0, or 1 naming the step
that failed. Any message box ends it at once with exit 3 (``MOCAPFILL_FAIL_ON_DIALOG``), so a
run in CI fails instead of hanging behind a modal dialog.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from PySide6 import QtCore

from mocapfill_gui.engine import METHODS
from mocapfill_gui.review.session import ACCEPTED, Decide

if TYPE_CHECKING:
    from mocapfill_gui.gui.window.main_window import MainWindow

STEP_TIMEOUT_MS = 240_000


class SelfTest(QtCore.QObject):
    def __init__(self, win: MainWindow, folder: str | Path, take: str | None, started: float):
        super().__init__(win)
        self.win, self.folder, self.take, self.started = win, Path(folder), take, started
        self.report: dict[str, Any] = {"ok": False, "methods": {}}
        self.methods = sorted(METHODS, key=lambda m: m == "auto")  # the slowest (it tries all the others) last
        self._step = ""
        self._method = ""
        self._t0 = 0.0
        self._timer = QtCore.QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(lambda: self.fail(f"{self._step}: no result within {STEP_TIMEOUT_MS / 1000:g} s"))

    def start(self) -> None:
        QtCore.QTimer.singleShot(0, self._run)

    def _run(self) -> None:
        w, st = self.win, self.win.state
        self._step = "demo"
        if not w.files.open_demo() or st.session is None or st.take is None:
            return self.fail("the demo did not open")
        self.report["ready_s"] = round(time.time() - self.started, 2)
        self.report["demo_gaps"] = len(st.session.gaps)
        self._step = "open"
        path = self.take or str(st.take.path)
        if not w.files.open_take(path) or st.session is None or st.take is None:
            return self.fail(f"{path} did not open")
        self.report["take"] = str(st.take.path)
        self.report["gaps"] = len(st.session.gaps)
        if not st.session.gaps:
            return self.fail(f"{path} has no gaps to fill")
        w.fill_done.connect(self._filled)
        self._next_method()

    def _next_method(self) -> None:
        if not self.methods:
            return self._export()
        method = self.methods.pop(0)
        self._step = f"fill {method}"
        self._t0 = time.perf_counter()
        st = self.win.state
        options = dataclasses.replace(self.win.fill_panel.options(st.prior.paths), method=method, donors=None)
        self._method = method
        self._timer.start(STEP_TIMEOUT_MS)
        gaps = list(st.session.gaps) if st.session is not None else []
        if self.win.fill_flow.request_fill(gaps, options) is None:
            self.fail(f"{method}: the fill did not start")

    def _filled(self, outcomes) -> None:
        self._timer.stop()
        s = self.win.state.session
        if s is None:
            return self.fail(f"{self._method}: the take was closed")
        m = self._method
        asked = [c.ref.asked for c in (s.entry(g).candidate for g in s.gaps) if c is not None]
        filled = asked.count(m)  # auto's fills were asked of auto, whichever method it chose
        self.report["methods"][self._method] = {"filled": filled, "s": round(time.perf_counter() - self._t0, 2)}
        if not filled:
            return self.fail(f"{self._method} filled no gap")
        QtCore.QTimer.singleShot(0, self._next_method)

    def _export(self) -> None:
        from mocapfill_gui.core.take import load_take

        w, s, take = self.win, self.win.state.session, self.win.state.take
        self._step = "export"
        if s is None or take is None:
            return self.fail("the take was closed")
        with_fill = [g for g in s.gaps if s.entry(g).candidate is not None]
        if not w.review.push(lambda: Decide(s, with_fill, ACCEPTED)):
            return self.fail("accepting the fills failed")
        self.folder.mkdir(parents=True, exist_ok=True)
        out = self.folder / f"{take.name}_cleaned.c3d"
        report = w.exports.export_to(out, checked=True, notify=False)
        if report is None:
            return self.fail("export failed")
        back = load_take(out)
        missing_before = int((take.residuals < 0).sum())
        missing_after = int((back.residuals < 0).sum())
        self.report["export"] = {
            "path": str(out),
            "gaps": report.gaps,
            "missing_before": missing_before,
            "missing_after": missing_after,
        }
        if missing_after >= missing_before or back.n_frames != take.n_frames:
            return self.fail("the exported file does not read back with the fills in it")
        self.report["ok"] = True
        self.finish(0)

    def fail(self, why: str) -> None:
        self._timer.stop()
        self.report["failed"] = why
        self.finish(1)

    def finish(self, code: int) -> None:
        self.report["total_s"] = round(time.time() - self.started, 2)
        line = json.dumps(self.report)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            (self.folder / "self-test.json").write_text(line + "\n")
        except OSError:
            pass
        if sys.stdout is not None:  # a windowed bundle on Windows has none
            print(line, flush=True)
        self.win.close()
        QtCore.QCoreApplication.exit(code)
