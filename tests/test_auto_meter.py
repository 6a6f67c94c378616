"""Auto's progress bar while stages run at once: the prior fills the real gaps on its own thread
while the second process hands in classic results, so a stage begun first can end last."""

from __future__ import annotations

from mocapfill_gui.engine.auto.meter import Meter


def _meter() -> tuple[Meter, list[tuple[float, str]]]:
    seen: list[tuple[float, str]] = []
    return Meter(lambda f, m: seen.append((f, m)), total=4.0), seen


def test_a_stage_begun_first_still_moves_the_bar_after_later_stages_ended():
    meter, seen = _meter()
    prior = meter.stage(2.0, "filling every gap with prior: ")
    prior(0.0, "preparing the prior database")
    for _ in range(2):  # two classic jobs come in from the second process meanwhile
        meter.stage(1.0, "")(1.0, "rigid tested near groups 3-10 of 30")
    assert seen[-1][0] == 0.5
    prior(0.5, "frames 1..2871, 28 gaps (part 1 of 2)")
    prior(1.0, "frames 2880..5622, 10 gaps (part 2 of 2)")
    assert [f for f, _ in seen[-2:]] == [0.75, 1.0]
    assert seen[-1][1] == "filling every gap with prior: frames 2880..5622, 10 gaps (part 2 of 2)"


def test_a_stage_that_returns_without_saying_done_counts_whole_and_the_bar_never_goes_back():
    meter, seen = _meter()
    a = meter.stage(1.0, "testing prior near the gap, round 1 of 4: ")
    a(0.6, "frames 10..40")
    a(0.3, "an earlier step reported late")
    a.end()
    assert [f for f, _ in seen] == [0.15, 0.15, 0.25]
    assert seen[-1][1] == "testing prior near the gap, round 1 of 4: an earlier step reported late"
    meter.shrink(1.0)  # what is left of the plan: one more second
    meter.stage(1.0, "filling every gap with prior: ")(0.5, "")
    assert seen[-1] == (0.75, "filling every gap with prior")


def test_waiting_on_the_second_process_keeps_the_bar_and_says_why():
    meter, seen = _meter()
    meter.stage(1.0, "")(1.0, "spline tested near groups 1-2 of 30")
    meter.say_waiting("the second process is testing linear on groups 3-10 of 30")
    assert seen[-1] == (0.25, "the second process is testing linear on groups 3-10 of 30")
