"""3-D view of the current frame: floor grid, markers, sticks, and the fill's neighbour poses.

Positions are shown in millimetres whatever the file's units, with z up as in the takes.
Neighbour poses (the database poses a prior fill was built from) are drawn as faint stick
figures, so the technician sees what the fill rests on. Where several actors share the take,
each has their own colour (markers and sticks) and their name above the head.
"""

from __future__ import annotations

import warnings

import numpy as np
import pyqtgraph.opengl as gl
from PySide6 import QtGui

from mocapfill_gui.engine.api import NeighbourTrace
from mocapfill_gui.gui.frame_axis import subject_colour

TO_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0}
VISIBLE = (0.85, 0.88, 0.95, 1.0)
FILLED = (0.25, 0.9, 0.35, 1.0)
STICK = (0.65, 0.7, 0.8, 0.9)
NEIGHBOUR = (1.0, 0.62, 0.2, 0.5)  # warm, so the database poses stand apart from the actor
SELECTED = (1.0, 1.0, 0.35, 0.55)


def stick_segments(pose: np.ndarray, sticks: np.ndarray) -> np.ndarray:
    """(2 * n_sticks_drawn, 3) endpoints for GL 'lines' mode, skipping sticks with a missing end."""
    if len(sticks) == 0:
        return np.zeros((0, 3), np.float32)
    a, b = pose[sticks[:, 0]], pose[sticks[:, 1]]
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    return np.stack([a[ok], b[ok]], axis=1).reshape(-1, 3).astype(np.float32)


