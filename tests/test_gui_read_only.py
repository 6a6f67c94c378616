"""A take another instance is reviewing opens read-only: the window says so and who holds it,
and refuses fills and decisions with a message; nothing of the holder's review changes."""

from __future__ import annotations

import os
import subprocess
import sys
import threading

import pytest

from gui_helpers import save_shot
from test_review_lock import LOCK_NAME, REPO, _files, _start_holder

pytestmark = pytest.mark.gui


def test_read_only_review_shows_the_holder_and_refuses_decisions(qtbot, make_window, gui_env, cut_take):
    proc, folder, _ = _start_holder(cut_take)
    try:
        before = _files(folder)
        w = make_window()
        assert w.files.open_take(cut_take)
        assert w.state.read_only and w.state.store.folder == folder
        assert "[read-only]" in w.windowTitle()
        assert w.status_lock.isVisible() and str(proc.pid) in w.status_lock.text()
        assert [t for _, t, _ in gui_env.messages] == ["Opened read-only"]
        assert str(proc.pid) in gui_env.messages[0][2]
        save_shot(w, "read_only_review.png")
        w.review.select_gap(w.state.session.gaps[-1])
        gui_env.messages.clear()
        assert not w.review.accept() and not w.review.reject()
        assert w.fill_flow.fill_selected() is None and w.fill_flow.fill_pending() is None
        assert [t for _, t, _ in gui_env.messages] == ["Review is read-only"] * 4
        assert w.undo_stack.count() == 0
        w.close()
        assert _files(folder) == before and (folder / LOCK_NAME).exists()
    finally:
        proc.kill()
        proc.wait(10)


def test_a_window_that_closes_hands_the_review_over(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    assert w.files.open_take(cut_take) and not w.state.read_only
    folder = w.state.store.folder
    code = "import sys; from mocapfill_gui.review.lock import ReviewLock; print(ReviewLock.acquire(sys.argv[1]).held)"
    env = dict(os.environ, PYTHONPATH=str(REPO))

    def other_instance_writes() -> bool:
        out = subprocess.run([sys.executable, "-c", code, str(folder)], capture_output=True, text=True, env=env)
        return out.stdout.strip() == "True"

    assert not other_instance_writes()
    w.close()
    assert other_instance_writes()


def _other_instance_writes(folder) -> bool:
    """Whether another process could take the review's lock now (and so write the review)."""
    code = "import sys; from mocapfill_gui.review.lock import ReviewLock; print(ReviewLock.acquire(sys.argv[1]).held)"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    out = subprocess.run([sys.executable, "-c", code, str(folder)], capture_output=True, text=True, env=env)
    return out.stdout.strip() == "True"


@pytest.fixture
def slow_disk(monkeypatch):
    """Candidates reach the review folder only when the test says so (a slow network share), and
    closing waits far less than that: the fill's worker still writes when the window lets go."""
    from mocapfill_gui.gui.window import main_window
    from mocapfill_gui.review.store import ReviewStore

    writing, go_on = threading.Event(), threading.Event()
    real = ReviewStore.prewrite

    def prewrite(self, c):
        writing.set()
        go_on.wait(60)
        return real(self, c)

    monkeypatch.setattr(ReviewStore, "prewrite", prewrite)
    monkeypatch.setattr(main_window, "CLOSE_WAIT_MS", 200)
    yield writing, go_on
    go_on.set()


def _fill_that_is_writing(w, take, writing):
    assert w.files.open_take(take)
    store = w.state.store
    w.fill_panel.method.setCurrentText("linear")
    assert w.fill_flow.fill_pending() is not None
    assert writing.wait(30), "the fill never wrote a candidate"
    return store


def test_close_keeps_the_lock_while_a_fill_writes(qtbot, make_window, cut_take, slow_disk):
    writing, go_on = slow_disk
    w = make_window()
    store = _fill_that_is_writing(w, cut_take, writing)
    w.close()
    try:  # the worker still writes: nobody else may write the review yet
        assert not store.read_only and not _other_instance_writes(store.folder)
    finally:
        go_on.set()
    qtbot.waitUntil(lambda: store.read_only, timeout=30000)  # given up as the worker ends
    assert _other_instance_writes(store.folder)


def test_next_take_keeps_the_old_lock_while_writing(qtbot, make_window, cut_take, slow_disk, vendor_path):
    writing, go_on = slow_disk
    w = make_window()
    store = _fill_that_is_writing(w, cut_take, writing)
    assert w.files.open_take(vendor_path("Optotrak.c3d"))  # the fill is cancelled; its worker still writes
    try:
        assert w.state.store is not store and not store.read_only and not _other_instance_writes(store.folder)
    finally:
        go_on.set()
    qtbot.waitUntil(lambda: store.read_only, timeout=30000)
    assert _other_instance_writes(store.folder)
