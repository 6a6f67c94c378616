"""A take another instance is reviewing opens read-only: the window says so and who holds it,
and refuses fills and decisions with a message; nothing of the holder's review changes."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from gui_helpers import save_shot
from test_review_lock import LOCK_NAME, REPO, _files, _start_holder

pytestmark = pytest.mark.gui


def test_read_only_review_shows_the_holder_and_refuses_decisions(qtbot, make_window, gui_env, cut_take):
    proc, folder, _ = _start_holder(cut_take)
    try:
        before = _files(folder)
        w = make_window()
        assert w.open_take(cut_take)
        assert w.read_only and w.store.folder == folder
        assert "[read-only]" in w.windowTitle()
        assert w.status_lock.isVisible() and str(proc.pid) in w.status_lock.text()
        assert [t for _, t, _ in gui_env.messages] == ["Opened read-only"]
        assert str(proc.pid) in gui_env.messages[0][2]
        save_shot(w, "read_only_review.png")
        w.select_gap(w.session.gaps[-1])
        gui_env.messages.clear()
        assert not w.accept() and not w.reject()
        assert w.fill_selected() is None and w.fill_pending() is None
        assert [t for _, t, _ in gui_env.messages] == ["Review is read-only"] * 4
        assert w.undo_stack.count() == 0
        w.close()
        assert _files(folder) == before and (folder / LOCK_NAME).exists()
    finally:
        proc.kill()
        proc.wait(10)


def test_a_window_that_closes_hands_the_review_over(qtbot, make_window, gui_env, cut_take):
    w = make_window()
    assert w.open_take(cut_take) and not w.read_only
    folder = w.store.folder
    code = "import sys; from mocapfill_gui.review.lock import ReviewLock; print(ReviewLock.acquire(sys.argv[1]).held)"
    env = dict(os.environ, PYTHONPATH=str(REPO))

    def other_instance_writes() -> bool:
        out = subprocess.run([sys.executable, "-c", code, str(folder)], capture_output=True, text=True, env=env)
        return out.stdout.strip() == "True"

    assert not other_instance_writes()
    w.close()
    assert other_instance_writes()
