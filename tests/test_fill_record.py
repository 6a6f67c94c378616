"""A fill's typed record in the autosave: every kind round trips, older records are read, damage is contained."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.engine.api import FillOptions, GapFill
from mocapfill_gui.engine.fill_meta import (
    CANNOT_FILL_WORDS,
    ONLY_METHOD_WORDS,
    AutoChoice,
    BlendMember,
    DonorChoice,
    Family,
    HoldOut,
    LinearParams,
    MethodRef,
    MethodScore,
    PatternParams,
    PriorHoldOut,
    PriorParams,
    PriorPart,
    RigidParams,
    Search,
    Skip,
    SkipReason,
    SplineParams,
)
from mocapfill_gui.review import provenance
from mocapfill_gui.review.fill_record import fill_record, read_fill_meta, read_request
from mocapfill_gui.review.session import History, ReviewSession, SetCandidates, SwapCandidates

GAP = Gap(3, 10, 20)
NO_CHANCE = "not tested: its own estimate 14.5 leaves it no chance against 1.1, alone or blended"
PRIOR = PriorParams(8, 1.0, 30.0, 500.0, 0.0, False, "cmu", 4000, Search.SHARED, 12.5, True, PriorHoldOut(3.5, 20.0, 2))
KINDS = [
    (MethodRef.of("linear", Family.CLASSIC), LinearParams(9, 20, HoldOut(6, 10, 2.5))),
    (MethodRef.of("linear", Family.CLASSIC), LinearParams(9, 20)),
    (MethodRef.of("spline", Family.CLASSIC), SplineParams(8, 7, 8, HoldOut(6, 10, 1.25))),
    (MethodRef.of("pattern", Family.CLASSIC), PatternParams(DonorChoice.USER, True, HoldOut(3, 4, 0.5))),
    (
        MethodRef.of("rigid", Family.CLASSIC),
        RigidParams(
            DonorChoice.AUTO, 120, 0.25, ("after", "before"), 1.5, 1.51, (("A", "B", "C"), ("A", "B", "D")), (0.7, 0.3)
        ),
    ),
    (MethodRef.of("prior", Family.PRIOR), PRIOR),
    (MethodRef.of("prior", Family.PRIOR), dataclasses.replace(PRIOR, w_skeleton=None, search=None, holdout=None)),
    (
        MethodRef.of("prior", Family.PRIOR),
        dataclasses.replace(PRIOR, part=PriorPart(("C7", "CLAV", "LSHO"), ("C7", "CLAV"), 0.62, 41.5, 57.25)),
    ),
    (
        MethodRef.of("prior", Family.PRIOR),
        dataclasses.replace(PRIOR, part=PriorPart(("C7", "T10", "RSHO"), (), 0.5, 30.0, 30.0)),
    ),
]
AUTO = AutoChoice(
    (
        MethodScore("prior", None, 20.5, (None, 4.0)),
        MethodScore("rigid", 3.25, 4.0, (2.5, 3.25)),
        MethodScore("average", 3.0, 3.5, (2.0, 3.0)),
    ),
    3.0,
    (Skip("prior", SkipReason.NO_CHANCE, NO_CHANCE),),
)


def _fill(ref, params, **kw) -> GapFill:
    return GapFill(GAP, np.zeros((GAP.frames, 3)), ref, params, ("A",), 1.0, "basis", **kw)


def _through_json(rec: dict) -> dict:
    return json.loads(json.dumps(rec))


@pytest.mark.parametrize(("ref", "params"), KINDS, ids=lambda x: type(x).__name__)
def test_every_kind_of_record_comes_back_as_it_was(ref, params):
    for auto in (None, AUTO):
        c = _fill(ref.chosen_by("auto") if auto else ref, params, auto=auto, subject="Ben" if auto else "")
        rec = _through_json(fill_record(c, None))
        assert read_fill_meta(rec) == (c.ref, c.params, c.auto, c.subject)
        assert rec["method"] == c.method and rec["params"]["kind"] == ref.chosen


def test_a_blend_keeps_its_members_and_its_lead_members_record():
    ref = MethodRef.blend((BlendMember("prior", 0.6), BlendMember("rigid", 0.4)))
    c = _fill(ref, PRIOR, auto=AUTO)
    rec = _through_json(fill_record(c, None))
    assert rec["method"] == "auto:average" and rec["params"]["weights"] == {"prior": 0.6, "rigid": 0.4}
    assert read_fill_meta(rec)[:3] == (ref, PRIOR, AUTO)
    old = {"method": rec["method"], "params": {k: v for k, v in rec["params"].items() if k != "kind"}}
    assert read_fill_meta(old)[:2] == (ref, PRIOR)  # format 3: the kind told by the keys, the members by the weights


def test_the_request_is_kept_beside_the_record_and_read_from_inside_it_in_older_formats():
    asked = provenance.from_options(FillOptions(method="auto", k=8, prior=["/db/a", "/db/b"], label_map=(("X", "Y"),)))
    c = _fill(MethodRef.of("rigid", Family.CLASSIC).chosen_by("auto"), KINDS[4][1])
    rec = _through_json(fill_record(c, asked))
    assert "request" not in rec["params"] and read_request(rec, c.ref) == asked
    old = {"method": "auto:rigid", "params": {**rec["params"], "request": rec["request"]}}
    assert read_request(old, c.ref) == asked
    assert read_request({"method": "auto:rigid", "params": {}}, c.ref) is None


def test_the_reasons_auto_left_a_method_out_are_read_from_format_3_words():
    words = {"prior": ONLY_METHOD_WORDS, "spline": CANNOT_FILL_WORDS, "linear": NO_CHANCE}
    scores = {m: None for m in words}
    old = {"method": "auto:prior", "params": {"k": 8, "w_pose": 1.0, "w_motion": 30.0, "w_smooth": 1000.0,
                                              "w_skeleton": 10.0, "self_prior": True, "database": "db",
                                              "database_frames": 10, "chosen": "prior", "scores": scores,
                                              "test_errors": {m: [] for m in words}, "own_estimates": scores,
                                              "group_quality": None, "not_tested": words}}  # fmt: skip
    _, _, auto, _ = read_fill_meta(old)
    assert [(s.method, s.reason) for s in auto.not_tested] == [
        ("prior", SkipReason.ONLY_METHOD),
        ("spline", SkipReason.CANNOT_FILL),
        ("linear", SkipReason.NO_CHANCE),
    ]
    assert auto.not_tested[0].forced and not auto.not_tested[2].forced


def test_a_damaged_record_loses_only_itself_and_an_unknown_method_is_kept_by_name():
    bad = {"method": "pattern", "params": {"donor_chosen_by": "a colleague", "one_sided": False}}
    ref, params, auto, _ = read_fill_meta(bad)
    assert ref == MethodRef.of("pattern", Family.CLASSIC) and params is None and auto is None
    newer = {"method": "auto:kalman", "ref": {"asked": "auto", "chosen": "kalman", "family": "filters", "members": []},
             "params": {"kind": "kalman", "q": 1}}  # fmt: skip
    ref, params, _, _ = read_fill_meta(newer)
    assert (ref.name, ref.family, params) == ("auto:kalman", None, None)
    with pytest.raises(ValueError):
        read_fill_meta({"params": {}})  # no method at all: the candidate is dropped (store.py says so)
    with pytest.raises(ValueError):
        read_fill_meta({"method": "linear", "params": [1, 2]})


def test_the_request_stays_with_its_candidate_through_refill_undo_and_switch():
    s = ReviewSession("/nowhere/t.c3d", "e" * 64, [GAP], ["M"] * 4, 100, 120.0)
    h = History(s)
    first, second = provenance.from_options(FillOptions(k=8)), provenance.from_options(FillOptions(k=32))
    a, b = _fill(KINDS[0][0], KINDS[0][1]), _fill(KINDS[5][0], KINDS[5][1])
    h.push(SetCandidates(s, [a], request=first))
    h.push(SetCandidates(s, [b], request=second))
    e = s.entry(GAP)
    assert (e.candidate, e.request, e.previous, e.previous_request) == (b, second, a, first)
    h.push(SwapCandidates(s, [GAP]))
    assert (e.candidate, e.request, e.previous_request) == (a, first, second)
    h.push(SetCandidates(s, [a], request=second))  # the fill already held keeps the request that made it
    assert e.request is first
    h.undo()
    h.undo()
    h.undo()
    assert (e.candidate, e.request, e.previous) == (a, first, None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.params = None  # the engine's outcome is never changed by the review
