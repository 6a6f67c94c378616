"""The batch's report: one JSON document, and one CSV for spreadsheets (a row per take and per gap).

Written atomically, after the run and after an interruption, so the report always matches the
outputs that exist. Text cells of the CSV are written as the TRC/CSV exports write labels: control
characters and line breaks escaped, and a leading ``'`` where a spreadsheet would run a formula.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from mocapfill_gui.cli.batch_job import TakeResult
from mocapfill_gui.core.export_text import csv_text_cell, text_label
from mocapfill_gui.core.output_set import Outputs

TAKE_COLUMNS = ["take", "status", "seconds", "gaps", "filled", "error", "source", "output"]
GAP_COLUMNS = ["take", "marker", "subject", "first_frame", "last_frame", "frames", "method", "quality", "unit",
               "written", "reason", "label", "marker_index", "start_index", "stop_index",
               "quality_basis", "range_centre", "range_low", "range_high", "range_basis", "group_size",
               "group_range_low", "group_range_high"]  # the fill report's gap records (cli/report.py)  # fmt: skip


def _flat(g: dict) -> dict:
    """A gap record with its ranges as columns (a spreadsheet has no nested cells)."""
    r, gr = g.get("error_range") or {}, g.get("group_range") or {}
    return {
        **g,
        "range_centre": r.get("centre"),
        "range_low": r.get("low"),
        "range_high": r.get("high"),
        "range_basis": r.get("basis"),
        "group_range_low": gr.get("low"),
        "group_range_high": gr.get("high"),
    }


def summary(results: list[TakeResult], total: int, interrupted: bool) -> dict:
    by = {s: sum(r.status == s for r in results) for s in ("filled", "up to date", "failed")}
    return {
        "takes": total,
        "finished": len(results),
        "filled": by["filled"],
        "up_to_date": by["up to date"],
        "failed": by["failed"],
        "not_run": total - len(results),
        "gaps_filled": sum(r.filled for r in results if r.status == "filled"),
        "fixes": sum(len(r.fixes) for r in results if r.status in ("filled", "up to date")),
        "interrupted": interrupted,
    }


def document(results: list[TakeResult], total: int, interrupted: bool, settings: dict) -> dict:
    ordered = sorted(results, key=lambda r: r.take)
    return {
        "format": "mocapfill-batch-report/1",
        "summary": summary(results, total, interrupted),
        "settings": settings,
        "takes": [{k: getattr(r, k) for k in TAKE_COLUMNS} for r in ordered],
        "gaps": [row for r in ordered for row in r.rows],
        "fixes": [row for r in ordered for row in r.fixes],
    }


def _fix_as_gap_row(f: dict) -> dict:
    """A fix applied before the fill in the gap rows' columns: its markers, frames, what was done
    (``swap: swap back``) and why (``reason``, the finding's basis; ``quality_basis``, its confidence)."""
    return {
        "take": f["take"],
        "marker": " ".join(f["markers"]),
        "subject": f["subject"],
        "first_frame": f["first_frame"],
        "last_frame": f["last_frame"],
        "frames": f["frames"],
        "method": f"{f['kind']}: {f['fix']}",
        "written": True,
        "reason": f["basis"],
        "marker_index": " ".join(str(m) for m in f["marker_indices"]),
        "start_index": f["start_index"],
        "stop_index": f["stop_index"],
        "quality_basis": f"confidence {f['confidence']}",
    }


def _cell(value: object) -> object:
    return csv_text_cell(text_label(value)) if isinstance(value, str) else value


def write(path: Path, doc: dict) -> list[Path]:
    """REPORT.json (as given) and REPORT.csv beside it; returns both paths."""
    path = Path(path)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["row", *TAKE_COLUMNS, *[c for c in GAP_COLUMNS if c != "take"]])
    for t in doc["takes"]:
        w.writerow(["take", *[_cell(t[c]) for c in TAKE_COLUMNS], *[""] * (len(GAP_COLUMNS) - 1)])
    fixes = [_fix_as_gap_row(f) for f in doc.get("fixes", [])]
    for kind, rows in (("fix", fixes), ("gap", [_flat(g) for g in doc["gaps"]])):
        for g in rows:
            cells = ["" if g.get(c) is None else _cell(g.get(c)) for c in GAP_COLUMNS if c != "take"]
            w.writerow([kind, _cell(g["take"]), *[""] * (len(TAKE_COLUMNS) - 1), *cells])
    csv_path = path.with_suffix(".csv")
    with Outputs() as both:  # the two together, or neither
        both.add(path, json.dumps(doc, indent=1).encode("utf-8"))
        both.add(csv_path, buf.getvalue().encode("utf-8"))
        both.publish()
    return [path, csv_path]
