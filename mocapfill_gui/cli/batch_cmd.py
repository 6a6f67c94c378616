"""``mocapfill batch SOURCES... -o OUTDIR``: clean a whole archive on Dask distributed.

Every C3D take under the sources is filled as ``mocapfill fill`` would fill it alone and written
to OUTDIR at the same relative path; a rerun skips takes whose output is up to date (resume).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import signal
import sys
import threading
import time
from pathlib import Path

from mocapfill_gui.cli import batch_report
from mocapfill_gui.cli.batch_job import BatchSettings, TakeResult, if_up_to_date, records_dir
from mocapfill_gui.cli.batch_paths import check_output_folder, report_paths
from mocapfill_gui.cli.batch_run import Cluster, Progress, discover, run_batch
from mocapfill_gui.cli.common import parse_length_mm
from mocapfill_gui.cli.fill_cmd import add_fill_options, fixes_from_args, options_from_args
from mocapfill_gui.cli.scheduler import parse_address
from mocapfill_gui.core.files import sweep_dead_writers


def _positive(kind):
    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"must be a positive number, not {text}")
        return v

    return parse


def configure(p: argparse.ArgumentParser) -> None:
    """``mocapfill batch``'s description, options and what runs it (cli/main.py names the command)."""
    d = BatchSettings()
    p.description = (
        "Fill every C3D take under SOURCES as 'mocapfill fill' would fill it alone and write it to "
        "OUTDIR at the same relative path. Takes whose output is already up to date are skipped, so a rerun resumes."
    )
    p.add_argument("sources", nargs="+", metavar="SOURCE", help="C3D takes or folders (searched recursively)")
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="folder for the cleaned takes")
    add_fill_options(p)
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_positive(int), metavar="N", help="local worker processes (default: cores)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--time-limit", type=_positive(float), default=d.time_limit_s, metavar="SECONDS",
                   help=f"per take: longer takes are reported, not written (default {d.time_limit_s:g})")  # fmt: skip
    p.add_argument("--report", metavar="REPORT.json", help="report (JSON; a CSV is written beside it); "
                   "default OUTDIR/mocapfill-batch-report.json")  # fmt: skip
    p.add_argument("--overwrite", action="store_true", help="replace outputs this batch did not write")
    p.set_defaults(run=run)


def settings_from_args(args) -> BatchSettings:
    """The same options as ``mocapfill fill`` builds, with every prior path made absolute (workers
    may run in another folder)."""
    if args.prior:
        args.prior = [str(Path(s).expanduser().absolute()) for s in args.prior]
    options = options_from_args(args)
    max_q = parse_length_mm(args.max_quality, "--max-quality") if args.max_quality is not None else None
    return BatchSettings(options=options, max_quality_mm=max_q, fixes=fixes_from_args(args),
                         time_limit_s=args.time_limit, overwrite=args.overwrite,
                         accept_truncated=args.accept_truncated)  # fmt: skip


def run(args) -> int:
    """Everything the batch will write is checked before the first take is read, and before a
    cluster is started or the output folder made: a bad path costs a message, not a run."""
    settings = settings_from_args(args)
    if args.scheduler:
        parse_address(args.scheduler)
    out_root = Path(args.output).expanduser().absolute()
    check_output_folder(out_root)
    jobs = discover(args.sources, out_root)
    report, _ = report_paths(args.report, out_root, jobs, args.overwrite)
    runnable = [j for j in jobs if not j.problem]
    t0 = time.monotonic()
    todo, done = [], []  # takes already done are told here: a rerun with nothing to do starts no cluster
    for j in runnable:
        told = if_up_to_date(str(j.source), str(j.output), j.rel, str(out_root), settings)
        if told is None:
            todo.append(j)
        else:
            done.append(told)
    # the scheduler is knocked on (or the local cluster started) before anything is created
    cluster = Cluster(args.workers, args.scheduler) if todo else None
    out_root.mkdir(parents=True, exist_ok=True)
    if cluster is not None:
        where = args.scheduler or f"a local cluster of {cluster.n_workers} workers"
        print(f"mocapfill batch: {len(todo)} of {len(jobs)} takes to fill on {where}", file=sys.stderr)
        if cluster.dashboard:
            print(f"Dask dashboard: {cluster.dashboard}", file=sys.stderr)
    elif runnable:
        print(f"mocapfill batch: all {len(runnable)} takes are up to date", file=sys.stderr)
    progress = Progress(len(jobs))
    results: list = []
    interrupted = False

    def got(r):
        results.append(r)
        progress.update(r)

    for j in jobs:  # entries that are no take file: a line of the report each
        if j.problem:
            got(TakeResult(j.rel, str(j.source), str(j.output), "failed", error=f"{j.source}: {j.problem}"))
    for r in done:
        got(r)
    try:
        if cluster is not None:
            run_batch(todo, out_root, settings, cluster, got)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        # A second Ctrl+C (or one that lands after the last take) must not cut the report short.
        with _sigint_ignored():
            progress.finish()
            if cluster is not None:
                cluster.close()
            _sweep_outputs(runnable, out_root)
            doc = batch_report.document(results, len(jobs), interrupted, settings.described())
            written = batch_report.write(report, doc)
    s = doc["summary"]
    print(
        f"{s['finished']} of {s['takes']} takes: {s['filled']} filled ({s['gaps_filled']} gaps"
        + (f", {s['fixes']} fixes" if settings.fixes.kinds else "")
        + "), "
        f"{s['up_to_date']} already up to date, {s['failed']} failed"
        + (f", {s['not_run']} not run (interrupted)" if interrupted else "")
        + f", in {time.monotonic() - t0:.0f} s; report {written[0]} (+ .csv)"
    )
    for r in sorted(results, key=lambda r: r.take):
        if r.status == "failed":
            print(f"failed {r.take}: {r.error}", file=sys.stderr)
    if interrupted:
        print("mocapfill batch: interrupted; finished takes are written, rerun to resume", file=sys.stderr)
        return 130
    return 1 if s["failed"] else 0


def _sweep_outputs(jobs, out_root: Path) -> None:
    """Temporaries of workers on this host that died mid-write (the retry may find its take up to
    date and never write beside them again); another host's are left, as their writer may live."""
    for folder in {j.output.parent for j in jobs} | {records_dir(out_root)}:
        sweep_dead_writers(folder)


@contextlib.contextmanager
def _sigint_ignored():
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
