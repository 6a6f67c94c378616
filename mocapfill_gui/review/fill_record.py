"""A candidate's typed metadata as the autosave keeps it, and read back from every format.

Format 4 (``store.FORMAT_VERSION``) writes beside the candidate's values:

- ``method``: the name as shown ("auto:prior"), as every format had it;
- ``ref``: the method reference itself (asked, chosen, family, a blend's members);
- ``params``: one flat object with the keys formats 1-3 had (the method's record, auto's scores
  and the subject), plus ``kind``, the record's method, and ``not_tested_reasons``;
- ``request``: the request that made the candidate, beside the engine's record (formats 1-3 kept
  it inside ``params``).

Older formats are read from ``method`` and ``params`` alone. Everything read is checked field by
field (the file may be damaged or from another version): a record that cannot be read is
dropped, never the fill.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import fields
from typing import Any, TypeVar

from mocapfill_gui.engine.api import GapFill
from mocapfill_gui.engine.fill_meta import (
    BLEND,
    CANNOT_FILL_WORDS,
    ONLY_METHOD_WORDS,
    PARAMS,
    AutoChoice,
    BlendMember,
    DonorChoice,
    Family,
    FillParams,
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
    family_of,
)
from mocapfill_gui.review.provenance import Settings, from_request

log = logging.getLogger(__name__)
REQUEST = "request"  # where formats 1-3 kept the request, inside ``params``
_HOLDOUT = ("tests", "test_frames", "quality_uncalibrated")
_PRIOR_HOLDOUT = ("quality_holdout", "holdout_frames", "tests")
_PRIOR_PART = ("part_features", "part_seen_from", "part_weight", "part_test_error", "part_whole_test_error")
_AUTO = ("chosen", "scores", "test_errors", "own_estimates", "group_quality", "not_tested", "not_tested_reasons")
T = TypeVar("T")


class _Bad(ValueError):
    """A field is missing or not of its type."""


# -- writing -----------------------------------------------------------------------------------


def fill_record(c: GapFill, request: Settings | None) -> dict[str, Any]:
    """What the autosave's JSON says of candidate ``c`` (its arrays go to its own file)."""
    rec: dict[str, Any] = {"method": c.method, "ref": ref_record(c.ref), "params": params_record(c)}
    if request is not None:
        rec[REQUEST] = request.record()
    return rec


def ref_record(ref: MethodRef) -> dict[str, Any]:
    return {
        "asked": ref.asked,
        "chosen": ref.chosen,
        "family": None if ref.family is None else str(ref.family),
        "members": [[m.method, m.weight] for m in ref.members],
    }


def params_record(c: GapFill) -> dict[str, Any]:
    """The flat object formats 1-3 called ``params`` (the same keys), with the record's ``kind``."""
    out: dict[str, Any] = {} if c.params is None else {"kind": c.params.METHOD, **_method_keys(c.params)}
    if c.auto is not None:
        out.update(_auto_keys(c.ref, c.auto))
    if c.ref.members:
        out["weights"] = c.ref.weights()
    if c.subject:
        out["subject"] = c.subject
    return out


def _holdout_keys(h: HoldOut | None) -> dict[str, Any]:
    return {} if h is None else dict(zip(_HOLDOUT, (h.tests, h.test_frames, h.uncalibrated)))


def _method_keys(p: FillParams) -> dict[str, Any]:
    if isinstance(p, LinearParams):
        return {"before": p.before, "after": p.after, **_holdout_keys(p.holdout)}
    if isinstance(p, SplineParams):
        kept = {"support_before": p.support_before, "support_after": p.support_after}
        return {**kept, "spline_support": p.spline_support, **_holdout_keys(p.holdout)}
    if isinstance(p, PatternParams):
        return {"donor_chosen_by": str(p.donor_chosen_by), "one_sided": p.one_sided, **_holdout_keys(p.holdout)}
    if isinstance(p, RigidParams):
        out = {"donor_chosen_by": str(p.donor_chosen_by), "fit_frames": p.fit_frames, "offset_drift": p.offset_drift}
        out["sides"] = list(p.sides)
        if p.donor_sets:
            out.update(donor_sets=[list(d) for d in p.donor_sets], set_weights=list(p.set_weights))
        return {**out, "fit_scatter": p.fit_scatter, "quality_uncalibrated": p.uncalibrated}
    out = {f.name: getattr(p, f.name) for f in fields(p) if f.name not in ("search", "holdout", "part")}
    out = {k: v for k, v in out.items() if v is not None}
    if p.search is not None:
        out["search"] = str(p.search)
    if p.part is not None:
        q = p.part
        out.update(zip(_PRIOR_PART, (list(q.features), list(q.seen_from), q.weight, q.test_error, q.whole_test_error)))
    h = p.holdout
    return out if h is None else {**out, **dict(zip(_PRIOR_HOLDOUT, (h.error, h.frames, h.tests)))}


