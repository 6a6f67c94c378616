"""Which method and settings produced a candidate, in words and as settings to ask for again.

A candidate carries what the engine knows (``GapFill.ref``, ``params``, ``donors``); what the
technician asked for (the method chosen, k, the weights, the donors picked, the prior's files)
is the request (``Settings``) the review keeps beside it (``GapEntry.request``), so the panel
can say which settings produced the candidate on screen, and load them back, whatever was
changed since. A candidate without a request (from an older autosave) is described from what
its own record says.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from mocapfill_gui.engine.api import FillOptions, GapFill
from mocapfill_gui.engine.fill_meta import DonorChoice, Family, PatternParams, PriorParams, RigidParams

# the prior's weights (FillOptions fields) and their names in words, in the panel's order
WEIGHTS = (("w_pose", "pose"), ("w_motion", "motion"), ("w_smooth", "smoothness"), ("w_skeleton", "skeleton"))


def request_settings(options: FillOptions) -> dict[str, Any]:
    """The technician's request as plain data (JSON-able), for ``stamp``."""
    prior = options.prior
    if isinstance(prior, (str, Path)):
        paths = [str(prior)]
    elif isinstance(prior, Sequence):
        paths = [str(p) for p in prior]
    else:  # None (the take's own frames) or a database built in memory
        paths = [] if prior is None else [prior.name]
    return {
        "method": options.method,
        "k": int(options.k),
        **{f: float(getattr(options, f)) for f, _ in WEIGHTS},
        "self_prior": bool(options.self_prior),
        "donors": list(options.donors or ()),
        "prior": paths,
        "label_map": [list(p) for p in options.label_map],
    }


@dataclass(frozen=True)
class Settings:
    """What to put in the fill panel to ask for this candidate again: the request that made it."""

    method: str
    k: int | None = None
    w_pose: float | None = None
    w_motion: float | None = None
    w_smooth: float | None = None
    w_skeleton: float | None = None  # None: a candidate from before the skeleton term
    self_prior: bool | None = None
    donors: tuple[str, ...] = ()
    prior: tuple[str, ...] | None = None  # None: not known (a candidate from before requests were kept)
    label_map: tuple[tuple[str, str], ...] = ()

    @property
    def uses_prior(self) -> bool:
        return self.method in ("prior", "auto")

    def record(self) -> dict[str, Any]:
        """As plain data (JSON-able), the shape ``request_settings`` gives and ``from_request`` reads."""
        return {
            "method": self.method,
            "k": self.k,
            **{f: getattr(self, f) for f, _ in WEIGHTS},
            "self_prior": self.self_prior,
            "donors": list(self.donors),
            "prior": None if self.prior is None else list(self.prior),
            "label_map": [list(p) for p in self.label_map],
        }


def settings_of(c: GapFill, request: Settings | None = None) -> Settings:
    """The request that made ``c``, else what its own record says (a candidate from an older autosave)."""
    if request is not None:
        return request
    p = c.params
    own = Settings(c.ref.asked, donors=tuple(c.donors) if _chosen_by_user(c) else ())
    if not isinstance(p, PriorParams):
        return own
    return replace(own, k=p.k, self_prior=p.self_prior, **{f: getattr(p, f) for f, _ in WEIGHTS})


def _chosen_by_user(c: GapFill) -> bool:
    return isinstance(c.params, (PatternParams, RigidParams)) and c.params.donor_chosen_by is DonorChoice.USER


def from_options(options: FillOptions) -> Settings:
    """The fill panel's settings, to compare with a candidate's."""
    return from_request(request_settings(options), options.method)


def from_request(req: dict, method: str = "") -> Settings:
    """``Settings`` from a stamped request (checked field by field: it comes from the autosave)."""
    prior = req.get("prior")
    asked = Settings(
        str(req.get("method") or method),
        k=_int(req.get("k")),
        self_prior=bool(req["self_prior"]) if req.get("self_prior") is not None else None,
        donors=tuple(str(d) for d in req.get("donors") or ()) if isinstance(req.get("donors"), list) else (),
        prior=tuple(str(p) for p in prior) if isinstance(prior, list) else None,
        label_map=tuple(
            (str(q[0]), str(q[1])) for q in req.get("label_map") or () if isinstance(q, list) and len(q) == 2
        ),
    )
    return replace(asked, **_weights_in(req))


def _weights_in(d: dict) -> dict[str, Any]:
    """The weight fields of a request (``None`` where one is missing or not a number)."""
    return {f: _float(d.get(f)) for f, _ in WEIGHTS}


def _int(v) -> int | None:
    try:
        return None if v is None else int(v)
    except (TypeError, ValueError):
        return None


