"""A label map lets a CMU database serve a take whose labels differ only in names."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import write_with_gaps
from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext, FillOptions, GapFill
from mocapfill_gui.engine.dispatch import fill_gaps
from mocapfill_gui.engine.label_map import parse_label_map, read_label_map, suggest_label_map
from mocapfill_gui.engine.prior.database import MarkerSetMismatch
from mocapfill_gui.engine.prior.resolve import resolve_prior


def test_parse_formats():
    assert parse_label_map("# map\nL_WRA = LWRA\nR_WRA,RWRA\nHEAD\tLFHD\n") == (
        ("L_WRA", "LWRA"),
        ("R_WRA", "RWRA"),
        ("HEAD", "LFHD"),
    )
    assert parse_label_map('{"a": "LWRA"}') == (("a", "LWRA"),)
    with pytest.raises(MocapfillError, match="maps both"):
        parse_label_map("a LWRA\nb LWRA")
    with pytest.raises(MocapfillError, match="line 1"):
        parse_label_map("just-one-word")


def test_suggestions_ignore_case_and_separators():
    assert suggest_label_map(["l_wra", "R-WRA", "LFHD", "odd"], ["LWRA", "RWRA", "LFHD"]) == {
        "l_wra": "LWRA",
        "R-WRA": "RWRA",
    }


@pytest.mark.slow
def test_renamed_take_fills_from_a_cmu_prior_through_a_map(shared_take, take_path, tmp_path):
    real = shared_take("85_02.c3d")
    lwra = real.canonical.index("LWRA")
    cut = write_with_gaps(real, [(lwra, 300, 420)], tmp_path / "cut.c3d")
    take = load_take(cut)
    renamed = [f"{lab[0]}_{lab[1:]}".lower() for lab in take.canonical]  # LWRA -> l_wra: names differ, markers do not
    ctx = FillContext.from_take(take)
    ctx = type(ctx)(**{**ctx.__dict__, "labels": renamed, "names": tuple(renamed)})
    prior = [str(take_path("HDM_mm_01-02_03_120.c3d"))]
    with pytest.raises(MarkerSetMismatch, match="CMU 41-marker set; the take shares 0"):
        resolve_prior(prior, ctx, FillOptions(self_prior=False))
    gaps = find_gaps(ctx.positions).gaps
    with pytest.raises(MarkerSetMismatch):
        fill_gaps(ctx, gaps, FillOptions(method="prior", prior=prior, self_prior=False))
    path = tmp_path / "map.txt"
    path.write_text("\n".join(f"{a} = {b}" for a, b in suggest_label_map(renamed, take.canonical).items()) + "\n")
    pairs = read_label_map(path)
    assert len(pairs) == 41
    opts = FillOptions(method="prior", prior=prior, self_prior=False, label_map=pairs)
    (filled,) = fill_gaps(ctx, gaps, opts)
    assert isinstance(filled, GapFill)
    truth = real.positions[300:420, lwra]
    assert np.sqrt(np.mean(np.sum((filled.values - truth) ** 2, axis=1))) < 80.0
