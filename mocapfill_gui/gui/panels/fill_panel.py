"""Fill parameters and the fill buttons; it only builds ``FillOptions`` and asks for fills.

The buttons, the progress bar and Cancel are a block of their own (``action_bar``, from
``fill_actions``) that the window puts at the top of the Fill dock, outside the settings'
scrolling; the panel keeps them as its attributes, so callers need not know where they sit.
"""

from __future__ import annotations

import math

from PySide6 import QtCore, QtWidgets

from mocapfill_gui.engine import METHODS, FillOptions
from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.panels.fill_actions import FillActions
from mocapfill_gui.gui.settings import AppSettings
from mocapfill_gui.gui.style import WARN

WEIGHTS = keys.WEIGHT_NAMES  # FillOptions fields, one WeightControl each


class WeightControl(QtWidgets.QWidget):
    """A slider and a spin box showing one weight; either one edits it.

    The engine's benchmarked weights span decades (pose 1, motion 30, smoothness 1000), so
    the slider is logarithmic from ``LOW`` to ``HIGH`` and the spin box takes any value
    from 0 to ``HIGH`` (0 switches a term off; the slider then rests at its left end).
    """

    changed = QtCore.Signal(float)
    STEPS = 600
    LOW, HIGH = 1e-3, 1e5

    def __init__(self, value: float, parent=None):
        super().__init__(parent)
        self.slider = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.slider.setRange(0, self.STEPS)
        self.slider.setToolTip("logarithmic: each sixth of the way is ten times more")
        # mouse only: with focus, its arrow keys would fight the window's frame stepping
        self.slider.setFocusPolicy(QtCore.Qt.FocusPolicy.NoFocus)
        self.spin = QtWidgets.QDoubleSpinBox()
        self.spin.setRange(0.0, self.HIGH)
        self.spin.setDecimals(3)
        self.spin.setStepType(QtWidgets.QAbstractSpinBox.StepType.AdaptiveDecimalStepType)
        self.spin.setMinimumWidth(95)
        lay = QtWidgets.QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.slider, 1)
        lay.addWidget(self.spin)
        self.slider.valueChanged.connect(lambda pos: self.spin.setValue(self.slider_value(pos)))
        self.spin.valueChanged.connect(self._spin_changed)
        self.set_value(value)

    @classmethod
    def slider_value(cls, pos: int) -> float:
        lo, hi = math.log10(cls.LOW), math.log10(cls.HIGH)
        return float(f"{10 ** (lo + (hi - lo) * pos / cls.STEPS):.3g}")

    @classmethod
    def slider_position(cls, v: float) -> int:
        if v <= cls.LOW:
            return 0
        lo, hi = math.log10(cls.LOW), math.log10(cls.HIGH)
        return int(round((math.log10(min(v, cls.HIGH)) - lo) / (hi - lo) * cls.STEPS))

    def _spin_changed(self, v: float) -> None:
        self.slider.blockSignals(True)
        self.slider.setValue(self.slider_position(v))
        self.slider.blockSignals(False)
        self.changed.emit(v)

    def value(self) -> float:
        return float(self.spin.value())

    def set_value(self, v: float) -> None:
        self.spin.setValue(v)
        self._spin_changed(self.spin.value())


