"""A take whose file does not say its units fills from a prior the same way in the CLI and the GUI.

Regression: the GUI used to pass the raw ``take.units`` ("unknown") beside the fill context, so the
prior fill failed there with "unknown units 'unknown'" while the CLI guessed the units from the
pelvis size. Units now travel once, resolved in ``FillContext.from_take``.
"""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore

from helpers import run_cli, write_with_gaps
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext, guess_units
from mocapfill_gui.review.session import CANDIDATE

ARM = ("LELB", "LWRA", "LWRB", "LFIN")


@pytest.fixture
def unitless_take(shared_take, tmp_path):
    """85_02 with the left forearm cut for 1 s and POINT:UNITS renamed away."""
    real = shared_take("85_02.c3d")
    cut = write_with_gaps(real, [(real.canonical.index(m), 300, 420) for m in ARM], tmp_path / "cut.c3d")
    data = cut.read_bytes()
    assert data.count(b"UNITS") == 1  # the POINT group's only
    out = tmp_path / "no_units.c3d"
    out.write_bytes(data.replace(b"UNITS", b"UNITZ"))
    take = load_take(out)
    assert take.units == "unknown"
    return take


def test_units_are_guessed_once_in_the_fill_context(unitless_take):
    ctx = FillContext.from_take(unitless_take)
    assert ctx.units == "mm" and ctx.units_guessed
    metres = unitless_take.positions / 1000.0
    assert guess_units(metres, ctx.labels) == "m" and guess_units(metres * 100, ctx.labels) == "cm"


def test_cli_fills_a_unitless_take_from_a_prior(unitless_take, take_path, tmp_path):
    out = tmp_path / "filled.c3d"
    p = run_cli("fill", unitless_take.path, "-o", out, "--method", "prior", "--prior", take_path("85_12.c3d"))
    assert p.returncode == 0, p.stderr
    assert "filled 4 of 4 gaps" in p.stdout, p.stdout
    back = load_take(out)
    assert np.isfinite(back.positions[300:420, [back.canonical.index(m) for m in ARM]]).all()


@pytest.mark.gui
@pytest.mark.slow
def test_gui_fills_a_unitless_take_from_a_prior(qtbot, make_window, gui_env, unitless_take, take_path):
    w = make_window()
    assert w.files.open_take(unitless_take.path), gui_env.messages
    with qtbot.waitSignal(w.prior_checked, timeout=60000) as checked:
        w.priors.set_prior([str(take_path("85_12.c3d"))], remember=False)
    assert checked.args == [True], gui_env.messages
    arm = [g for g in find_gaps(unitless_take.positions).gaps if unitless_take.canonical[g.marker] in ARM]
    w.fill_panel.method.setCurrentText("prior")
    with qtbot.waitSignal(w.fill_done, timeout=120000):
        w.fill_flow.request_fill(arm)
    assert not [m for m in gui_env.messages if m[0] == "error"], gui_env.messages
    assert all(w.state.session.state(g) == CANDIDATE for g in arm)
    assert all(w.state.session.entry(g).candidate.method == "prior" for g in arm)
    QtCore.QThreadPool.globalInstance().waitForDone(10000)