def _auto_keys(ref: MethodRef, a: AutoChoice) -> dict[str, Any]:
    return {
        "chosen": ref.chosen,
        "scores": {s.method: s.score for s in a.scores},
        "test_errors": {s.method: list(s.tests) for s in a.scores},
        "own_estimates": {s.method: s.own for s in a.scores},
        "group_quality": a.group_quality,
        "not_tested": {s.method: s.words for s in a.not_tested},
        "not_tested_reasons": {s.method: str(s.reason) for s in a.not_tested},
    }


# -- reading -----------------------------------------------------------------------------------


def read_fill_meta(rec: Mapping[str, Any]) -> tuple[MethodRef, FillParams | None, AutoChoice | None, str]:
    """(method reference, the method's record, auto's scores, subject) of a candidate's JSON
    record in any format. Raises ``ValueError`` when not even its method can be read."""
    p = rec.get("params") or {}
    if not isinstance(p, dict):
        raise ValueError("its params are not an object")
    ref = _read_ref(rec.get("ref"), rec.get("method"), p)
    params = _maybe(lambda: _read_params(p, ref), "the method's record")
    auto = _maybe(lambda: _read_auto(p), "auto's scores") if "scores" in p else None
    subject = p.get("subject")
    return ref, params, auto, subject if isinstance(subject, str) else ""


def read_request(rec: Mapping[str, Any], ref: MethodRef) -> Settings | None:
    """The request that made a candidate: beside its record (format 4) or inside its params (1-3)."""
    req = rec.get(REQUEST)
    if req is None and isinstance(rec.get("params"), dict):
        req = rec["params"].get(REQUEST)
    return from_request(req, ref.asked) if isinstance(req, dict) else None


def _maybe(read: Callable[[], T | None], what: str) -> T | None:
    try:
        return read()
    except (_Bad, ValueError, TypeError) as e:
        log.warning("a candidate's %s cannot be read (%s); the fill is restored without it", what, e)
        return None


def _read_ref(rec: Any, method: Any, p: dict) -> MethodRef:
    if isinstance(rec, dict):  # format 4
        pairs = [_seq(m) for m in _list(rec, "members")]
        members = tuple(BlendMember(_str_of(m[0]), _num_of(m[1])) for m in pairs if len(m) == 2)
        family = rec.get("family")
        known = Family(family) if family in set(Family) else None
        return MethodRef(_str(rec, "asked"), _str(rec, "chosen"), known, members)
    if not isinstance(method, str) or not method:
        raise ValueError("it names no method")
    asked, _, chosen = method.partition(":")  # formats 1-3 kept only the name: "auto:prior", "rigid"
    chosen = chosen or asked
    weights = p.get("weights") if chosen == BLEND else None
    members = tuple(BlendMember(str(m), _num_of(w)) for m, w in weights.items()) if isinstance(weights, dict) else ()
    return MethodRef(asked, chosen, family_of(chosen), members)


def _kind(p: dict, ref: MethodRef) -> str | None:
    """The method whose record ``p`` is: said by format 4, else the chosen method, else (a blend
    of formats 1-3 carries its lead member's record) told by the keys only that method writes."""
    kind = p.get("kind")
    if isinstance(kind, str):
        return kind
    if ref.chosen in PARAMS:
        return ref.chosen
    telling = {"k": "prior", "fit_frames": "rigid", "one_sided": "pattern", "support_before": "spline"}
    for key, method in telling.items():
        if key in p:
            return method
    return "linear" if "before" in p else None


