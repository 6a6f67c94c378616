"""A review autosaved by the released mocapfill (format 3) opens, and shows what it showed.

``tests/autosaves/v3/`` was written by the code before the outcomes were typed (commit
a2422e2, ``git show a2422e2:tests/autosaves/make_v3.py``: fills made as the GUI makes them,
the request stamped into each fill's params, one undoable step per request), on 85_02.c3d with
the gaps ``CUTS`` cut into it (made again here from the shared data: the repository holds no
take). ``v3-shown.json`` is what that code showed of the review it restored: per gap the state
and, for the candidate under review (A) and the one kept to compare (B), the method, the panel's
words, the settings "Load" puts back, donors, estimate and basis, the local tests and the
neighbour poses. Today's code must show the same, from the old file and again after it saved
the review in its own format (6), and keep every field of each fill's record.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from helpers import write_with_gaps
from mocapfill_gui.core.take import load_take
from mocapfill_gui.review import provenance
from mocapfill_gui.review.fill_record import params_record
from mocapfill_gui.review.session import ACCEPTED, Decide, History
from mocapfill_gui.review.store import FORMAT_VERSION, open_session, review_name

HERE = Path(__file__).resolve().parent / "autosaves"
# (label, start, stop): 0-based frames, stop exclusive, as make_v3.py cut them
CUTS = (("LWRA", 100, 160), ("LFHD", 300, 420), ("RKNE", 0, 40), ("RTOE", 500, 512), ("LKNE", 600, 630),
        ("RWRA", 700, 730), ("LELB", 200, 230), ("C7", 400, 415), ("LTOE", 400, 520), ("RELB", 250, 310),
        ("RFRM", 250, 310), ("RWRB", 250, 310), ("RFIN", 250, 310))  # fmt: skip
pytestmark = pytest.mark.usefixtures("isolated_data")


@pytest.fixture
def old_review(take_path, tmp_path):
    """The cut take in ``tmp_path`` with the format-3 autosave beside it, and what was shown of it."""
    take = load_take(take_path("85_02.c3d"))
    cuts = [(take.canonical.index(label), a, b) for label, a, b in CUTS]
    path = write_with_gaps(take, cuts, tmp_path / "85_02_cut.c3d")
    want = json.loads((HERE / "v3-shown.json").read_text())
    take = load_take(path)
    assert take.sha256 == want["sha256"], "the cut take differs from the one the autosave was written for"
    shutil.copytree(HERE / "v3", tmp_path / f"{path.name}.mocapfill")
    return take, want


def _shown(session) -> dict:
    from dataclasses import asdict

    def candidate(c, request) -> dict:
        return {
            "method": c.method,
            "describe": provenance.describe(c, request=request),
            "compact": provenance.describe(c, compact=True, request=request),
            "short": provenance.short_text(c, request),
            "settings": json.loads(json.dumps(asdict(provenance.settings_of(c, request)))),
            "donors": list(c.donors),
            "quality": c.quality,
            "quality_basis": c.quality_basis,
            "group": c.group,
            "evidence": None if c.evidence is None else [c.evidence.method, c.evidence.note, len(c.evidence.tests)],
            "neighbours": c.neighbours is not None and c.neighbours.posed().poses is not None,
        }

    gaps = {}
    for g, e in session.entries.items():
        if e.candidate is None and e.decision is None:
            continue
        gaps[g.key] = {
            "state": str(e.state),
            "A": candidate(e.candidate, e.request) if e.candidate is not None else None,
            "B": candidate(e.previous, e.previous_request) if e.previous is not None else None,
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
    typed = {
        g: (e.candidate.ref, e.candidate.params, e.candidate.auto) for g, e in session.entries.items() if g in values
    }
    pending = next(g for g, e in session.entries.items() if e.candidate is not None and e.decision is None)
    History(session).push(Decide(session, [pending], ACCEPTED))  # the autosave rewrites the review
    store.close()
    want["gaps"][pending.key]["state"] = "accepted"
    session, store, _, problem = open_session(take)
    try:
        assert not problem and _shown(session) == want
        assert all(np.array_equal(session.entry(g).candidate.values, v) for g, v in values.items())
        again = {
            g: (e.candidate.ref, e.candidate.params, e.candidate.auto)
            for g, e in session.entries.items()
            if g in values
        }
        assert again == typed
        saved = json.loads((store.folder / review_name(take.sha256)).read_text())
        assert saved["format"] == "mocapfill-review" and saved["version"] == FORMAT_VERSION == 6
    finally:
        store.close()


def test_every_field_of_the_release_records_is_kept(old_review, tmp_path):
    """Each candidate's params as format 3 wrote them (the request aside) come back from the typed
    record key for key; format 4 writes the same keys, the record's kind and the skip reasons."""
    take, _ = old_review
    folder = tmp_path / f"{take.path.name}.mocapfill"
    old = json.loads((folder / review_name(take.sha256)).read_text())
    session, store, _, _ = open_session(take)
    try:
        kinds = set()
        for key, rec in old["gaps"].items():
            e = session.entry(next(g for g in session.gaps if g.key == key))
            for was, c, request in (
                (rec, e.candidate, e.request),
                (rec.get("previous"), e.previous, e.previous_request),
            ):
                if was is None:
                    continue
                want = {k: v for k, v in was["params"].items() if k != "request"}
                got = {k: v for k, v in params_record(c).items() if k not in ("kind", "not_tested_reasons")}
                assert json.loads(json.dumps(got)) == want, key
                assert request == provenance.from_request(was["params"]["request"]), key
                assert c.method == was["method"] and c.ref.name == was["method"]
                kinds.add(type(c.params).__name__)
        assert kinds == {"LinearParams", "SplineParams", "PatternParams", "RigidParams", "PriorParams"}
        blends = [e.candidate for e in session.entries.values() if e.candidate is not None and e.candidate.ref.members]
        assert blends and all(c.ref.by_auto and c.ref.chosen == "average" for c in blends)
        assert abs(sum(m.weight for m in blends[0].ref.members) - 1) < 0.01
    finally:
        store.close()
