"""Export: the cleaned C3D (accepted fills only), and TRC or CSV of one actor or all.

Every failure is a message box naming the file and the problem; the take opened is never
overwritten without asking (TRC and CSV never overwrite it at all).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.core.errors import ExportError
from mocapfill_gui.gui import dialogs
from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.window.part import Part
from mocapfill_gui.gui.window.prior_choice import C3D_FILTER
from mocapfill_gui.review.summary import export_question, export_summary

if TYPE_CHECKING:
    from mocapfill_gui.core.export import ExportReport
    from mocapfill_gui.core.export_text import TextExport

TEXT_FILTERS = {"trc": "TRC files for OpenSim (*.trc);;All files (*)", "csv": "CSV files (*.csv);;All files (*)"}
ALL_SUBJECTS = "All subjects (names such as Ben:LWRA)"


class Exports(Part):
    def export_dialog(self) -> None:
        take = self.state.take
        if self.state.session is None or take is None:
            dialogs.message(self.win, "info", "Export", "Open a take first.")
            return
        if not self._export_checks():
            return
        default_dir = self._export_folder()
        suggestion = str(default_dir / f"{take.name}_cleaned.c3d")
        path = dialogs.choose_save_file(self.win, "Export cleaned C3D", suggestion, C3D_FILTER)
        if path:
            self.win.settings.set(keys.EXPORT_FOLDER, str(Path(path).parent))
            self.export_to(path, checked=True)

    def _export_folder(self) -> Path:
        """The take's folder when it may be written (a folder marked read-only is not, even for
        root), else the last export folder, else the home folder."""
        from mocapfill_gui.review.store import may_write

        take = self.state.take
        last = self.win.settings.get(keys.EXPORT_FOLDER)
        for folder in ((take.path.parent,) if take is not None else ()) + (Path(last or Path.home()),):
            if str(folder) and may_write(folder):
                return folder
        return Path.home()

    def _export_checks(self) -> bool:
        session = self.state.session
        if session is None:
            return False
        if not session.accepted_fills() and not session.edits():
            dialogs.message(
                self.win,
                "info",
                "Nothing to export",
                "No fill or fix has been accepted yet; the exported file would equal the input.",
            )
            return False
        if session.pending():
            return dialogs.ask(self.win, "Gaps without a decision", export_question(session))
        return True

    def export_to(self, path: str | Path, checked: bool = False, notify: bool = True) -> ExportReport | None:
        """Write the accepted fills to ``path``; returns the ExportReport or None.

        ``notify``: end with a message box (not in an unattended self-test; failures always say so)."""
        from mocapfill_gui.core.export import export_take

        session, take = self.state.session, self.state.take
        if session is None or take is None or (not checked and not self._export_checks()):
            return None
        out = Path(path).expanduser().absolute()
        overwrite = False
        if out.exists():
            is_input = out.resolve() == take.path.resolve()
            question = (
                f"{out}\n\nis the take you opened. Overwrite the ORIGINAL recording with the cleaned data?"
                if is_input
                else f"{out}\n\nalready exists. Replace it?"
            )
            if not dialogs.ask(self.win, "Overwrite?", question):
                return None
            overwrite = True
        QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.CursorShape.WaitCursor)
        try:
            report = export_take(self.state.fixed_take(), session.accepted_fills(), out, overwrite=overwrite)
        except ExportError as e:
            QtWidgets.QApplication.restoreOverrideCursor()
            dialogs.message(self.win, "error", "Export failed", f"{e.path}\n\n{e.problem}")
            return None
        QtWidgets.QApplication.restoreOverrideCursor()
        self.say(f"exported {report.gaps} fills to {report.path}", 8000)
        if not notify:
            return report
        summary = export_summary(session, report.gaps, report.samples, str(report.path))
        dialogs.message(self.win, "info", "Exported", summary)
        return report

    # -- TRC and CSV -------------------------------------------------------------------
    def export_text_dialog(self, kind: str) -> None:
        """File > Export as TRC / CSV: the take with the fills accepted so far."""
        take = self.state.take
        if self.state.session is None or take is None:
            dialogs.message(self.win, "info", "Export", "Open a take first.")
            return
        subject = None
        names = [s for s in take.subject_names if s]
        if take.multi_subject:
            choice = dialogs.choose(
                self.win,
                f"Export as {kind.upper()}",
                "Which actor? An OpenSim model takes one actor, named without the subject prefix.",
                [*names, ALL_SUBJECTS],
            )
            if choice is None:
                return
            subject = None if choice == ALL_SUBJECTS else choice

        default_dir = self._export_folder()
        stem = take.name + (f"_{subject}" if subject else "")
        path = dialogs.choose_save_file(
            self.win, f"Export as {kind.upper()}", str(default_dir / f"{stem}.{kind}"), TEXT_FILTERS[kind]
        )
        if path:
            self.win.settings.set(keys.EXPORT_FOLDER, str(Path(path).parent))
            self.export_text_to(path, kind, subject)

    def export_text_to(self, path: str | Path, kind: str, subject: str | None = None) -> TextExport | None:
        """Write TRC or CSV of ``subject``'s markers (None: all) with the accepted fills."""
        from mocapfill_gui.core.export_text import export_text

        session, take = self.state.session, self.state.take
        if session is None or take is None:
            return None
        out = Path(path).expanduser().absolute()
        overwrite = False
        if out.exists():
            if out.resolve() == take.path.resolve():
                dialogs.message(self.win, "error", "Export", f"{out}\n\nis the take you opened; choose another name.")
                return None
            if not dialogs.ask(self.win, "Overwrite?", f"{out}\n\nalready exists. Replace it?"):
                return None
            overwrite = True
        markers = names = None
        if subject is not None:
            markers = [i for i, s in enumerate(take.subject_of) if s == subject]
            names = [take.canonical[i] for i in markers]
        fills = session.accepted_fills()
        try:
            fixed = self.state.fixed_take()  # the accepted fixes: swapped back, cut, fragments labelled
            report = export_text(fixed, fills, out, kind, markers=markers, names=names, overwrite=overwrite)
        except ExportError as e:
            dialogs.message(self.win, "error", "Export failed", f"{e.path}\n\n{e.problem}")
            return None
        what = f"{report.markers} markers x {report.frames} frames as {kind.upper()} with "
        summary = export_summary(session, report.fills, report.samples, str(report.path), what)
        dialogs.message(self.win, "info", "Exported", summary)
        self.say(f"exported {kind.upper()} to {report.path}", 8000)
        return report
