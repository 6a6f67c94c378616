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
from dataclasses import asdict, dataclass, field
from pathlib import Path

from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.core.export import export_take
from mocapfill_gui.core.files import atomic_write
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.take import file_sha256, load_take
from mocapfill_gui.engine.api import Cancelled, FillContext, FillOptions, GapFill
from mocapfill_gui.engine.dispatch import fill_gaps

log = logging.getLogger(__name__)
RECORDS = ".mocapfill-batch"


@dataclass(frozen=True)
class BatchSettings:
    """What every take of a batch is filled with (the ``mocapfill fill`` options)."""

    method: str = "auto"
    prior: tuple[str, ...] = ()
    max_quality: float | None = None  # leave fills estimated worse than this missing
    max_gap_s: float | None = None
    k: int = FillOptions.k
    w_pose: float = FillOptions.w_pose
    w_motion: float = FillOptions.w_motion
    w_smooth: float = FillOptions.w_smooth
    self_prior: bool = True
    time_limit_s: float = 1800.0  # per take, loading and filling
    overwrite: bool = False  # replace outputs this batch did not write

    def fill_options(self) -> FillOptions:
        return FillOptions(method=self.method, max_gap_s=self.max_gap_s, k=self.k, w_pose=self.w_pose,
                           w_motion=self.w_motion, w_smooth=self.w_smooth, self_prior=self.self_prior,
                           prior=list(self.prior) or None)  # fmt: skip

    def key(self) -> str:
        """Identity of the settings that shape an output (not the time limit or overwrite)."""
        d = asdict(self)
        for k in ("time_limit_s", "overwrite"):
            d.pop(k)
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


@dataclass
class GapRow:
    """One gap of the report."""

    take: str  # path relative to the batch's sources
    subject: str
    marker: str
    first_frame: int  # the file's own frame numbers, inclusive
    last_frame: int
    frames: int
    method: str
    quality: float | None
    unit: str
    written: bool
    reason: str = ""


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
    rows: list[GapRow] = field(default_factory=list)


def record_path(out_root: Path, rel: str) -> Path:
    return out_root / RECORDS / "records" / f"{hashlib.sha256(rel.encode()).hexdigest()[:24]}.json"


def _read_record(path: Path) -> dict:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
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


def _row(take, rel: str, o, unit: str) -> GapRow:
    g = o.gap
    label = take.labels[g.marker]
    subject = label.rsplit(":", 1)[0] if ":" in label else ""
    filled = isinstance(o, GapFill)
    return GapRow(rel, subject, take.canonical[g.marker], take.first_frame + g.start, take.first_frame + g.stop - 1,
                  g.frames, o.method, (o.quality if filled else None), unit, False,
                  "" if filled else o.reason)  # fmt: skip


def run_take(source: str, output: str, rel: str, out_root: str, settings: BatchSettings) -> TakeResult:
    """Fill ``source`` into ``output``; never raises for a bad take (the result says why)."""
    t0 = time.monotonic()
    src, out, root = Path(source), Path(output), Path(out_root)
    result = TakeResult(rel, source, output, "failed")
    rec_path = record_path(root, rel)
    try:
        source_sha = file_sha256(src)
        record = _read_record(rec_path)
        if up_to_date(out, record, source_sha, settings):
            result.status, result.gaps, result.filled = "up to date", record.get("gaps", 0), record.get("filled", 0)
            result.rows = [GapRow(**row) for row in record.get("rows", []) if isinstance(row, dict)]
            return result
        ours = record.get("output") == str(out)
        if out.exists() and not (ours or settings.overwrite):
            result.error = f"{out}: already exists and was not written by this batch; remove it or use --overwrite"
            return result
        deadline = t0 + settings.time_limit_s
        take = load_take(src, timeout=max(1.0, min(60.0, settings.time_limit_s)))
        if take.sha256 != source_sha:
            raise MocapfillError(src, "the file changed while the batch was reading it")
        gaps = find_gaps(take.positions).gaps
        ctx = FillContext.from_take(take)
        outcomes = fill_gaps(ctx, gaps, settings.fill_options(), cancel=lambda: time.monotonic() > deadline)
        rows = [_row(take, rel, o, ctx.units) for o in outcomes]
        fills = {}
        for o, row in zip(outcomes, rows):
            if not isinstance(o, GapFill):
                continue
            if settings.max_quality is not None and (o.quality is None or o.quality > settings.max_quality):
                row.reason = (f"estimated error {o.quality:.3g} {ctx.units} is worse than --max-quality "
                              f"{settings.max_quality:g}" if o.quality is not None else
                              "no quality estimate, and --max-quality asks for one")  # fmt: skip
                continue
            fills[o.gap] = o.values
            row.written = True
        out.parent.mkdir(parents=True, exist_ok=True)
        rec_path.parent.mkdir(parents=True, exist_ok=True)
        claim = {"state": "writing", "source": str(src), "source_sha256": source_sha, "output": str(out),
                 "settings": settings.key()}  # fmt: skip
        atomic_write(rec_path, json.dumps(claim).encode())
        export_take(take, fills, out, overwrite=True)
        done = dict(claim, state="done", output_sha256=file_sha256(out), gaps=len(gaps), filled=len(fills),
                    rows=[asdict(r) for r in rows])  # fmt: skip
        atomic_write(rec_path, json.dumps(done).encode())
        result.status, result.gaps, result.filled, result.rows = "filled", len(gaps), len(fills), rows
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