def _read_params(p: dict, ref: MethodRef) -> FillParams | None:
    kind = _kind(p, ref)
    if kind == "linear":
        return LinearParams(_int(p, "before"), _int(p, "after"), _holdout(p))
    if kind == "spline":
        return SplineParams(_int(p, "support_before"), _int(p, "support_after"), _int(p, "spline_support"), _holdout(p))
    if kind == "pattern":
        return PatternParams(DonorChoice(_str(p, "donor_chosen_by")), _bool(p, "one_sided"), _holdout(p))
    if kind == "rigid":
        sets = tuple(tuple(_str_of(x) for x in _seq(d)) for d in p.get("donor_sets") or ())
        return RigidParams(
            DonorChoice(_str(p, "donor_chosen_by")),
            _int(p, "fit_frames"),
            _num(p, "offset_drift"),
            tuple(_str_of(x) for x in _list(p, "sides")),
            _num(p, "fit_scatter"),
            _num(p, "quality_uncalibrated"),
            sets,
            tuple(_num_of(w) for w in p.get("set_weights") or ()),
        )
    if kind == "prior":
        held = None
        if all(k in p for k in _PRIOR_HOLDOUT):
            held = PriorHoldOut(_num(p, "quality_holdout"), _num(p, "holdout_frames"), _int(p, "tests"))
        search = p.get("search")
        part = None
        if all(k in p for k in _PRIOR_PART):
            part = PriorPart(
                tuple(_str_of(x) for x in _list(p, "part_features")),
                tuple(_str_of(x) for x in _list(p, "part_seen_from")),
                _num(p, "part_weight"),
                _num(p, "part_test_error"),
                _num(p, "part_whole_test_error"),
            )
        return PriorParams(
            _int(p, "k"),
            _num(p, "w_pose"),
            _num(p, "w_motion"),
            _num(p, "w_smooth"),
            _num(p, "w_skeleton") if "w_skeleton" in p else None,  # a fill from before the skeleton term
            _bool(p, "self_prior"),
            _str(p, "database") if "database" in p else "",
            _int(p, "database_frames") if "database_frames" in p else 0,
            Search(search) if search in set(Search) else None,
            _num(p, "quality_spread") if "quality_spread" in p else None,
            _bool(p, "two_borders") if "two_borders" in p else True,
            held,
            part,
        )
    return None  # a method this version does not know


def _holdout(p: dict) -> HoldOut | None:
    if not all(k in p for k in _HOLDOUT):
        return None
    return HoldOut(_int(p, "tests"), _int(p, "test_frames"), _num(p, "quality_uncalibrated"))


def _read_auto(p: dict) -> AutoChoice:
    scores, tests, own = _dict(p, "scores"), _dict(p, "test_errors"), _dict(p, "own_estimates")
    rows = tuple(
        MethodScore(str(m), _opt_num(v), _opt_num(own.get(m)), tuple(_opt_num(e) for e in _seq(tests.get(m, []))))
        for m, v in scores.items()
    )
    words, reasons = _dict(p, "not_tested"), p.get("not_tested_reasons")
    reasons = reasons if isinstance(reasons, dict) else {}
    skips = tuple(Skip(str(m), _reason(reasons.get(m), _str_of(w)), _str_of(w)) for m, w in words.items())
    return AutoChoice(rows, _opt_num(p.get("group_quality")), skips)


def _reason(value: Any, words: str) -> SkipReason:
    """The reason as format 4 stores it; formats 1-3 kept only the words, of which two were fixed."""
    if value in set(SkipReason):
        return SkipReason(value)
    if words == ONLY_METHOD_WORDS:
        return SkipReason.ONLY_METHOD
    return SkipReason.CANNOT_FILL if words == CANNOT_FILL_WORDS else SkipReason.NO_CHANCE


# -- checked fields ----------------------------------------------------------------------------


def _num_of(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _Bad(f"{v!r} is not a number")
    return float(v)


def _opt_num(v: Any) -> float | None:
    return None if v is None else _num_of(v)


def _str_of(v: Any) -> str:
    if not isinstance(v, str):
        raise _Bad(f"{v!r} is not text")
    return v


def _seq(v: Any) -> list:
    if not isinstance(v, list):
        raise _Bad(f"{v!r} is not a list")
    return v


def _num(d: dict, key: str) -> float:
    return _num_of(d.get(key))


def _int(d: dict, key: str) -> int:
    v = d.get(key)
    if isinstance(v, bool) or not isinstance(v, int):
        raise _Bad(f"{key} {v!r} is not a whole number")
    return v


def _bool(d: dict, key: str) -> bool:
    v = d.get(key)
    if not isinstance(v, bool):
        raise _Bad(f"{key} {v!r} is not true or false")
    return v


def _str(d: dict, key: str) -> str:
    return _str_of(d.get(key))


def _list(d: dict, key: str) -> list:
    return _seq(d.get(key))


def _dict(d: dict, key: str) -> dict:
    v = d.get(key)
    if not isinstance(v, dict):
        raise _Bad(f"{key} is not an object")
    return v
