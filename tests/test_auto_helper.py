"""Auto with its second process (engine/auto/helper_process.py): the same fills as alone, whatever
the helper does (works, never starts, dies, fails a job), and Cancel leaves no process behind."""

from __future__ import annotations

import sys
import threading

import numpy as np
import psutil
import pytest

from conftest import VENDORS, data_file
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import Cancelled, FillContext, FillOptions, GapFill
from mocapfill_gui.engine.auto import helper_process, schedule
from mocapfill_gui.engine.dispatch import fill_gaps


@pytest.fixture(scope="module")
def vicon():
    take = load_take(data_file(VENDORS, "Vicon.c3d"))
    return FillContext.from_take(take), find_gaps(take.positions).gaps


@pytest.fixture(scope="module")
def alone(vicon):
    ctx, gaps = vicon
    mp = pytest.MonkeyPatch()
    mp.setenv(helper_process.ENV_SWITCH, "0")
    try:
        return fill_gaps(ctx, gaps, FillOptions(method="auto"))
    finally:
        mp.undo()


@pytest.fixture
def helped(monkeypatch):
    """Every auto run gets the helper, and what each one did is recorded."""
    monkeypatch.setattr(helper_process, "MIN_GAPS", 1)
    monkeypatch.delenv(helper_process.ENV_SWITCH, raising=False)
    made: list[helper_process.Helper] = []
    real = helper_process.Helper

    def recording(*a, **k):
        h = real(*a, **k)
        made.append(h)
        return h

    monkeypatch.setattr(helper_process, "Helper", recording)
    return made


def _all_ended(helpers) -> bool:
    return all(h._proc.poll() is not None and not psutil.pid_exists(h._proc.pid) for h in helpers)


def _same(a, b):
    assert [o.gap for o in a] == [o.gap for o in b]
    for x, y in zip(a, b):
        assert type(x) is type(y) and x.method == y.method
        if isinstance(x, GapFill):
            assert (
                np.array_equal(x.values, y.values)
                and x.quality == y.quality
                and x.params == y.params
                and x.auto == y.auto
            )


@pytest.mark.parametrize("split", [False, True], ids=["whole-jobs", "split-jobs"])
@pytest.mark.slow
def test_the_second_process_gives_the_same_fills_to_the_bit(vicon, alone, helped, monkeypatch, split):
    ctx, gaps = vicon
    if split:  # every batch's methods as real fills, then one job per test round
        monkeypatch.setattr(schedule, "SPLIT_GROUPS", 1)
    shown: list = []
    out = fill_gaps(ctx, gaps, FillOptions(method="auto"), partial=lambda new, done: shown.extend(new))
    assert helped and sum(h.jobs_done for h in helped) > 0  # it did take part (once per actor of the take)
    _same(alone, out)
    latest = {o.gap: o for o in shown}
    _same(out, [latest[g] for g in gaps])  # the candidates handed over end where the run ends
    assert _all_ended(helped)


@pytest.mark.parametrize(
    "helper_code",
    [
        "import sys; sys.exit(3)",  # never starts
        # starts, then every job fails inside it
        "from mocapfill_gui.engine.auto import helper_process as h; h.CheapRunner.run = lambda *a: 1 / 0; h.main()",
        # starts, then dies in the middle of its first job
        "import os; from mocapfill_gui.engine.auto import helper_process as h; "
        "h.CheapRunner.run = lambda *a: os._exit(9); h.main()",
    ],
    ids=["never-starts", "fails-jobs", "dies"],
)
@pytest.mark.slow
def test_whatever_the_second_process_does_the_fills_are_the_same(vicon, alone, helped, monkeypatch, helper_code):
    ctx, gaps = vicon
    monkeypatch.setattr(helper_process, "command", lambda: [sys.executable, "-c", helper_code])
    out = fill_gaps(ctx, gaps, FillOptions(method="auto"))
    assert helped and all(h.jobs_done == 0 for h in helped)
    _same(alone, out)
    assert _all_ended(helped)


@pytest.mark.slow
def test_cancel_stops_both_processes(vicon, helped, monkeypatch):
    ctx, gaps = vicon
    stop = threading.Event()
    real_take = schedule._Shared.take

    def take(self, wait=False):  # Cancel as soon as the helper has a job in hand
        job = real_take(self, wait)
        if job is not None and threading.current_thread().name == "auto helper feed":
            stop.set()
        return job

    monkeypatch.setattr(schedule._Shared, "take", take)
    with pytest.raises(Cancelled):
        fill_gaps(ctx, gaps, FillOptions(method="auto"), cancel=stop.is_set)
    assert stop.is_set() and helped
    assert _all_ended(helped)  # the helper was killed, not left running


def test_no_second_process_where_it_would_not_pay_or_is_switched_off(monkeypatch):
    monkeypatch.delenv(helper_process.ENV_SWITCH, raising=False)
    assert not helper_process.wanted(helper_process.MIN_GAPS - 1)
    if (psutil.cpu_count() or 1) >= 2:
        assert helper_process.wanted(helper_process.MIN_GAPS)
    monkeypatch.setenv(helper_process.ENV_SWITCH, "0")
    assert not helper_process.wanted(10 * helper_process.MIN_GAPS)
