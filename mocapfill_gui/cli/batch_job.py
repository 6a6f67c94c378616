"""One take of a batch: fill it, write it, say what happened — the unit of work a Dask worker runs.

Everything here is plain data and plain functions (picklable, Qt-free), so a worker on any
machine of a cluster can run it with nothing but the package and the shared folders. The take is
read through the guarded loader (its own time and memory bound), the fill stops at the take's
time limit through the engine's cancel hook, and the output is written atomically: a worker
killed at any moment leaves no partial file, only a record saying the take was being written,
so a rerun redoes exactly that take.

A take is skipped when its output is there, unchanged since this batch wrote it, from the same
input bytes and settings (the record in ``OUTDIR/.mocapfill-batch/``): a rerun resumes.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

from mocapfill_gui.cli.common import with_truncation_hint
from mocapfill_gui.cli.report import finding_record, gap_record
from mocapfill_gui.cli.take_fill import FixRequest, apply_fixes, fill_take
from mocapfill_gui.core.errors import MocapfillError, TruncatedTake
from mocapfill_gui.core.export import export_take
from mocapfill_gui.core.files import atomic_write
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.regular_files import read_regular
from mocapfill_gui.core.take import check_path, file_sha256, load_take
from mocapfill_gui.engine import Cancelled, FillOptions
from mocapfill_gui.engine.ranges import table_identity

log = logging.getLogger(__name__)
RECORDS = ".mocapfill-batch"
RECORD_BYTES = 64 * 2**20  # a record holds a take's gap rows: far below this, however many gaps


@dataclass(frozen=True)
class BatchSettings:
    """What every take of a batch is filled with: the options ``mocapfill fill`` would build."""

    options: FillOptions = field(default_factory=FillOptions)
    max_quality_mm: float | None = None  # leave fills estimated worse than this missing
    fixes: FixRequest = field(default_factory=FixRequest)  # the check's findings fixed before the fill
    time_limit_s: float = 1800.0  # per take, loading and filling
    overwrite: bool = False  # replace outputs this batch did not write
    accept_truncated: bool = False  # read a take cut short as its complete frames (else it fails)

    def key(self) -> str:
        """Identity of what shapes an output (not the time limit or overwrite)."""
        table = (table_identity(self.options.calibration),) if self.max_quality_mm is not None else ()
        shape = (self.options, self.max_quality_mm) + table + ((self.fixes,) if self.fixes.kinds else ())
        return hashlib.sha256(repr(shape).encode()).hexdigest()[:16]

    def described(self) -> dict:
        o = self.options
        sources = list(o.prior) if isinstance(o.prior, list | tuple) else [] if o.prior is None else [o.prior]
        fix = {"fix": [str(k) for k in self.fixes.kinds], "fix_confidence": self.fixes.min_confidence}
        return {"method": o.method, "prior": sources, "max_quality_mm": self.max_quality_mm,
                "max_gap_s": o.max_gap_s, "max_gap_frames": o.max_gap_frames, **o.described(),
                **(fix if self.fixes.kinds else {}),
                "time_limit_s": self.time_limit_s, "calibration": o.calibration}  # fmt: skip


@dataclass
class TakeResult:
    """One take of the report."""

    take: str
    source: str
    output: str
    status: str  # "filled", "up to date", "failed"
    seconds: float = 0.0
    gaps: int = 0
    filled: int = 0
    error: str = ""
    rows: list[dict] = field(default_factory=list)  # the fill report's gap records, each with its take
    fixes: list[dict] = field(default_factory=list)  # the fill report's records of the fixes applied


def records_dir(out_root: Path) -> Path:
    return out_root / RECORDS / "records"


def record_path(out_root: Path, rel: str) -> Path:
    return records_dir(out_root) / f"{hashlib.sha256(rel.encode()).hexdigest()[:24]}.json"


def _read_record(path: Path) -> dict:
    try:
        doc = json.loads(read_regular(path, RECORD_BYTES).decode("utf-8"))
    except (OSError, ValueError, RecursionError):  # missing, damaged, or not a file: the take is redone
        return {}
    return doc if isinstance(doc, dict) else {}


def up_to_date(out: Path, record: dict, source_sha: str, settings: BatchSettings) -> bool:
    return bool(
        record.get("state") == "done"
        and record.get("source_sha256") == source_sha
        and record.get("settings") == settings.key()
        and out.is_file()
        and record.get("output_sha256") == file_sha256(out)
    )


def _skipped(result: TakeResult, record: dict) -> TakeResult:
    result.status, result.gaps, result.filled = "up to date", record.get("gaps", 0), record.get("filled", 0)
    result.rows = [row for row in record.get("rows", []) if isinstance(row, dict)]
    result.fixes = [row for row in record.get("fixes", []) if isinstance(row, dict)]
    return result


def if_up_to_date(source: str, output: str, rel: str, out_root: str, settings: BatchSettings) -> TakeResult | None:
    """The take's "up to date" result when its output is, else None (also where it cannot be
    told here: ``run_take`` then looks again, and says why). The batch asks this before it
    starts any worker, so a rerun with nothing to do answers at once."""
    t0 = time.monotonic()
    try:
        record = _read_record(record_path(Path(out_root), rel))
        if record.get("state") != "done" or not Path(output).is_file():
            return None
        check_path(Path(source))  # never a wait on a pipe
        if not up_to_date(Path(output), record, file_sha256(Path(source)), settings):
            return None
    except (OSError, MocapfillError):
        return None
    result = _skipped(TakeResult(rel, source, output, "failed"), record)
    result.seconds = time.monotonic() - t0
    return result


def run_take(source: str, output: str, rel: str, out_root: str, settings: BatchSettings) -> TakeResult:
    """Fill ``source`` into ``output``; never raises for a bad take (the result says why)."""
    t0 = time.monotonic()
    src, out, root = Path(source), Path(output), Path(out_root)
    result = TakeResult(rel, source, output, "failed")
    rec_path = record_path(root, rel)
    try:
        check_path(src)  # a pipe, a dead link or a folder named .c3d: its line of the report, never a wait
        source_sha = file_sha256(src)
        record = _read_record(rec_path)
        if up_to_date(out, record, source_sha, settings):
            return _skipped(result, record)
        ours = record.get("output") == str(out)
        if out.exists() and not (ours or settings.overwrite):
            result.error = f"{out}: already exists and was not written by this batch; remove it or use --overwrite"
            return result
        deadline = t0 + settings.time_limit_s
        take = load_take(src, timeout=max(1.0, min(60.0, settings.time_limit_s)),
                         accept_truncated=settings.accept_truncated)  # fmt: skip
        if take.sha256 != source_sha:
            raise MocapfillError(src, "the file changed while the batch was reading it")
        take_fixed = apply_fixes(take, settings.fixes)
        take = take_fixed.take
        fixes = [{"take": rel, **finding_record(take, f)} for f in take_fixed.applied]
        gaps = find_gaps(take.positions).gaps
        done = fill_take(take, gaps, settings.options, settings.max_quality_mm,
                         cancel=lambda: time.monotonic() > deadline)  # fmt: skip
        fills = done.fills
        rows = [{"take": rel, **gap_record(take, d.outcome.gap, d)} for d in done.decisions]
        out.parent.mkdir(parents=True, exist_ok=True)
        rec_path.parent.mkdir(parents=True, exist_ok=True)
        claim = {"state": "writing", "source": str(src), "source_sha256": source_sha, "output": str(out),
                 "settings": settings.key()}  # fmt: skip
        atomic_write(rec_path, json.dumps(claim).encode())
        export_take(take, fills, out, overwrite=True)
        record = dict(claim, state="done", output_sha256=file_sha256(out), gaps=len(gaps), filled=len(fills),
                      rows=rows, fixes=fixes)  # fmt: skip
        atomic_write(rec_path, json.dumps(record).encode())
        result.status, result.gaps, result.filled, result.rows = "filled", len(gaps), len(fills), rows
        result.fixes = fixes
    except TruncatedTake as e:
        result.error = str(with_truncation_hint(e))
    except Cancelled:
        result.error = f"{src}: filling took longer than the time limit of {settings.time_limit_s:g} s; nothing written"
    except MocapfillError as e:
        result.error = str(e)
    except Exception as e:  # a bug must cost this take an error line, not the whole batch
        log.exception("batch: %s failed", src)
        result.error = f"{src}: unexpected {type(e).__name__}: {e}"
    finally:
        result.seconds = time.monotonic() - t0
    return result
