"""Run a batch on Dask distributed: a LocalCluster by default, or an existing scheduler.

Each take is one task (``batch_job.run_take``); only paths and settings travel through the
scheduler, never take data or the prior database, which every worker opens from its path
(memory-mapped, its indexes cached per worker process across takes). Workers run one task at
a time with one BLAS thread (distributed's default environment), so N workers use N cores.
A worker that dies mid-take (out of memory, killed) loses nothing written: the take is retried
once on another worker, then reported. Ctrl+C cancels what has not finished, closes the
cluster and still writes the report of what did.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from mocapfill_gui.cli.batch_job import BatchSettings, TakeResult, run_take
from mocapfill_gui.cli.outputs import resolved
from mocapfill_gui.cli.scheduler import CONNECT_TIMEOUT_S, check_reachable, parse_address
from mocapfill_gui.cli.usage import UsageError
from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.core.regular_files import entry_problem

log = logging.getLogger(__name__)
MEMORY_PER_WORKER = "3GiB"  # a LocalCluster worker past this is restarted by its nanny; the take is reported


@dataclass(frozen=True)
class Job:
    source: Path
    output: Path
    rel: str  # the take's path relative to the source it was found in
    problem: str = ""  # why the entry is no take file (a pipe, a dead link, a folder named .c3d): reported, not run


def _found(p: Path, out_root: Path) -> list[Path]:
    """Every entry named .c3d under the folder ``p`` (not only regular files: a bad entry costs a
    line of the report, never silence), less those inside the batch's own output folder."""
    out = resolved(out_root)
    entries = sorted(q for q in p.rglob("*") if q.suffix.lower() == ".c3d")
    return [q for q in entries if out != resolved(q.parent) and out not in resolved(q.parent).parents]


def discover(sources: Iterable[str | Path], out_root: Path) -> list[Job]:
    """Every C3D take under the sources, with its output at the same relative path under ``out_root``.

    Refused (a usage error) when the output folder is a source folder or holds one, or when an
    output would be a source take: compared as resolved paths, however they are spelled."""
    jobs: dict[str, Job] = {}
    out = resolved(out_root)
    for s in sources:
        p = Path(s).expanduser().absolute()
        if p.is_dir():
            rp = resolved(p)
            if rp == out or out in rp.parents:
                where = "is" if rp == out else "holds"
                raise UsageError(f"the output folder {out_root} {where} the source folder {p}; outputs would replace "
                                 "or mix with the takes: choose an output folder outside the sources")  # fmt: skip
            pairs = [(q, q.relative_to(p).as_posix()) for q in _found(p, out_root)]
        elif p.exists() or p.is_symlink():
            pairs = [(p, p.name)]
        else:
            raise MocapfillError(p, "no such file or folder")
        for q, rel in pairs:
            if rel in jobs and jobs[rel].source != q:
                raise MocapfillError(q, f"has the same relative path {rel!r} as {jobs[rel].source}; "
                                        "outputs would collide — give the sources as separate batches")  # fmt: skip
            jobs[rel] = Job(q, out_root / rel, rel, entry_problem(q) or "")
    if not jobs:
        raise MocapfillError(", ".join(map(str, sources)), "no .c3d takes found")
    sources_at = {resolved(j.source): j.source for j in jobs.values() if not j.problem}
    for j in jobs.values():
        if resolved(j.output) in sources_at:
            raise UsageError(f"the output {j.output} would replace the source take {sources_at[resolved(j.output)]}; "
                             "choose an output folder outside the sources")  # fmt: skip
    return sorted(jobs.values(), key=lambda j: j.rel)


class Cluster:
    """A Dask client on a LocalCluster of ``workers`` processes, or on a running scheduler."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None):
        """A ``scheduler`` address is checked and knocked on first (``cli/scheduler.py``): a
        ``UsageError`` or a ``MocapfillError`` naming it, at once."""
        from dask.distributed import Client, LocalCluster

        self.cluster = None
        if scheduler:
            address = parse_address(scheduler)
            check_reachable(address, scheduler)
            try:
                self.client = Client(str(address), timeout=f"{2 * CONNECT_TIMEOUT_S:g}s")
            except (OSError, TimeoutError) as e:  # something listens there, but not a Dask scheduler
                raise MocapfillError(scheduler, f"no Dask scheduler answers there ({e})") from None
        else:
            n = workers or max(1, os.cpu_count() or 1)
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                        memory_limit=MEMORY_PER_WORKER, dashboard_address=":0")  # fmt: skip
            self.client = Client(self.cluster)

    @property
    def dashboard(self) -> str:
        """The dashboard's address, when there is one (it needs bokeh)."""
        try:
            import bokeh  # noqa: F401
        except ImportError:
            return ""
        try:
            return str(self.client.dashboard_link) if self.client.dashboard_link else ""
        except (AttributeError, KeyError, ValueError):
            return ""

    @property
    def n_workers(self) -> int:
        return len(self.client.scheduler_info().get("workers", {}))

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


class Progress:
    """A bar on a terminal (takes done, gaps filled, failures), plain lines otherwise."""

    def __init__(self, total: int, stream=sys.stderr):
        self.total, self.stream = total, stream
        self.tty = stream.isatty()
        self.done = self.filled = self.failed = 0
        self._last = 0.0

    def update(self, r: TakeResult) -> None:
        self.done += 1
        self.filled += r.filled if r.status == "filled" else 0
        self.failed += r.status == "failed"
        if self.tty:
            now = time.monotonic()
            if now - self._last > 0.1 or self.done == self.total:
                self._last = now
                width = 30
                full = int(width * self.done / max(self.total, 1))
                self.stream.write(f"\r[{'#' * full}{'.' * (width - full)}] {self.done}/{self.total} takes, "
                                  f"{self.filled} gaps filled, {self.failed} failed ")  # fmt: skip
                self.stream.flush()
        else:
            what = {"filled": f"filled {r.filled} of {r.gaps} gaps", "up to date": "up to date (skipped)"}.get(
                r.status, f"FAILED: {r.error}")  # fmt: skip
            print(f"[{self.done}/{self.total}] {r.take}: {what} ({r.seconds:.1f} s)", file=self.stream, flush=True)

    def finish(self) -> None:
        if self.tty:
            self.stream.write("\n")


def run_batch(jobs: list[Job], out_root: Path, settings: BatchSettings, cluster: Cluster,
              on_result: Callable[[TakeResult], None]) -> list[TakeResult]:  # fmt: skip
    """Every job on the cluster; results in the order they finish. KeyboardInterrupt propagates
    after everything unfinished was cancelled (the results so far went to ``on_result``)."""
    from dask.distributed import as_completed

    client = cluster.client
    futures = {
        client.submit(
            run_take,
            str(j.source),
            str(j.output),
            j.rel,
            str(out_root),
            settings,
            key=f"take-{i}-{j.rel}",
            retries=1,
            pure=False,
        ): j
        for i, j in enumerate(jobs)
    }
    results: list[TakeResult] = []
    try:
        for fut in as_completed(futures):
            j = futures[fut]
            try:
                r = fut.result()
            except Exception as e:  # a worker died twice on it (KilledWorker), or the cluster went away
                r = TakeResult(j.rel, str(j.source), str(j.output), "failed",
                               error=f"{j.source}: the worker filling it died ({type(e).__name__}: {e})")  # fmt: skip
                log.warning("batch: %s", r.error)
            results.append(r)
            on_result(r)
    except KeyboardInterrupt:
        client.cancel(list(futures))
        raise
    return results