class FillPanel(QtWidgets.QWidget):
    fill_selected = QtCore.Signal()
    fill_pending = QtCore.Signal()
    cancel_requested = QtCore.Signal()
    choose_prior = QtCore.Signal()
    build_here = QtCore.Signal()  # build a prior from the open take's folder
    edit_label_map = QtCore.Signal()
    method_changed = QtCore.Signal(str)

    def __init__(self, parent=None):
        super().__init__(parent)
        d = FillOptions()
        self.labels: list[str] = []  # the take's markers, offered as donors until they are ranked
        self.method = QtWidgets.QComboBox()
        for i, info in enumerate(METHODS.values()):
            self.method.addItem(info.name)
            self.method.setItemData(i, f"{info.display}: {info.help}", QtCore.Qt.ItemDataRole.ToolTipRole)
        # as in Nexus and QTM: the fill-all actions leave gaps longer than this alone
        self.max_gap = QtWidgets.QSpinBox()
        self.max_gap.setRange(0, 100_000_000)
        self.max_gap.setSuffix(" frames")
        self.max_gap.setSpecialValueText("any length")
        self.max_gap.setToolTip(
            "Fill all pending and Fill all again leave longer gaps alone (0: any length); "
            "F fills what you select, however long"
        )
        self.k = QtWidgets.QSpinBox()
        self.k.setRange(1, 128)
        self.k.setValue(d.k)
        self.w_pose = WeightControl(d.w_pose)
        self.w_motion = WeightControl(d.w_motion)
        self.w_smooth = WeightControl(d.w_smooth)
        self.w_skeleton = WeightControl(d.w_skeleton)
        self.weights = {
            "w_pose": self.w_pose,
            "w_motion": self.w_motion,
            "w_smooth": self.w_smooth,
            "w_skeleton": self.w_skeleton,
        }
        assert tuple(self.weights) == WEIGHTS
        self.w_skeleton.setToolTip(
            "keeps a filled marker at the distances the take shows to the markers on its own and adjacent "
            "segments, while that segment is in view (0 switches it off)"
        )
        self.own_take = QtWidgets.QCheckBox("use the take's own frames too (partial ones count)")
        self.own_take.setChecked(d.self_prior)
        self.prior_label = QtWidgets.QLabel("prior: take's own frames only")
        self.prior_label.setWordWrap(True)
        self.defaults_btn = QtWidgets.QPushButton("Defaults")
        self.defaults_btn.setToolTip(
            f"k {d.k}, pose {d.w_pose:g}, motion {d.w_motion:g}, smoothness {d.w_smooth:g}, "
            f"skeleton {d.w_skeleton:g} (benchmarked)"
        )
        self.defaults_btn.clicked.connect(self.reset_defaults)
        self.prior_btn = QtWidgets.QPushButton("Prior database…")
        self.prior_btn.clicked.connect(self.choose_prior)
        # one line saying why the prior does not serve this take (never a dialog on every open)
        self.prior_note = QtWidgets.QLabel("")
        self.prior_note.setWordWrap(True)
        self.prior_note.setStyleSheet(f"color: {WARN};")
        self.prior_note.hide()
        self.build_here_btn = QtWidgets.QPushButton("Build a prior from this take's folder…")
        self.build_here_btn.clicked.connect(self.build_here)
        self.build_here_btn.hide()
        self.label_map_btn = QtWidgets.QPushButton("Label map…")
        self.label_map_btn.setToolTip("match the take's labels to the database's where they differ only in names")
        self.label_map_btn.clicked.connect(self.edit_label_map)
        self.donors = QtWidgets.QListWidget()
        self.donors.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.MultiSelection)
        self.donors.setMaximumHeight(110)
        self.donors.setToolTip("No selection = automatic donor choice. Pattern: one donor; rigid: three or more.")
        self.donor_note = QtWidgets.QLabel("donors: automatic")
        bar = self.action_bar = FillActions()  # laid out by the window, at the top of the Fill dock
        self.fill_btn, self.fill_all_btn = bar.fill_btn, bar.fill_all_btn
        self.progress, self.cancel_btn, self.stage = bar.progress, bar.cancel_btn, bar.stage
        self.fill_btn.clicked.connect(self.fill_selected)
        self.fill_all_btn.clicked.connect(self.fill_pending)
        self.cancel_btn.clicked.connect(self.cancel_requested)
        form = self.form = QtWidgets.QFormLayout()
        form.addRow("Method", self.method)
        form.addRow("Fill gaps up to", self.max_gap)
        form.addRow("Neighbours k", self.k)
        form.addRow("Pose weight", self.w_pose)
        form.addRow("Motion weight", self.w_motion)
        form.addRow("Smoothness", self.w_smooth)
        form.addRow("Skeleton", self.w_skeleton)
        self.own_row = QtWidgets.QWidget()  # one row: the switch and the defaults button
        own = QtWidgets.QHBoxLayout(self.own_row)
        own.setContentsMargins(0, 0, 0, 0)
        own.addWidget(self.own_take, 1)
        own.addWidget(self.defaults_btn)
        form.addRow(self.own_row)
        form.addRow(self.prior_label)
        form.addRow(self.prior_note)
        prior_row = QtWidgets.QHBoxLayout()
        prior_row.addWidget(self.prior_btn, 1)
        prior_row.addWidget(self.label_map_btn)
        form.addRow(prior_row)
        form.addRow(self.build_here_btn)
        form.addRow(self.donor_note)
        form.addRow(self.donors)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addLayout(form)
        lay.addStretch(1)
        self.method.currentTextChanged.connect(self._method_changed)
        self.donors.itemSelectionChanged.connect(self._donors_changed)
        self._method_changed(self.method.currentText())

    def set_labels(self, labels: list[str]) -> None:
        self.labels = list(labels)
        self.set_donor_candidates(None)

    def set_donor_candidates(self, ranked: list[tuple[str, float]] | None) -> None:
        """Best donors first with their score (lower is better), or every marker when unranked."""
        keep = set(self.chosen_donors())
        self.donors.blockSignals(True)
        self.donors.clear()
        rows = ranked if ranked is not None else [(lab, None) for lab in self.labels]
        for label, score in rows:
            item = QtWidgets.QListWidgetItem(label if score is None else f"{label}   ({score:.1f})")
            item.setData(QtCore.Qt.ItemDataRole.UserRole, label)
            self.donors.addItem(item)
            item.setSelected(label in keep)
        self.donors.blockSignals(False)
        self._donors_changed()

    def reset_defaults(self) -> None:
        d = FillOptions()
        self.k.setValue(d.k)
        for name, control in self.weights.items():
            control.set_value(getattr(d, name))

    def weight(self, name: str) -> WeightControl:
        return self.weights[name]

    def set_prior_text(self, text: str) -> None:
        self.prior_label.setText(text)

    def set_prior_note(self, text: str, offer_build: str = "") -> None:
        """A line on why no prior serves this take; ``offer_build`` labels the build button ("" hides it)."""
        self.prior_note.setText(text)
        self.prior_note.setVisible(bool(text))
        self.build_here_btn.setText(offer_build or self.build_here_btn.text())
        self.build_here_btn.setVisible(bool(offer_build))

    def _method_changed(self, method: str) -> None:
        info = METHODS[method]
        prior = info.uses_prior
        knobs = (self.k, *self.weights.values(), self.defaults_btn, self.own_take, self.prior_btn)
        for w in (*knobs, self.label_map_btn):
            w.setEnabled(prior)
        self.donors.setEnabled(info.takes_donors)
        self.donor_note.setEnabled(info.takes_donors)
        # rows that do not apply to this method step aside: a short window keeps the rest in view
        for w in (self.k, *self.weights.values(), self.own_row):
            self.form.setRowVisible(w, prior)
        for w in (self.donor_note, self.donors):
            self.form.setRowVisible(w, info.takes_donors)
        self.method.setToolTip(f"{info.display}: {info.help}")
        self.method_changed.emit(method)

    def _donors_changed(self) -> None:
        chosen = self.chosen_donors()
        self.donor_note.setText("donors: " + (", ".join(chosen) if chosen else "automatic"))

    def chosen_donors(self) -> tuple[str, ...]:
        return tuple(i.data(QtCore.Qt.ItemDataRole.UserRole) for i in self.donors.selectedItems())

    def max_gap_frames(self) -> int | None:
        """The longest gap the fill-all actions fill, in frames (None: any length)."""
        return self.max_gap.value() or None

    def options(self, prior=None, label_map=()) -> FillOptions:
        method = self.method.currentText()
        donors = self.chosen_donors() if METHODS[method].takes_donors else ()
        return FillOptions(
            method=method,
            donors=donors or None,
            k=self.k.value(),
            w_pose=self.w_pose.value(),
            w_motion=self.w_motion.value(),
            w_smooth=self.w_smooth.value(),
            w_skeleton=self.w_skeleton.value(),
            self_prior=self.own_take.isChecked(),
            prior=prior,
            label_map=tuple(label_map),
        )

    # -- the fill's progress (drawn by ``action_bar``) -------------------------------------
    def set_busy(self, busy: bool) -> None:
        self.action_bar.set_busy(busy)

    def show_progress(self, fraction: float, message: str) -> None:
        self.action_bar.show_progress(fraction, message)

    @property
    def cancelling(self) -> bool:
        return self.action_bar.cancelling

    def show_cancelling(self) -> None:
        self.action_bar.show_cancelling()

    def save_state(self, s: AppSettings) -> None:
        s.set(keys.FILL_METHOD, self.method.currentText())
        s.set(keys.FILL_K, self.k.value())
        for name, control in self.weights.items():
            s.set(keys.WEIGHTS[name], control.value())
        s.set(keys.OWN_TAKE, self.own_take.isChecked())
        s.set(keys.MAX_GAP_FRAMES, self.max_gap.value())

    def restore_state(self, s: AppSettings) -> None:
        method = s.get(keys.FILL_METHOD)
        if method in METHODS:
            self.method.setCurrentText(method)
        self.k.setValue(s.get(keys.FILL_K))
        for name, control in self.weights.items():
            control.set_value(s.get(keys.WEIGHTS[name]))
        self.own_take.setChecked(s.get(keys.OWN_TAKE))
        self.max_gap.setValue(max(0, s.get(keys.MAX_GAP_FRAMES)))
