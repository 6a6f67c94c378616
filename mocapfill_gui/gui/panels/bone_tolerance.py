"""View > Bone length tolerance: how far a filled stick may be off its median length before it is red.

Segments measured on skin markers vary a little on their own (a few per cent for a forearm,
more for a stick across a joint), so the tolerance is the studio's call; 10 % by default.
"""

from __future__ import annotations

from PySide6 import QtWidgets

from mocapfill_gui.gui.panels.dialog_buttons import ok_cancel_defaults
from mocapfill_gui.gui.view3d.bones import BONE_TOLERANCE


class ToleranceDialog(QtWidgets.QDialog):
    def __init__(self, parent: QtWidgets.QWidget, tolerance: float):
        super().__init__(parent)
        self.setWindowTitle("Bone length tolerance")
        self.percent = QtWidgets.QDoubleSpinBox()
        self.percent.setRange(0.5, 200.0)
        self.percent.setDecimals(1)
        self.percent.setSuffix(" %")
        self.percent.setValue(100 * tolerance)
        form = QtWidgets.QFormLayout(self)
        form.addRow(
            QtWidgets.QLabel(
                "A stick through a filled marker is red in the 3-D view when its length is off the\n"
                "pair's median length in the take by more than:"
            )
        )
        form.addRow("tolerance", self.percent)
        form.addRow(ok_cancel_defaults(self, "Default", lambda: self.percent.setValue(100 * BONE_TOLERANCE)))

    def tolerance(self) -> float:
        """As a fraction (0.1 for 10 %)."""
        return float(self.percent.value()) / 100.0