class View3D(gl.GLViewWidget):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.setBackgroundColor((38, 40, 48))
        self.setMinimumSize(200, 150)
        self.positions: np.ndarray | None = None  # (F, M, 3) in mm, fills applied
        self.filled: np.ndarray | None = None  # (F, M) True where a shown sample is a fill
        self.sticks = np.zeros((0, 2), np.int64)
        self.subjects: list[str] = []
        self.subject_rgba = np.zeros((0, 4), np.float32)  # per marker: its actor's colour
        self.name_items: list = []  # one label per actor, above the head
        self.scale = 1.0
        self.frame = 0
        self.follow = False
        self.trace: NeighbourTrace | None = None
        self.neighbour_count = 0  # neighbour poses drawn for the current frame
        self.grid = gl.GLGridItem()
        self.grid.setSize(12000, 12000)
        self.grid.setSpacing(500, 500)
        self.grid.setColor((150, 150, 160, 90))
        self.addItem(self.grid)
        self.neighbours = gl.GLLinePlotItem(
            pos=np.zeros((0, 3)), mode="lines", color=NEIGHBOUR, width=1.5, antialias=True
        )
        self.neighbours.setGLOptions("translucent")
        self.addItem(self.neighbours)
        self.bones = gl.GLLinePlotItem(pos=np.zeros((0, 3)), mode="lines", color=STICK, width=2.0, antialias=True)
        self.addItem(self.bones)
        self.markers = gl.GLScatterPlotItem(pos=np.zeros((0, 3)), size=9, pxMode=True)
        self.markers.setGLOptions("translucent")
        self.addItem(self.markers)
        # the selected gap's marker, drawn larger behind its dot: the one under review
        self.selected_marker: int | None = None
        self.selected_group: list[int] = []
        self.highlight = gl.GLScatterPlotItem(pos=np.zeros((0, 3)), size=17, pxMode=True, color=SELECTED)
        self.highlight.setGLOptions("translucent")
        self.addItem(self.highlight)
        self.highlight_shown = False
        self.setCameraPosition(distance=5000, elevation=12, azimuth=-70)

    def set_take(
        self,
        positions: np.ndarray,
        filled: np.ndarray,
        sticks: list[tuple[int, int]],
        units: str,
        subjects: list[str] | None = None,
    ) -> None:
        self.scale = TO_MM.get(units, 1.0)
        self.positions, self.filled = positions, filled
        self.sticks = np.asarray(sticks, dtype=np.int64).reshape(-1, 2)
        self._set_subjects(list(subjects) if subjects is not None else [""] * positions.shape[1])
        self.trace = None
        self.selected_marker = None
        self.selected_group = []
        self.frame = 0
        self._centre_on_take()
        self.redraw()

    def _centre_on_take(self) -> None:
        """Camera on the actor at a body-sized distance; floor grid under the whole take."""
        p = self.positions
        if p is None or p.size == 0:
            return
        step = max(1, p.shape[0] // 200)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            pts = (p[::step] * self.scale).reshape(-1, 3)
            lo, hi = np.nanpercentile(pts, 2, axis=0), np.nanpercentile(pts, 98, axis=0)
            first = np.nanmedian(p[self._first_full_frame()] * self.scale, axis=0)
        if not (np.isfinite(lo).all() and np.isfinite(first).all()):
            return
        height = float(hi[2] - lo[2]) if hi[2] > lo[2] else 1800.0
        self.opts["center"] = QtGui.QVector3D(float(first[0]), float(first[1]), float(lo[2] + 0.55 * height))
        # the field of view is horizontal: a wide view needs more distance to show the whole body
        aspect = min(1.0, self.height() / max(self.width(), 1)) if self.width() > 50 else 0.65
        fit = 1.5 * height / (2 * np.tan(np.radians(self.opts["fov"]) / 2) * aspect)
        self.setCameraPosition(distance=float(np.clip(fit, 2500.0, 20000.0)))
        mid = (lo + hi) / 2
        size = float(max(hi[0] - lo[0], hi[1] - lo[1], 2000.0)) + 2000.0
        self.grid.resetTransform()
        self.grid.setSize(size, size)
        self.grid.translate(float(mid[0]), float(mid[1]), float(min(lo[2], 0.0)))

    def _set_subjects(self, subjects: list[str]) -> None:
        for item in self.name_items:
            self.removeItem(item)
        self.name_items = []
        self.subjects = subjects
        names = list(dict.fromkeys(s for s in subjects if s))
        rgba = np.tile(np.array(VISIBLE, np.float32), (len(subjects), 1))
        if len(names) > 1:
            for i, name in enumerate(names):
                colour = np.array([*(c / 255 for c in subject_colour(i)), 1.0], np.float32)
                rgba[[m for m, s in enumerate(subjects) if s == name]] = colour
                item = gl.GLTextItem(text=name, color=QtGui.QColor(*subject_colour(i)))
                item.subject = name
                self.addItem(item)
                self.name_items.append(item)
        self.subject_rgba = rgba

    def _place_names(self, pose: np.ndarray, ok: np.ndarray) -> None:
        for item in self.name_items:
            mine = ok & np.array([s == item.subject for s in self.subjects])
            if mine.any():
                top = pose[mine]
                at = np.array([top[:, 0].mean(), top[:, 1].mean(), top[:, 2].max() + 120.0])
                item.setData(pos=at.astype(np.float64))
                item.setVisible(True)
            else:
                item.setVisible(False)

    def _first_full_frame(self) -> int:
        ok = np.isfinite(self.positions).all(axis=2).mean(axis=1)
        return int(np.argmax(ok))

    def set_selected_marker(self, marker: int | None, group: list[int] | tuple[int, ...] = ()) -> None:
        """``marker`` under review; ``group``: the other markers selected with it (a body part)."""
        self.selected_marker = marker
        self.selected_group = [int(m) for m in group if m != marker]
        self.redraw()

    def set_trace(self, trace: NeighbourTrace | None) -> None:
        self.trace = trace
        self._draw_neighbours()

    def set_frame(self, frame: int) -> None:
        self.frame = int(frame)
        self.redraw()

    def redraw(self) -> None:
        if self.positions is None or not len(self.positions):
            return
        f = min(self.frame, self.positions.shape[0] - 1)
        pose = self.positions[f] * self.scale
        ok = np.isfinite(pose).all(axis=1)
        base = self.subject_rgba if len(self.subject_rgba) == len(ok) else np.tile(VISIBLE, (len(ok), 1))
        colours = np.where(self.filled[f][:, None], FILLED, base)[ok].astype(np.float32)
        self.markers.setData(pos=pose[ok].astype(np.float32), color=colours)
        self._place_names(pose, ok)
        m = self.selected_marker
        self.highlight_shown = m is not None and 0 <= m < len(ok) and bool(ok[m])
        marked = ([m] if self.highlight_shown else []) + [g for g in self.selected_group if 0 <= g < len(ok) and ok[g]]
        self.highlight.setData(pos=pose[marked].astype(np.float32) if marked else np.zeros((0, 3), np.float32))
        self.bones.setData(pos=stick_segments(pose, self.sticks), color=self._stick_colours(pose))
        if self.follow and ok.any():
            c = pose[ok].mean(axis=0)  # follow on the ground plane; height stays where the user put it
            self.opts["center"] = QtGui.QVector3D(float(c[0]), float(c[1]), self.opts["center"].z())
            self.update()
        self._draw_neighbours()

    def _stick_colours(self, pose: np.ndarray):
        """One colour for every stick, or per-vertex colours by actor where several share the take."""
        if not self.name_items or len(self.sticks) == 0:
            return STICK
        a, b = pose[self.sticks[:, 0]], pose[self.sticks[:, 1]]
        ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
        rgba = self.subject_rgba[self.sticks[ok, 0]] * np.array([0.8, 0.8, 0.8, 0.9], np.float32)
        return np.repeat(rgba, 2, axis=0) if len(rgba) else STICK

    def _draw_neighbours(self) -> None:
        t = self.trace
        segs = np.zeros((0, 3), np.float32)
        self.neighbour_count = 0
        if t is not None and t.poses is not None:
            row = self.frame - t.start
            if 0 <= row < t.poses.shape[0]:
                poses = np.asarray(t.poses[row], dtype=np.float64) * self.scale  # (k, M, 3)
                parts = [stick_segments(p, self.sticks) for p in poses]
                self.neighbour_count = sum(1 for s in parts if len(s))
                if parts:
                    segs = np.concatenate(parts)
        self.neighbours.setData(pos=segs if len(segs) else np.zeros((0, 3), np.float32))

    def grab_image(self) -> QtGui.QImage:
        return self.grabFramebuffer()
