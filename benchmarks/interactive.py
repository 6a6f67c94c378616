"""Interactive speed of the review application and the engine's small operations.

The tests measure these numbers while they drive the real window (they record them in
tests/artifacts/timings/ and never assert a wall-clock limit, so a busy CI machine cannot
fail them); this script runs those tests and compares the numbers with the targets. Run it
on a quiet machine:

    .venv/bin/python benchmarks/interactive.py
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FOLDER = REPO / "tests" / "artifacts" / "timings"

# (recorded name, number, target in seconds or ms, what it is)
TARGETS = [
    ("demo_window", "startup_s", 5.0, "demo: window usable after start (s)"),
    ("demo_window", "max_lateness_ms", 500.0, "event loop lateness during a prior fill (ms)"),
    ("entry_point", "start_to_exit_s", 8.0, "python -m mocapfill_gui --demo, start to exit (s)"),
    ("demo_files", "make_s", 3.0, "writing the demo's C3D files (s)"),
    ("big_take", "open_s", 5.0, "100 markers x 100k frames, 20,000 gaps: open (s)"),
    ("big_take", "next_s", 0.5, "  next gap, N (s)"),
    ("big_take", "accept_s", 0.5, "  accept, A (s)"),
    ("big_take", "fill_6667_s", 2.0, "  6,667 candidates into the session (s)"),
    ("big_take", "accept_better_s", 2.0, "  accept all better than (s)"),
    ("timeline", "build_s", 2.0, "timeline, 20,000 gaps: build (s)"),
    ("timeline", "first_paint_s", 2.0, "  first paint (s)"),
    ("timeline", "update_s", 1.0, "  update after decisions (s)"),
    ("autosave", "decision_3000_gaps_s", 0.3, "one decision autosaved, 3,000 candidates (s)"),
    ("classic_Vicon_rigid", "fill_s", 10.0, "rigid fill of every gap of Vicon.c3d (s)"),
    ("classic_BTS_rigid", "fill_s", 10.0, "rigid fill of every gap of BTS.c3d (s)"),
    ("gui_fill_pending", "first_candidate_s", 1.0, 'first candidate after "Fill all pending", auto, Vicon (s)'),
    ("gui_fill_pending", "cancel_to_idle_s", 0.3, "  Cancel to idle, every shown candidate taken back (s)"),
]
TESTS = [
    "tests/test_gui_demo.py::test_demo_opens_fast_and_its_prior_fill_shows_neighbours",
    "tests/test_gui_demo.py::test_entry_point_opens_the_demo_quickly",
    "tests/test_demo.py::test_demo_files_are_readable_takes_with_the_designed_gaps",
    "tests/test_gui_acceptance.py::test_a_100_marker_100k_frame_take_opens_and_reviews_quickly",
    "tests/test_gui_timeline.py::test_timeline_with_100_markers_and_100k_frames",
    "tests/test_review.py::test_leftovers_of_a_killed_run_are_swept_once_and_decisions_on_many_gaps_save_fast",
    "tests/test_classic_fills.py::test_every_gap_of_a_vendor_file_with_every_method",
    "tests/test_gui_fill_flow.py::test_fill_all_pending_shows_the_first_candidates_quickly_and_cancel_takes_them_back",
]


def main() -> int:
    for p in FOLDER.glob("*.json"):
        p.unlink()
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *TESTS], cwd=REPO)
    if run.returncode != 0:
        print("the measuring tests failed; numbers below may be incomplete", file=sys.stderr)
    print("\n| case | measured | target | |\n|---|---|---|---|")
    missed = 0
    for name, key, target, words in TARGETS:
        path = FOLDER / f"{name}.json"
        value = json.loads(path.read_text()).get(key) if path.exists() else None
        if value is None:
            print(f"| {words} | not measured | {target:g} | |")
            missed += 1
            continue
        ok = value <= target
        missed += not ok
        print(f"| {words} | {value:.3f} | {target:g} | {'ok' if ok else 'MISSED'} |")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
