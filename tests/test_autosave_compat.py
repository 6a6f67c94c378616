"""A review autosaved by the released mocapfill (format 3) opens, and shows what it showed.

``tests/autosaves/v3/`` was written by ``tests/autosaves/make_v3.py`` from the code before the
outcomes were typed, on 85_02.c3d with gaps cut into it (made again here from the shared data:
the repository holds no take); ``v3-shown.json`` is what that code showed of the review it
restored: per gap the state and, for the candidate under review (A) and the one kept to compare
(B), the method, the panel's words, the settings "Load" puts back, donors, estimate and basis,
the local tests and the neighbour poses. Today's code must show the same, from the old file
and again after it saved the review in its own format.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from mocapfill_gui.core.take import load_take
from mocapfill_gui.review.session import ACCEPTED, Decide, History
from mocapfill_gui.review.store import open_session, review_name

HERE = Path(__file__).resolve().parent / "autosaves"
pytestmark = pytest.mark.usefixtures("isolated_data")


def _make_v3():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_v3", HERE / "make_v3.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture
def old_review(take_path, tmp_path):
    """The cut take in ``tmp_path`` with the format-3 autosave beside it, and what was shown of it."""
    take_path("85_02.c3d")  # skips without the shared data
    path = _make_v3().cut_take(tmp_path)
    want = json.loads((HERE / "v3-shown.json").read_text())
    take = load_take(path)
    assert take.sha256 == want["sha256"], "the cut take differs from the one the autosave was written for"
    shutil.copytree(HERE / "v3", tmp_path / f"{path.name}.mocapfill")
    return take, want


def _shown(session) -> dict:
    from dataclasses import asdict

    from mocapfill_gui.review import provenance

    def candidate(c) -> dict:
        return {
            "method": c.method,
            "describe": provenance.describe(c),
            "compact": provenance.describe(c, compact=True),
            "short": provenance.short_text(c),
            "settings": json.loads(json.dumps(asdict(provenance.settings_of(c)))),
            "donors": list(c.donors),
            "quality": c.quality,
            "quality_basis": c.quality_basis,
            "group": c.group,
            "evidence": None if c.evidence is None else [c.evidence.method, c.evidence.note, len(c.evidence.tests)],
            "neighbours": c.neighbours is not None and c.neighbours.poses is not None,
        }

    gaps = {}
    for g, e in session.entries.items():
        if e.candidate is None and e.decision is None:
            continue
        gaps[g.key] = {
            "state": str(e.state),
            "A": candidate(e.candidate) if e.candidate is not None else None,
            "B": candidate(e.previous) if e.previous is not None else None,
        }
    return {"sha256": session.sha256, "prior": session.prior_choice, "gaps": gaps}


def test_a_review_saved_by_the_release_opens_and_shows_the_same(old_review):
    take, want = old_review
    session, store, restored, problem = open_session(take)
    try:
        assert not problem and restored == len(want["gaps"])
        assert _shown(session) == want
        states = [e["state"] for e in want["gaps"].values()]
        assert {"accepted", "rejected", "candidate"} <= set(states) and any(e["B"] for e in want["gaps"].values())
    finally:
        store.close()


def test_the_release_review_saved_again_shows_the_same(old_review):
    take, want = old_review
    session, store, _, _ = open_session(take)
    values = {g: e.candidate.values.copy() for g, e in session.entries.items() if e.candidate is not None}
    pending = next(g for g, e in session.entries.items() if e.candidate is not None and e.decision is None)
    History(session).push(Decide(session, [pending], ACCEPTED))  # the autosave rewrites the review
    store.close()
    want["gaps"][pending.key]["state"] = "accepted"
    session, store, _, problem = open_session(take)
    try:
        assert not problem and _shown(session) == want
        assert all(np.array_equal(session.entry(g).candidate.values, v) for g, v in values.items())
        saved = json.loads((store.folder / review_name(take.sha256)).read_text())
        assert saved["format"] == "mocapfill-review"
    finally:
        store.close()