def _float(v) -> float | None:
    try:
        return None if v is None else float(v)
    except (TypeError, ValueError):
        return None


def _num(v: float) -> str:
    return f"{v:g}"


def short_text(c: GapFill, request: Settings | None = None) -> str:
    """The settings in a few characters, for a table cell: "k 32 · 1/30/1000/10", "LWRB", "3 donors"."""
    s, chosen = settings_of(c, request), c.ref.chosen
    if c.ref.family is Family.PRIOR and s.k is not None:
        w = "/".join(_num(v) for v in _weights(s).values())
        return f"k {s.k}" + (f" · {w}" if w else "")
    if chosen in ("pattern", "rigid") and c.donors:
        return c.donors[0] if len(c.donors) == 1 else f"{len(c.donors)} donors"
    return ""


def _weights(s: Settings) -> dict[str, float]:
    """The weights the candidate records, by name in words (an older one lacks the skeleton's)."""
    return {name: v for f, name in WEIGHTS if (v := getattr(s, f)) is not None}


def describe(c: GapFill, to_mm: float = 1.0, compact: bool = False, request: Settings | None = None) -> str:
    """One line for the panel: method, the settings that mattered, the prior, the error range (or,
    for a fill saved before ranges, the estimate) and in full what the range rests on.

    ``compact``: "prior · k 32 · w 1/30/1000/10 · own frames · demo_prior_01 +3 · 8.6, 4.1–17 mm"."""
    s = settings_of(c, request)
    parts = [c.method]
    if c.ref.family is Family.PRIOR:  # k, the weights and the prior made this fill
        if s.k is not None:
            parts.append(f"k {s.k}")
        w = _weights(s)
        if w and compact:
            parts.append("w " + "/".join(_num(v) for v in w.values()))
        elif w:
            parts.append(", ".join(f"{n} {_num(v)}" for n, v in w.items()))
        if s.self_prior is not None:
            parts.append("own frames" if s.self_prior else "database only")
        parts.append(prior_text(s, c, compact))
    if c.donors:
        who = "chosen" if _chosen_by_user(c) else "auto"
        shown = ", ".join(c.donors[: 2 if compact else 4]) + (" …" if len(c.donors) > (2 if compact else 4) else "")
        parts.append(f"donors {shown}" + ("" if compact else f" ({who})"))
    r = c.error_range
    if r is not None:  # the marker's range, and what it rests on (in full)
        parts.append(f"{r.marker.short(to_mm)} mm" if compact else r.marker.said(to_mm))
    elif c.quality is not None:
        parts.append(f"{c.quality * to_mm:.1f} mm" if compact else f"est. {c.quality * to_mm:.1f} mm")
    return " · ".join(p for p in parts if p)


def prior_text(s: Settings, c: GapFill, compact: bool = False) -> str:
    if s.prior is None:  # not recorded: the engine's name of the database, if it said
        db = c.params.database if isinstance(c.params, PriorParams) else ""
        return f"prior {db}" if db else ""
    if not s.prior:
        return "take's own frames only"
    names = [Path(p).stem if compact else Path(p).name for p in s.prior]
    keep = 1 if compact else 2
    return (
        ("" if compact else "prior ")
        + ", ".join(names[:keep])
        + (f" +{len(names) - keep}" if len(names) > keep else "")
    )


def same_files(a: Sequence[str], b: Sequence[str]) -> bool:
    """Whether two priors name the same files, however each path was written (relative or
    absolute, through a link, in another order): the fill came from those files."""

    def files(paths: Sequence[str]) -> set[str]:
        return {os.path.normcase(os.path.realpath(os.path.expanduser(str(p)))) for p in paths}

    return files(a) == files(b)


def differences(s: Settings, panel: Settings) -> list[str]:
    """Where the fill panel's settings differ from those that made the candidate (said in words)."""
    out = []
    if s.method != panel.method:
        out.append(f"method {panel.method} (candidate: {s.method})")
    if s.uses_prior and panel.uses_prior:
        for f, name in (("k", "k"), *WEIGHTS):
            a, b = getattr(s, f), getattr(panel, f)
            if a is not None and b is not None and abs(float(a) - float(b)) > 1e-9 * max(1.0, abs(float(a))):
                out.append(f"{name} {_num(b)} (candidate: {_num(a)})")
        if s.self_prior is not None and panel.self_prior is not None and s.self_prior != panel.self_prior:
            out.append("own frames " + ("on" if panel.self_prior else "off"))
        if s.prior is not None and panel.prior is not None and not same_files(s.prior, panel.prior):
            out.append("another prior")
    if s.donors and tuple(s.donors) != tuple(panel.donors):
        out.append("other donors")
    return out
