"""The fill report: one record per gap, saying what was done with it and why.

Format ``mocapfill-fill-report`` version 1 (README "Fill report"): frames as the file numbers
them (``first_frame``/``last_frame`` inclusive) with the 0-based ``start_index``/``stop_index``
(stop exclusive) beside them; quality (estimated RMS error) in millimetres whatever the take's
units, named by ``unit``, with the fill's 80 % error range (its group's too, where it vanished
with others). ``--max-quality`` compares the upper end of that range, a group's as one unit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mocapfill_gui.cli.common import LENGTH_UNIT, length_text, to_mm
from mocapfill_gui.core.gaps import Gap
from mocapfill_gui.core.take import Take
from mocapfill_gui.engine import UNIT_SCALE, FillOutcome, GapFill
from mocapfill_gui.engine.ranges import ErrorRange

if TYPE_CHECKING:
    from mocapfill_gui.engine import Finding

FORMAT, VERSION = "mocapfill-fill-report", 1


BOUND = "upper"  # which end of the error range --max-quality compares (docs/cli.md)
BOUND_WORDS = "the upper end of the fill's 80 % error range (its group's, for gaps that vanished together)"


@dataclass
class Decision:
    outcome: FillOutcome
    written: bool
    reason: str  # why not written ("" when written)
    quality_mm: float | None


def _range_text(r: ErrorRange, units: str) -> str:
    """ "10.5 mm, 80 % range 3.1–43.5 mm"."""
    mm = r.scaled(UNIT_SCALE.get(units, 1.0))
    return f"{mm.centre:.1f} mm, 80 % range {mm.low:.1f}–{mm.high:.1f} mm"


def decide(outcome: FillOutcome, units: str, max_quality_mm: float | None, unit_of: int = 1) -> Decision:
    """Whether a fill goes into the output: every fill, unless ``--max-quality`` says it is too poor:
    the upper end of its error range (of its group's, when ``unit_of`` > 1 gaps are decided as one)
    above the limit, or, for a fill with no range, its estimate."""
    if not isinstance(outcome, GapFill):
        return Decision(outcome, False, outcome.reason, None)
    q = to_mm(outcome.quality, units)
    if max_quality_mm is None:
        return Decision(outcome, True, "", q)
    fr = outcome.error_range
    r = (fr.group if unit_of > 1 else fr.marker) if fr is not None else None
    if r is not None:
        high = to_mm(r.high, units) or 0.0
        if high > max_quality_mm:
            whose = f"the error of its group of {unit_of} gaps" if unit_of > 1 else "its error"
            why = (
                f"{whose} may reach {length_text(high)} ({_range_text(r, units)}), "
                f"worse than --max-quality {length_text(max_quality_mm)}"
            )
            return Decision(outcome, False, why, q)
        return Decision(outcome, True, "", q)
    if q is None:
        return Decision(outcome, False, "the fill has no quality estimate and --max-quality is set", None)
    if q > max_quality_mm:
        why = f"estimated error {length_text(q)} is worse than --max-quality {length_text(max_quality_mm)}"
        return Decision(outcome, False, why, q)
    return Decision(outcome, True, "", q)


def decide_all(
    outcomes: Sequence[FillOutcome], units: str, max_quality_mm: float | None, groups: Mapping[Gap, tuple[Gap, ...]]
) -> list[Decision]:
    """Every outcome's decision; the gaps of a group with a group range go in or stay out together
    (a body part half filled is worse than one left for a person to judge)."""
    by_gap = {o.gap: o for o in outcomes}
    out = []
    for o in outcomes:
        members = groups.get(o.gap, (o.gap,))
        whole = len(members) > 1 and all(
            isinstance(m := by_gap.get(g), GapFill) and m.error_range is not None and m.error_range.group is not None
            for g in members
        )
        out.append(decide(o, units, max_quality_mm, len(members) if whole else 1))
    return out


def range_fields(r: ErrorRange | None, units: str) -> dict | None:
    """A range as the reports give it: millimetres, with what it rests on."""
    if r is None:
        return None
    mm = r.scaled(UNIT_SCALE.get(units, 1.0))
    return {"centre": round(mm.centre, 3), "low": round(mm.low, 3), "high": round(mm.high, 3), "basis": mm.basis}


def gap_fields(take: Take, gap: Gap) -> dict:
    """Where a gap is, as every report and table names it (the gaps JSON, the fill report)."""
    return {
        "marker": take.display_labels[gap.marker],
        "label": take.labels[gap.marker],
        "subject": take.subject_of[gap.marker] or None,
        "marker_index": gap.marker,
        "first_frame": take.frame_number(gap.start),
        "last_frame": take.frame_number(gap.stop - 1),
        "frames": gap.frames,
        "seconds": round(gap.frames / take.rate, 6),
        "start_index": gap.start,
        "stop_index": gap.stop,
    }


def finding_record(take: Take, f: Finding) -> dict:
    """A finding as the JSON of ``check`` and the fill report name it."""
    names = take.display_labels
    return {
        "kind": str(f.kind),
        "markers": [names[m] for m in f.markers],
        "marker_indices": list(f.markers),
        "subject": take.subject_of[f.target] or None,
        "first_frame": take.frame_number(f.start),
        "last_frame": take.frame_number(f.stop - 1),
        "frames": f.frames,
        "start_index": f.start,
        "stop_index": f.stop,
        "fix": f.fix,
        "confidence": round(float(f.confidence), 3),
        "basis": f.basis,
    }


def gap_record(take: Take, gap: Gap, d: Decision) -> dict:
    o = d.outcome
    fill = o if isinstance(o, GapFill) else None
    fr = fill.error_range if fill is not None else None
    return {
        **gap_fields(take, gap),
        "method": o.method,
        "quality": None if d.quality_mm is None else round(d.quality_mm, 3),
        "unit": LENGTH_UNIT,
        "quality_basis": fill.quality_basis if fill is not None else "",
        "error_range": range_fields(fr.marker, take.units) if fr is not None else None,
        "group_range": range_fields(fr.group, take.units) if fr is not None else None,
        "group_size": fr.group_size if fr is not None else 1,
        "written": d.written,
        "reason": d.reason or None,
    }


def build_report(
    take: Take,
    decisions: list[Decision],
    method: str,
    output: str | None,
    max_quality_mm: float | None,
    settings: dict | None = None,
    fixes: list[Finding] | None = None,
) -> dict:
    """The report of one fill; ``settings``: what was asked for (``provenance.request_settings``),
    so a fill can be asked for again from its report; ``fixes``: the check's findings ``--fix``
    applied before the fill (None: none was asked for)."""
    records = [gap_record(take, d.outcome.gap, d) for d in decisions]
    written = [d for d in decisions if d.written]
    too_poor = [d for d in decisions if not d.written and isinstance(d.outcome, GapFill)]
    return {
        "format": FORMAT,
        "version": VERSION,
        "take": str(take.path),
        "output": output,
        "method": method,
        "take_units": take.units,
        "quality_unit": LENGTH_UNIT,
        "max_quality": max_quality_mm,
        "max_quality_compares": BOUND_WORDS,
        "settings": settings,
        "first_frame": take.first_frame,
        "summary": {
            "gaps": len(decisions),
            "written": len(written),
            "too_poor": len(too_poor),
            "unfilled": len(decisions) - len(written) - len(too_poor),
            "samples_written": sum(d.outcome.gap.frames for d in written),
            "samples_missing": sum(d.outcome.gap.frames for d in decisions),
            "fixes": len(fixes or []),
        },
        "fixes": [finding_record(take, f) for f in fixes] if fixes is not None else None,
        "gaps": records,
    }


def summary_line(report: dict, wrote: str) -> str:
    s = report["summary"]
    fixed = (
        f"fixed {s['fixes']} finding{'s' if s['fixes'] != 1 else ''}, then " if report.get("fixes") is not None else ""
    )
    line = fixed + (
        f"filled {s['written']} of {s['gaps']} gaps ({s['samples_written']} of {s['samples_missing']} missing samples) "
        f"with {report['method']}"
    )
    if s["too_poor"]:
        line += f"; {s['too_poor']} left missing as they may err more than --max-quality {report['max_quality']:g} mm"
    if s["unfilled"]:
        line += f"; {s['unfilled']} could not be filled"
    return f"{line}; wrote {wrote}"
