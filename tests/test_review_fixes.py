"""Findings in the review beside the gaps: decided and undone like fills, the gaps following the
accepted fixes, hand cuts, the autosave (old reviews still open) and the export of the fixed take."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from helpers import run_cli, write_with_faults
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import load_take
from mocapfill_gui.engine.api import FillContext, GapFill
from mocapfill_gui.engine.check import Kind, check_take
from mocapfill_gui.engine.fill_meta import Family, MethodRef
from mocapfill_gui.review.fix_commands import DecideFindings, HandCut
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, REJECTED, History, SetCandidates
from mocapfill_gui.review.store import open_session, read_review

LINEAR = MethodRef.of("linear", Family.CLASSIC)


@pytest.fixture
def faulty(take_path, tmp_path, isolated_data):
    path, faults, truth = write_with_faults(load_take(take_path("85_02.c3d")), tmp_path / "faulty.c3d")
    return load_take(path), faults, truth


def _opened(take):
    session, store, _, problem = open_session(take)
    assert problem == ""
    session.set_findings(check_take(FillContext.from_take(take)))
    return session, store


def _key(session, kind):
    return next(k for k in session.findings.keys if session.findings.entry(k).finding.kind == kind)


def test_accepted_fixes_decide_which_gaps_there_are_and_undo_brings_them_back(faulty):
    take, faults, _ = faulty
    session, store = _opened(take)
    frag, rfhd = faults["fragment"][0]
    rkne = faults["spike"][0][0]
    gap = Gap(rfhd, 600, 690)
    assert gap in session.entries and [g for g in session.gaps if g.marker == frag] == [
        Gap(frag, 0, 600),
        Gap(frag, 690, 810),
    ]
    assert session.findings.fragment_for(gap).kind == Kind.FRAGMENT  # the gap's first candidate
    assert session.findings.counts()[CANDIDATE] == 3
    regaps, finding_changes = [], []
    session.regap_listeners.append(lambda: regaps.append(list(session.gaps)))
    session.finding_listeners.append(lambda: finding_changes.append(1))
    h = History(session)
    fill = GapFill(gap, np.zeros((90, 3)), LINEAR)
    h.push(SetCandidates(session, [fill]))
    h.push(DecideFindings(session, [_key(session, Kind.SPIKE)], ACCEPTED))
    assert Gap(rkne, 500, 503) in session.entries and len(regaps) == 1
    h.push(DecideFindings(session, [_key(session, Kind.FRAGMENT)], ACCEPTED))
    assert gap not in session.entries and not [g for g in session.gaps if g.marker == frag]  # *7 is now empty
    assert session.findings.fragment_for(gap) is None
    h.push(DecideFindings(session, [_key(session, Kind.SWAP)], REJECTED))
    assert len(finding_changes) == 3 and len(regaps) == 2  # rejecting a swap changes no gap
    assert h.undo() and h.undo()
    assert session.entries[gap].candidate is fill  # parked with its candidate, and back
    assert h.undo()
    assert Gap(rkne, 500, 503) not in session.entries
    assert h.redo() and Gap(rkne, 500, 503) in session.entries
    store.close()


def test_a_hand_cut_becomes_a_gap_until_it_is_undone(faulty):
    take, _, _ = faulty
    session, store = _opened(take)
    h = History(session)
    a, b = take.canonical.index("LELB"), take.canonical.index("LFRM")
    cut = HandCut(session, [b, a], 300, 320)
    assert cut.text == "Cut LELB LFRM 301..320"
    h.push(cut)
    assert {Gap(a, 300, 320), Gap(b, 300, 320)} <= set(session.gaps)
    assert session.findings.entry(cut.finding.key).decision == ACCEPTED
    with pytest.raises(ValueError, match="missing already"):
        HandCut(session, [a], 305, 315)
    with pytest.raises(ValueError, match="outside the take"):
        HandCut(session, [a], 800, 900)
    session.set_findings([])  # the check again: hand cuts stay
    assert Gap(a, 300, 320) in session.entries
    h.undo()
    assert Gap(a, 300, 320) not in session.entries and not len(session.findings)
    store.close()


def test_findings_and_their_decisions_come_back_with_the_review(faulty):
    take, faults, _ = faulty
    session, store = _opened(take)
    h = History(session)
    h.push(DecideFindings(session, [_key(session, Kind.SPIKE)], ACCEPTED))
    h.push(DecideFindings(session, [_key(session, Kind.SWAP)], REJECTED))
    m = take.canonical.index("LELB")
    h.push(HandCut(session, [m], 300, 320))
    cut_gap = Gap(faults["spike"][0][0], 500, 503)
    h.push(SetCandidates(session, [GapFill(cut_gap, np.ones((3, 3)), LINEAR)]))
    store.close()
    again, store2, restored, problem = open_session(take)
    assert problem == "" and restored == 1
    assert again.findings.checked and again.findings.keys == session.findings.keys
    assert [again.findings.entry(k).decision for k in again.findings.keys] == [
        session.findings.entry(k).decision for k in session.findings.keys
    ]
    assert again.gaps == session.gaps and again.entries[cut_gap].candidate.method == "linear"
    store2.close()


def test_a_review_saved_before_findings_were_kept_still_opens(faulty):
    take, _, _ = faulty
    session, store, _, _ = open_session(take)
    g = session.gaps[0]
    History(session).push(SetCandidates(session, [GapFill(g, np.ones((g.frames, 3)), LINEAR)]))
    doc = json.loads(store.json_path.read_text())
    del doc["findings"]
    doc["version"] = 3
    store.json_path.write_text(json.dumps(doc))
    store.close()
    again, store2, restored, problem = open_session(take)
    assert problem == "" and restored == 1 and not again.findings.checked and not len(again.findings)
    assert again.entries[g].candidate.method == "linear"
    store2.close()


def test_a_damaged_finding_is_dropped_and_said_the_rest_kept(faulty):
    take, _, _ = faulty
    session, store = _opened(take)
    History(session).push(DecideFindings(session, [_key(session, Kind.SPIKE)], ACCEPTED))
    doc = json.loads(store.json_path.read_text())
    doc["findings"]["items"][0]["finding"]["markers"] = [999, 1000]
    store.json_path.write_text(json.dumps(doc))
    store.close()
    again, store2, _, problem = open_session(take)
    assert "a finding is damaged" in problem and len(again.findings) == 2
    store2.close()


def test_export_writes_the_accepted_fixes_and_fills_and_nothing_else(faulty, tmp_path):
    """Through ``mocapfill export``, as the GUI leaves the review: swap and fragment accepted, the
    spike's cut filled and accepted; the exported samples are the clean take's."""
    take, faults, truth = faulty
    session, store = _opened(take)
    h = History(session)
    h.push(DecideFindings(session, session.findings.keys, ACCEPTED))
    rkne = faults["spike"][0][0]
    cut = Gap(rkne, 500, 503)
    h.push(SetCandidates(session, [GapFill(cut, truth[500:503, rkne], LINEAR)]))
    from mocapfill_gui.review.session import Decide

    h.push(Decide(session, [cut], ACCEPTED))
    store.close()
    out = tmp_path / "clean.c3d"
    p = run_cli("export", take.path, "--c3d", out, "--csv", tmp_path / "clean.csv")
    assert p.returncode == 0, p.stderr
    assert "findings: 3 accepted fixes written." in p.stdout
    back = load_take(out).positions
    np.testing.assert_allclose(back[:, :41], truth[:, :41], atol=1e-4)
    assert np.isnan(back[:, 41]).all()
    csv = (tmp_path / "clean.csv").read_text().splitlines()
    assert len(csv) == 811 and csv[0].count("RFHD_x") == 1
    session2, _ = read_review(load_take(take.path))
    assert session2.findings.counts()[ACCEPTED] == 3


def test_a_review_of_a_copy_elsewhere_starts_unchecked(faulty, tmp_path):
    take, _, _ = faulty
    copy = tmp_path / "elsewhere" / "faulty.c3d"
    copy.parent.mkdir()
    shutil.copy(take.path, copy)
    session, _ = read_review(load_take(copy))
    assert not session.findings.checked
