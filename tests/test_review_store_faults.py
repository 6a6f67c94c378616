"""The review autosave against damaged, foreign or hostile sidecars: the take always opens, what
cannot be trusted is dropped with a message, nothing outside the review folder is ever touched."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import GapFill
from mocapfill_gui.engine.fill_meta import Family, MethodRef
from mocapfill_gui.review.session import ACCEPTED, CANDIDATE, UNFILLED, Decide, History, ReviewSession, SetCandidates
from mocapfill_gui.review.store import ReviewStore, open_session, sidecar_folder

GAPS = [Gap(1, 10, 15), Gap(2, 20, 40), Gap(3, 50, 51)]

LINEAR = MethodRef.of("linear", Family.CLASSIC)


def session(path="/nowhere/take.c3d") -> ReviewSession:
    return ReviewSession(path, "f" * 64, GAPS, ["A", "B", "C", "D"], 100, 100.0)


def saved(folder, accept=(0,)) -> tuple[ReviewStore, ReviewSession]:
    s = session()
    store = ReviewStore(folder, s.sha256)
    s.autosave = store.save
    h = History(s)
    h.push(SetCandidates(s, [GapFill(g, np.full((g.frames, 3), float(i)), LINEAR) for i, g in enumerate(GAPS)]))
    h.push(Decide(s, [GAPS[i] for i in accept], ACCEPTED))
    store.close()
    return store, s


def reopen(folder):
    back = session()
    store = ReviewStore(folder, back.sha256)
    try:
        store.load_into(back)
    finally:
        store.close()
    return back, store


@pytest.mark.parametrize("doc", ["[]", "null", '"a string"', "42", '{"gaps": []}'])
def test_a_sidecar_that_is_json_but_not_a_review_opens_fresh_with_a_message(tmp_path, take_path, doc):
    import shutil

    from mocapfill_gui.core.take import load_take

    shutil.copy(take_path("01_01.c3d"), tmp_path / "take.c3d")
    take = load_take(tmp_path / "take.c3d")
    session1, store, _, _ = open_session(take)
    session1.autosave(session1)  # a first autosave, then it is damaged
    store.close()
    store.json_path.write_text(doc)
    again, store2, restored, problem = open_session(take)
    store2.close()
    assert restored == 0 and "not a mocapfill review" in problem and str(store.json_path) in problem
    assert again.gaps and all(again.state(g) == UNFILLED for g in again.gaps)  # the take opened, fresh
    assert store.json_path.with_suffix(".json.damaged").read_text() == doc  # kept aside, not lost


def _edit(store: ReviewStore, fn):
    doc = json.loads(store.json_path.read_text())
    fn(doc)
    store.json_path.write_text(json.dumps(doc))


def test_an_accepted_candidate_of_the_wrong_length_is_dropped_the_rest_restored(tmp_path):
    store, s = saved(tmp_path)
    cid = s.entry(GAPS[0]).candidate_id
    np.savez(store._cand_path(cid), values=np.zeros((99, 3)))  # not the 5 frames of its gap
    back, again = reopen(tmp_path)
    assert back.state(GAPS[0]) == UNFILLED  # an accepted fill that could not be exported is not accepted
    assert back.state(GAPS[1]) == CANDIDATE and back.state(GAPS[2]) == CANDIDATE
    assert len(again.problems) == 1 and "does not fit a 5-frame gap" in again.problems[0]


def test_a_candidate_id_that_climbs_out_of_the_folder_is_refused_and_nothing_outside_is_deleted(tmp_path):
    folder = tmp_path / "review"
    victim = tmp_path / "precious.npz"
    victim.write_bytes(b"keep me")
    store, _s = saved(folder)
    _edit(store, lambda d: d["gaps"][GAPS[1].key].update(candidate="../../precious"))
    back = session()
    store2 = ReviewStore(folder, back.sha256)
    store2.load_into(back)
    back.autosave = store2.save
    History(back).push(Decide(back, [GAPS[2]], ACCEPTED))  # a save, with its sweep of unused candidates
    store2.close()
    assert victim.read_bytes() == b"keep me"
    assert any("not a candidate id" in p for p in store2.problems)


def test_a_candidate_that_would_expand_to_gigabytes_is_never_loaded(tmp_path):
    store, s = saved(tmp_path)
    cid = s.entry(GAPS[0]).candidate_id
    big = io.BytesIO()
    np.lib.format.write_array(big, np.zeros((1, 3)))
    header_only = big.getvalue()[:-24]
    # a member whose header claims 5 x 3 values but whose (compressed) data is 200 MB of zeros
    with zipfile.ZipFile(store._cand_path(cid), "w", compression=zipfile.ZIP_DEFLATED) as z:
        with z.open("values.npy", "w", force_zip64=True) as f:
            hdr = io.BytesIO()
            np.lib.format.write_array_header_1_0(hdr, {"descr": "<f8", "fortran_order": False, "shape": (5, 3)})
            f.write(hdr.getvalue())
            chunk = b"\0" * (1 << 20)
            for _ in range(200):
                f.write(chunk)
    assert store._cand_path(cid).stat().st_size < 1_000_000 and header_only
    back, again = reopen(tmp_path)
    assert back.state(GAPS[0]) == UNFILLED and any("more than its shape holds" in p for p in again.problems)


def test_values_that_are_not_numbers_are_refused(tmp_path):
    store, s = saved(tmp_path, accept=(1,))
    np.savez(store._cand_path(s.entry(GAPS[1]).candidate_id), values=np.full((20, 3), np.nan))
    back, again = reopen(tmp_path)
    assert back.state(GAPS[1]) == UNFILLED and "not finite" in again.problems[0]


def test_damaged_entries_are_dropped_one_by_one(tmp_path):
    store, _s = saved(tmp_path)

    def damage(d):
        d["gaps"][GAPS[0].key] = "not an object"
        d["gaps"][GAPS[1].key]["decision"] = "maybe"
        d["gaps"]["not:a:gap:key"] = {"decision": None}

    _edit(store, damage)
    back, again = reopen(tmp_path)
    assert back.state(GAPS[2]) == CANDIDATE and len(again.problems) == 3


def test_a_plain_file_where_the_review_folder_goes_falls_back_to_the_user_data_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("MOCAPFILL_DATA_DIR", str(tmp_path / "userdata"))
    take = tmp_path / "take.c3d"
    take.write_bytes(b"x")
    blocker = tmp_path / "take.c3d.mocapfill"
    blocker.write_text("someone's notes")
    folder = sidecar_folder(take, "f" * 64)
    assert folder.is_relative_to(tmp_path / "userdata")
    store = ReviewStore(folder, "f" * 64)
    s = session(str(take))
    s.autosave = store.save
    History(s).push(SetCandidates(s, [GapFill(GAPS[0], np.zeros((5, 3)), LINEAR)]))
    store.close()
    assert store.json_path.exists() and blocker.read_text() == "someone's notes"
