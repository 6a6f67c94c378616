"""A take of 100,000 frames filled in the real window stays under 2 GB, measured in a pytest
process of its own (tests/gui_long_fill_window.py): in a worker that ran other tests first,
their heaps (kept by the allocator after they are freed) counted as the window's."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

WINDOW_TEST = Path(__file__).with_name("gui_long_fill_window.py")


@pytest.mark.slow
@pytest.mark.gui
def test_a_100k_frame_take_filled_in_a_fresh_window_stays_under_2_gb():
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}
    p = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(WINDOW_TEST)],
        cwd=WINDOW_TEST.parent.parent,
        env=env,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert p.returncode == 0 and "1 passed" in p.stdout, p.stdout[-6000:] + p.stderr[-3000:]
