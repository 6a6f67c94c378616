"""The label map dialog: which database marker each take label stands for.

One row per take label, with the database label it maps to (empty: not mapped, or the same
name). "Suggest" fills the rows whose names differ only in case and separators; the map can
be loaded from and saved to the file format ``--label-map`` reads.
"""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.engine import check_pairs, format_label_map, read_label_map, suggest_label_map
from mocapfill_gui.gui import dialogs

MAP_FILTER = "Label maps (*.txt *.map *.json);;All files (*)"


class LabelMapDialog(QtWidgets.QDialog):
    def __init__(self, take_labels: list[str], db_labels: list[str], pairs=(), folder: str = "", parent=None):
        super().__init__(parent)
        self.setWindowTitle("Label map: take label -> database label")
        self.take_labels = list(dict.fromkeys(take_labels))
        self.db_labels = list(db_labels)
        self.folder = folder
        self.table = QtWidgets.QTableWidget(len(self.take_labels), 2)
        self.table.setHorizontalHeaderLabels(["take label", "database label"])
        self.table.horizontalHeader().setStretchLastSection(True)
        self.table.verticalHeader().setVisible(False)
        self.boxes: list[QtWidgets.QComboBox] = []
        for i, lab in enumerate(self.take_labels):
            item = QtWidgets.QTableWidgetItem(lab)
            item.setFlags(item.flags() & ~QtCore.Qt.ItemFlag.ItemIsEditable)
            self.table.setItem(i, 0, item)
            box = QtWidgets.QComboBox()
            box.setEditable(True)
            box.addItems(["", *self.db_labels])
            self.table.setCellWidget(i, 1, box)
            self.boxes.append(box)
        self.note = QtWidgets.QLabel("")
        self.note.setWordWrap(True)
        buttons = QtWidgets.QDialogButtonBox(
            QtWidgets.QDialogButtonBox.StandardButton.Ok | QtWidgets.QDialogButtonBox.StandardButton.Cancel
        )
        for text, slot in (
            ("Suggest", self.suggest),
            ("Load…", self.load),
            ("Save…", self.save),
            ("Clear", self.clear),
        ):
            buttons.addButton(text, QtWidgets.QDialogButtonBox.ButtonRole.ActionRole).clicked.connect(slot)
        buttons.accepted.connect(self._accept)
        buttons.rejected.connect(self.reject)
        lay = QtWidgets.QVBoxLayout(self)
        lay.addWidget(self.table, 1)
        lay.addWidget(self.note)
        lay.addWidget(buttons)
        self.resize(460, 560)
        self.set_pairs(pairs)

    def set_pairs(self, pairs) -> None:
        mapping = dict(pairs)
        for lab, box in zip(self.take_labels, self.boxes):
            box.setCurrentText(mapping.get(lab, ""))
        self._update_note()

    def pairs(self) -> tuple[tuple[str, str], ...]:
        out = [(lab, box.currentText().strip()) for lab, box in zip(self.take_labels, self.boxes)]
        return check_pairs((a, b) for a, b in out if b and b != a)

    def suggest(self) -> None:
        found = suggest_label_map(self.take_labels, self.db_labels)
        current = dict(self.pairs_unchecked())
        current.update(found)
        self.set_pairs(current.items())
        self.note.setText(f"{len(found)} labels matched by name; {self.note.text()}")

    def pairs_unchecked(self) -> list[tuple[str, str]]:
        return [(lab, box.currentText().strip()) for lab, box in zip(self.take_labels, self.boxes) if box.currentText()]

    def clear(self) -> None:
        self.set_pairs(())

    def load(self) -> None:
        path = dialogs.choose_open_file(self, "Load a label map", self.folder, MAP_FILTER)
        if not path:
            return
        try:
            self.set_pairs(read_label_map(path))
        except MocapfillError as e:
            dialogs.message(self, "error", "Cannot read the label map", str(e))

    def save(self) -> None:
        try:
            pairs = self.pairs()
        except MocapfillError as e:
            dialogs.message(self, "error", "Label map", e.problem)
            return
        path = dialogs.choose_save_file(self, "Save the label map", self.folder, MAP_FILTER)
        if path:
            try:
                with open(path, "w", encoding="utf-8") as f:
                    f.write(format_label_map(pairs))
            except OSError as e:
                dialogs.message(self, "error", "Cannot save the label map", f"{path}\n\n{e}")

    def _update_note(self) -> None:
        db = set(self.db_labels)
        try:
            mapping = dict(self.pairs())
        except MocapfillError:
            mapping = {}
        shared = len({mapping.get(lab, lab) for lab in self.take_labels} & db)
        self.note.setText(f"{shared} of the database's {len(db)} markers are matched")

    def _accept(self) -> None:
        try:
            self.pairs()
        except MocapfillError as e:
            dialogs.message(self, "error", "Label map", e.problem)
            return
        self.accept()
