"""3-D view of the current frame: floor grid, markers, sticks, trails and the fill's neighbour poses.

Positions are shown in millimetres whatever the file's units, with z up as in the takes.
Filled markers show their state (candidate orange, accepted green, as on the timeline), and so
do the sticks through them; a filled stick off its median length is red (``bones``). The other
candidate of a gap (B, kept to compare) is a violet dot. The selected marker leaves a trail
through the gap (every selected marker's on request): real data in its own colour, fills in
their state's colour. Hover a marker for its label, click it to review its gap; "frame the
gap" centres the camera on the selected markers. Neighbour poses (the database poses a prior
fill was built from) are faint figures weighted by their kernel weight, the heaviest few
overlaid on the actor, or drawn side by side (``neighbour_grid``) when the view is set so.
Where several actors share the take, each has their own colour and their name above the head.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pyqtgraph.opengl as gl
from OpenGL import GL
from PySide6 import QtCore, QtGui

from mocapfill_gui.engine import NeighbourTrace
from mocapfill_gui.gui.style import (
    ACCEPTED_RGBA,
    CANDIDATE_RGBA,
    NEIGHBOUR,
    OTHER_RGBA,
    SELECTED,
    STICK,
    VISIBLE,
    subject_colour,
)
from mocapfill_gui.gui.view3d import camera
from mocapfill_gui.gui.view3d.bones import ACCEPTED_FILL, BONE_TOLERANCE, CANDIDATE_FILL, NO_FILL, Figure, figure
from mocapfill_gui.gui.view3d.pick import nearest, project

__all__ = ["ACCEPTED_FILL", "CANDIDATE_FILL", "NEIGHBOUR_MODES", "NO_FILL", "Source", "View3D", "stick_segments"]

TO_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0}
CLICK_SLOP_PX = 4  # a press and release closer than this is a click, not an orbit
NEIGHBOUR_MODES = ("overlay", "side", "off")
MAX_OVERLAID = 8  # neighbour poses overlaid on the actor: the heaviest; more bury the limb under review
OWN_FRAMES = " (own frames)"  # how the prior names the take's own frames as a source


class Source(NamedTuple):
    """Where a neighbour pose comes from: its take and the frame in it."""

    take: str
    frame: int

    def __str__(self) -> str:
        return f"{self.take} frame {self.frame}"


NO_RGBA = np.zeros((0, 4), np.float32)


def vertex_rgba(rgba: np.ndarray) -> np.ndarray:
    """Per-vertex colours for a line item, empty as an empty array, never a single colour: pyqtgraph's
    line item uploads a colour set as an array at its next paint, and an array replaced by one colour
    before that paint fails there ('tuple' object has no attribute 'nbytes')."""
    return np.ascontiguousarray(rgba, np.float32) if len(rgba) else NO_RGBA


def stick_segments(pose: np.ndarray, sticks: np.ndarray) -> np.ndarray:
    """(2 * n_sticks_drawn, 3) endpoints for GL 'lines' mode, skipping sticks with a missing end."""
    if len(sticks) == 0:
        return np.zeros((0, 3), np.float32)
    a, b = pose[sticks[:, 0]], pose[sticks[:, 1]]
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    return np.stack([a[ok], b[ok]], axis=1).reshape(-1, 3).astype(np.float32)


def _label_font() -> QtGui.QFont:
    f = QtGui.QFont()
    f.setPointSizeF(10.0)
    f.setBold(True)  # read against the grid and the sticks
    return f


class View3D(gl.GLViewWidget):
    marker_clicked = QtCore.Signal(int)  # a marker was clicked (not dragged over)
    hover_changed = QtCore.Signal(str)  # the label under the cursor ("" none)
    drawn = QtCore.Signal()  # the frame or what is shown changed (the side-by-side neighbours follow)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setBackgroundColor((38, 40, 48))
        self.setMinimumSize(140, 150)  # side by side at 1024 px: the view and the grid share 300 px
        self.setMouseTracking(True)  # hover names the marker under the cursor
        self.positions: np.ndarray | None = None  # (F, M, 3) in the take's units, fills applied
        self.filled: np.ndarray | None = None  # (F, M) True where a shown sample is a fill
        self.fill_kind: np.ndarray | None = None  # (F, M) int8: NO_FILL, CANDIDATE_FILL, ACCEPTED_FILL
        self.labels: list[str] = []
        self.sticks = np.zeros((0, 2), np.int64)
        self.subjects: list[str] = []
        self.subject_rgba = np.zeros((0, 4), np.float32)  # per marker: its actor's colour
        self.name_items: list = []  # one label per actor, above the head
        self.scale = 1.0
        self.frame = 0
        self.follow = False
        self.trace: NeighbourTrace | None = None
        self.neighbour_mode = "overlay"
        self.neighbour_count = 0  # neighbour poses drawn overlaid for the current frame
        self.trail_span: tuple[int, int] | None = None  # frames of the selected gap with a margin
        self.others: dict[int, list[tuple[int, np.ndarray]]] = {}  # marker -> (start, values) of B candidates
        self.trail_all = False  # trail every selected marker, not only the one under review
        self.trail_segments = 0  # segments of the trail drawn (for tests)
        self.bone_medians: np.ndarray | None = None  # (n_sticks,) each stick's median length in the take, mm
        self.bone_tolerance = BONE_TOLERANCE
        self.figure = Figure()  # the sticks drawn for the current frame
        self.focus: list[int] = []  # markers the camera was framed on (follow keeps them centred)
        self.first_frame = 0  # the file's number of frame 0 (the take's own frames as neighbours)
        self.hover_marker: int | None = None
        self.hover_text = ""
        self._press: QtCore.QPointF | None = None
        self.grid = gl.GLGridItem()
        self.grid.setSize(12000, 12000)
        self.grid.setSpacing(500, 500)
        self.grid.setColor((150, 150, 160, 90))
        self.addItem(self.grid)
        self.neighbours = gl.GLLinePlotItem(
            pos=np.zeros((0, 3)), mode="lines", color=NEIGHBOUR, width=1.5, antialias=True
        )
        # blended without writing depth: the actor's sticks drawn after them stay in front
        self.neighbours.setGLOptions(
            {GL.GL_DEPTH_TEST: False, GL.GL_BLEND: True, "glBlendFunc": (GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)}
        )
        self.addItem(self.neighbours)
        self.bones = gl.GLLinePlotItem(pos=np.zeros((0, 3)), mode="lines", color=STICK, width=2.0, antialias=True)
        self.addItem(self.bones)
        # sticks through filled markers: wider, in the fill's state colour (red: off their length)
        self.fill_bones = gl.GLLinePlotItem(pos=np.zeros((0, 3)), mode="lines", width=4.0, antialias=True)
        self.addItem(self.fill_bones)
        self.trail = gl.GLLinePlotItem(pos=np.zeros((0, 3)), mode="lines", width=2.0, antialias=True)
        self.trail.setGLOptions("translucent")
        self.addItem(self.trail)
        self.markers = gl.GLScatterPlotItem(pos=np.zeros((0, 3)), size=9, pxMode=True)
        self.markers.setGLOptions("translucent")
        self.addItem(self.markers)
        self.other_dots = gl.GLScatterPlotItem(pos=np.zeros((0, 3)), size=8, pxMode=True, color=OTHER_RGBA)
        self.other_dots.setGLOptions("translucent")
        self.addItem(self.other_dots)
        # the selected gap's marker (and the rest of its group), drawn larger behind its dot
        self.selected_marker: int | None = None
        self.selected_group: list[int] = []
        self.highlight = gl.GLScatterPlotItem(pos=np.zeros((0, 3)), size=17, pxMode=True, color=SELECTED)
        self.highlight.setGLOptions("translucent")
        self.addItem(self.highlight)
        self.highlight_shown = False
        self.hover_label = gl.GLTextItem(text="", color=QtGui.QColor(255, 255, 190), font=_label_font())
        self.selected_label = gl.GLTextItem(text="", color=QtGui.QColor(255, 255, 120), font=_label_font())
        for item in (self.hover_label, self.selected_label):
            self.addItem(item)
        self.setCameraPosition(distance=5000, elevation=12, azimuth=-70)

    def set_take(
        self,
        positions: np.ndarray,
        filled: np.ndarray,
        sticks: list[tuple[int, int]],
        units: str,
        subjects: list[str] | None = None,
        fill_kind: np.ndarray | None = None,
        labels: list[str] | None = None,
        bone_medians: np.ndarray | None = None,
        first_frame: int = 0,
    ) -> None:
        """``bone_medians``: each stick's median length in the take (its unit), to judge filled sticks by."""
        self.scale = TO_MM.get(units, 1.0)
        self.first_frame = int(first_frame)
        self.positions, self.filled = positions, filled
        self.fill_kind = fill_kind
        self.labels = list(labels) if labels is not None else [str(i) for i in range(positions.shape[1])]
        self.sticks = np.asarray(sticks, dtype=np.int64).reshape(-1, 2)
        self.bone_medians = None if bone_medians is None else np.asarray(bone_medians, dtype=float) * self.scale
        self.focus = []
        self._set_subjects(list(subjects) if subjects is not None else [""] * positions.shape[1])
        self.trace = None
        self.selected_marker = None
        self.selected_group = []
        self.trail_span, self.others = None, {}
        self.hover_marker, self.hover_text = None, ""
        self.frame = 0
        self._centre_on_take()
        self.redraw()

    def _centre_on_take(self) -> None:
        if self.positions is not None:
            camera.centre_on_take(self, self.positions, self.scale, self.grid)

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

    # -- what is shown -------------------------------------------------------------------
    def set_selected_marker(self, marker: int | None, group: list[int] | tuple[int, ...] = ()) -> None:
        """``marker`` under review; ``group``: the other markers selected with it (a body part)."""
        self.selected_marker = marker
        self.selected_group = [int(m) for m in group if m != marker]
        self.focus = []  # the camera follows the actor again until the new gap is framed
        self.redraw()

    def set_bone_tolerance(self, tolerance: float) -> None:
        """A filled stick whose length is off its median by more than this fraction is red."""
        self.bone_tolerance = float(tolerance)
        self.redraw()

    def set_trail_all(self, on: bool) -> None:
        self.trail_all = bool(on)
        self.redraw()

    def frame_gap(self) -> bool:
        """Centre and zoom on the selected markers as drawn at the playhead (where the gap is
        not filled, where they were last seen around it); follow then keeps them centred."""
        markers = self.group_markers()
        if self.positions is None or not markers:
            return False
        # with the markers their sticks join them to: the limb around the gap, not a point
        joined = self.sticks[np.isin(self.sticks, markers).any(axis=1)].ravel().tolist()
        around = list(dict.fromkeys([*markers, *(int(m) for m in joined)]))
        f = min(self.frame, self.positions.shape[0] - 1)
        pts = self.positions[f, around] * self.scale
        if not np.isfinite(pts[: len(markers)]).all(axis=1).any():
            pts = self._near_frame(around, f)
        if not len(pts) or not camera.frame_points(self, pts[: len(markers)], pts[len(markers) :]):
            return False
        self.focus = markers
        self.redraw()
        return True

    def _near_frame(self, markers: list[int], f: int) -> np.ndarray:
        """The markers at the frame nearest ``f`` where any of them is drawn (a gap not filled yet)."""
        assert self.positions is not None
        seen = np.isfinite(self.positions[:, markers]).all(axis=2).any(axis=1)
        frames = np.flatnonzero(seen)
        if not len(frames):
            return np.zeros((0, 3))
        near = int(frames[np.argmin(np.abs(frames - f))])
        return self.positions[near, markers] * self.scale

    def set_trace(self, trace: NeighbourTrace | None) -> None:
        """The neighbour poses of the gap on screen: made (or read from the autosave) now if the
        fill left them for later, and held only while it is shown (``api.LazyPoses``)."""
        if self.trace is not None and trace is not None and trace.posing is not None:
            if self.trace.start == trace.start and self.trace.block_key == trace.block_key:
                trace = replace(trace, poses=None, block=self.trace.block, posing=None)  # made already
        self.trace = trace.posed() if trace is not None else None
        self._draw_neighbours()
        self.drawn.emit()

    def set_neighbour_mode(self, mode: str) -> None:
        """ "overlay" (on the actor), "side" (side by side, drawn by the neighbour grid) or "off"."""
        self.neighbour_mode = mode if mode in NEIGHBOUR_MODES else "overlay"
        self._draw_neighbours()
        self.drawn.emit()

    def set_trail(self, span: tuple[int, int] | None, others: dict[int, list[tuple[int, np.ndarray]]] | None = None):
        """Trail the selected markers over frames ``span``; ``others``: their gaps' B candidates."""
        self.trail_span = span
        self.others = dict(others or {})
        self.redraw()

    def set_frame(self, frame: int) -> None:
        self.frame = int(frame)
        self.redraw()

    def group_markers(self) -> list[int]:
        """The marker under review and the others selected with it."""
        m = self.selected_marker
        return ([m] if m is not None else []) + [g for g in self.selected_group if g != m]

    def trail_markers(self) -> list[int]:
        """Whose trails are drawn: the marker under review, or every selected one (``trail_all``)."""
        group = self.group_markers()
        return group if self.trail_all else group[:1]

    def redraw(self) -> None:
        if self.positions is None or not len(self.positions):
            return
        f = min(self.frame, self.positions.shape[0] - 1)
        pose = self.positions[f] * self.scale
        ok = np.isfinite(pose).all(axis=1)
        base = self.subject_rgba if len(self.subject_rgba) == len(ok) else np.tile(VISIBLE, (len(ok), 1))
        colours = np.array(base, np.float32)
        kind = self._kind(f)
        colours[kind == CANDIDATE_FILL] = CANDIDATE_RGBA
        colours[kind == ACCEPTED_FILL] = ACCEPTED_RGBA
        self.markers.setData(pos=pose[ok].astype(np.float32), color=colours[ok])
        self._place_names(pose, ok)
        m = self.selected_marker
        self.highlight_shown = m is not None and 0 <= m < len(ok) and bool(ok[m])
        marked = ([m] if self.highlight_shown else []) + [g for g in self.selected_group if 0 <= g < len(ok) and ok[g]]
        self.highlight.setData(pos=pose[marked].astype(np.float32) if marked else np.zeros((0, 3), np.float32))
        multi = self.subject_rgba if self.name_items else None
        self.figure = figure(pose, self.sticks, kind, self.bone_medians, self.bone_tolerance, multi)
        fig = self.figure
        self.bones.setData(pos=fig.seen, color=vertex_rgba(fig.seen_rgba if len(fig.seen) else NO_RGBA))
        self.fill_bones.setData(pos=fig.filled, color=vertex_rgba(fig.filled_rgba if len(fig.filled) else NO_RGBA))
        self._draw_other_dots(f)
        self._draw_trail()
        self._place_label(self.selected_label, m if self.highlight_shown else None, pose)
        self._place_label(self.hover_label, self.hover_marker if self.hover_marker != m else None, pose)
        if self.follow and ok.any():
            focus = [i for i in self.focus if 0 <= i < len(ok) and ok[i]]
            if focus:  # the framed gap stays centred, at the zoom it was framed at
                c = pose[focus].mean(axis=0)
                self.opts["center"] = QtGui.QVector3D(float(c[0]), float(c[1]), float(c[2]))
            else:  # follow on the ground plane; height stays where the user put it
                c = pose[ok].mean(axis=0)
                self.opts["center"] = QtGui.QVector3D(float(c[0]), float(c[1]), self.opts["center"].z())
            self.update()
        self._draw_neighbours()
        self.drawn.emit()

    def _kind(self, f: int) -> np.ndarray:
        if self.fill_kind is not None and self.fill_kind.shape[0] > f:
            return self.fill_kind[f]
        n = self.positions.shape[1] if self.positions is not None else 0
        filled = self.filled[f] if self.filled is not None else np.zeros(n, np.bool_)
        return np.where(filled, ACCEPTED_FILL, NO_FILL)

    def _place_label(self, item, marker: int | None, pose: np.ndarray) -> None:
        if marker is None or not 0 <= marker < len(pose) or not np.isfinite(pose[marker]).all():
            item.setData(text="")
            return
        item.setData(text=self._label(marker), pos=(pose[marker] + np.array([30.0, 0.0, 40.0])).astype(np.float64))

    def _label(self, marker: int) -> str:
        return self.labels[marker] if 0 <= marker < len(self.labels) else str(marker)

    def _draw_other_dots(self, f: int) -> None:
        """Where each selected gap's other candidate (B) puts its marker in this frame."""
        pts = [
            vals[f - start] for ranges in self.others.values() for start, vals in ranges if 0 <= f - start < len(vals)
        ]
        arr = np.asarray(pts, np.float64).reshape(-1, 3) * self.scale
        self.other_dots.setData(pos=arr.astype(np.float32) if len(arr) else np.zeros((0, 3), np.float32))

    def _draw_trail(self) -> None:
        """The selected markers' paths over the span: real data in their colour, fills in their
        state's colour, B candidates in violet; one GL item, segments with both ends known."""
        segs: list[np.ndarray] = []
        cols: list[np.ndarray] = []
        span = self.trail_span
        if span is not None and self.positions is not None:
            lo, hi = max(span[0], 0), min(span[1], self.positions.shape[0])
            for m in self.trail_markers():
                if not 0 <= m < self.positions.shape[1] or hi - lo < 2:
                    continue
                path = self.positions[lo:hi, m] * self.scale
                kind = self.fill_kind[lo:hi, m] if self.fill_kind is not None else np.zeros(hi - lo, np.int8)
                base = np.array(self.subject_rgba[m] if m < len(self.subject_rgba) else VISIBLE, np.float32)
                base[3] = 0.75
                seg_kind = np.maximum(kind[:-1], kind[1:])
                rgba = np.tile(base, (len(seg_kind), 1))
                rgba[seg_kind == CANDIDATE_FILL] = CANDIDATE_RGBA
                rgba[seg_kind == ACCEPTED_FILL] = ACCEPTED_RGBA
                self._add_path(path, rgba, segs, cols)
                for start, vals in self.others.get(m, []):  # joined to the data at both borders
                    a, b = max(start - 1, 0), min(start + len(vals) + 1, self.positions.shape[0])
                    b_path = self.positions[a:b, m].astype(np.float64)
                    b_path[start - a : start - a + len(vals)] = vals
                    b_path *= self.scale
                    self._add_path(b_path, np.tile(np.array(OTHER_RGBA, np.float32), (len(b_path) - 1, 1)), segs, cols)
        if segs:
            pos, colour = np.concatenate(segs), np.concatenate(cols)
        else:
            pos, colour = np.zeros((0, 3), np.float32), np.zeros((0, 4), np.float32)
        self.trail_segments = len(pos) // 2
        self.trail.setData(pos=pos, color=vertex_rgba(colour))

    @staticmethod
    def _add_path(path: np.ndarray, rgba: np.ndarray, segs: list, cols: list) -> None:
        if len(path) < 2:
            return
        a, b = path[:-1], path[1:]
        ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
        if ok.any():
            segs.append(np.stack([a[ok], b[ok]], axis=1).reshape(-1, 3).astype(np.float32))
            cols.append(np.repeat(rgba[ok], 2, axis=0).astype(np.float32))

    def neighbour_poses(self) -> tuple[np.ndarray, np.ndarray, list[Source]] | None:
        """The current frame's neighbour poses (k, M, 3) in mm, their weights and where each comes from."""
        t = self.trace
        if t is None or t.poses is None:
            return None
        row = self.frame - t.start
        if not 0 <= row < t.poses.shape[0]:
            return None
        poses = np.asarray(t.poses[row], dtype=np.float64) * self.scale
        names = [self._source(t.sources, int(i), int(fr)) for i, fr in zip(t.take_index[row], t.frame[row])]
        return poses, np.asarray(t.weight[row], dtype=np.float64), names

    def _source(self, sources: list[str], i: int, frame: int) -> Source:
        """A database take's frames count from its start; the take's own frames are numbered as in its file."""
        name = sources[i] if 0 <= i < len(sources) else "?"
        if name.endswith(OWN_FRAMES):
            return Source(name[: -len(OWN_FRAMES)] + " (this take)", frame + self.first_frame)
        return Source(Path(name).stem if name != "?" else name, frame)

    def _draw_neighbours(self) -> None:
        segs, cols = [], []
        self.neighbour_count = 0
        got = self.neighbour_poses() if self.neighbour_mode == "overlay" else None
        if got is not None:
            poses, weight, _ = got
            top = float(weight.max()) if len(weight) and weight.max() > 0 else 1.0
            for i in np.argsort(-weight)[:MAX_OVERLAID]:
                p, w = poses[i], weight[i]
                s = stick_segments(p, self.sticks)
                if len(s):
                    self.neighbour_count += 1
                    segs.append(s)  # the heavier a neighbour weighs in the fill, the more it shows
                    alpha = 0.03 + 0.22 * float(w) / top  # lighter than the actor: the fill stays in front
                    cols.append(np.tile(np.array([*NEIGHBOUR[:3], alpha], np.float32), (len(s), 1)))
        if segs:
            self.neighbours.setData(pos=np.concatenate(segs), color=np.concatenate(cols))
        else:
            self.neighbours.setData(pos=np.zeros((0, 3), np.float32), color=NO_RGBA)

    # -- hover and click -----------------------------------------------------------------
    def marker_at(self, x: float, y: float) -> int | None:
        """The marker drawn nearest the widget position (x, y), within a few pixels."""
        if self.positions is None or not len(self.positions):
            return None
        f = min(self.frame, self.positions.shape[0] - 1)
        pose = self.positions[f] * self.scale
        idx = np.flatnonzero(np.isfinite(pose).all(axis=1))
        if not len(idx):
            return None
        hit = nearest(project(self, pose[idx]), x, y)
        return int(idx[hit]) if hit is not None else None

    def screen_position(self, marker: int) -> QtCore.QPointF | None:
        """Where ``marker`` is drawn in this frame (widget pixels), None when it is not."""
        if self.positions is None:
            return None
        p = self.positions[min(self.frame, self.positions.shape[0] - 1), marker] * self.scale
        if not np.isfinite(p).all():
            return None
        xy = project(self, p[None])[0]
        return QtCore.QPointF(float(xy[0]), float(xy[1])) if np.isfinite(xy).all() else None

    def _hover(self, pos: QtCore.QPointF) -> None:
        m = self.marker_at(pos.x(), pos.y())
        text = self._label(m) if m is not None else ""
        if m != self.hover_marker:
            self.hover_marker, self.hover_text = m, text
            self.setToolTip(text)
            self.redraw()
            self.hover_changed.emit(text)

    def mousePressEvent(self, ev) -> None:
        self._press = ev.position()
        super().mousePressEvent(ev)

    def mouseMoveEvent(self, ev) -> None:
        if ev.buttons() == QtCore.Qt.MouseButton.NoButton:
            self._hover(ev.position())
            return
        super().mouseMoveEvent(ev)

    def mouseReleaseEvent(self, ev) -> None:
        press, self._press = self._press, None
        if ev.button() == QtCore.Qt.MouseButton.LeftButton and press is not None:
            d = ev.position() - press
            if abs(d.x()) + abs(d.y()) <= CLICK_SLOP_PX:
                m = self.marker_at(ev.position().x(), ev.position().y())
                if m is not None:
                    self.marker_clicked.emit(m)
        super().mouseReleaseEvent(ev)

    def leaveEvent(self, ev) -> None:
        if self.hover_marker is not None:
            self.hover_marker, self.hover_text = None, ""
            self.redraw()
            self.hover_changed.emit("")
        super().leaveEvent(ev)

    def grab_image(self) -> QtGui.QImage:
        return self.grabFramebuffer()
