"""A second process for auto's classic jobs, so a long take's fill uses both cores.

Why a process: the classic methods are many small numpy calls, bound by the interpreter's
lock; two threads ran a rigid fill of a 60 s take no faster than one (7.1 vs 7.3 s). The
helper gets the take and the options once, then one ``classic_jobs.CheapJob`` at a time, and
sends back exactly what this process would have computed (same code, same inputs).

It is a plain subprocess (``python -m mocapfill_gui.engine.auto.helper_process``, or the
bundle's own executable with ``helper_protocol.FLAG`` first) speaking pickles over its stdin
and stdout (``helper_protocol``): unlike multiprocessing's spawn it never re-runs the caller's
main script, and it is the same on Linux, Windows and macOS. Nothing depends on it: if it
cannot start, dies, or fails a job, that job and the rest run here. Cancel kills it at once;
it ends by itself when this process goes away (its stdin closes). It never runs where this process is itself a worker of
something else (a Dask worker, a benchmark's pool): there the cores are taken.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import pickle
import queue
import subprocess
import sys
import threading
import traceback
from collections.abc import Callable
from dataclasses import replace
from typing import IO

from mocapfill_gui.engine import registry
from mocapfill_gui.engine.api import FillContext, FillOptions
from mocapfill_gui.engine.auto.classic_jobs import CheapJob, CheapResult, CheapRunner
from mocapfill_gui.engine.auto.helper_protocol import ENV_SWITCH, Failed, command, receive, send
from mocapfill_gui.engine.threads import single_blas_thread

log = logging.getLogger(__name__)
# below this the helper's start (0.7-1.1 s until it is ready) is not worth it; measured on
# Vicon.c3d (34 gaps in two actors): 2.35-2.65 s with it, 2.80-2.96 s without
MIN_GAPS = 20


def wanted(n_gaps: int) -> bool:
    """Whether a fill of ``n_gaps`` gaps should get a helper here."""
    if os.environ.get(ENV_SWITCH, "1") == "0" or n_gaps < MIN_GAPS or (os.cpu_count() or 1) < 2:
        return False
    if multiprocessing.parent_process() is not None:  # a pool or Dask worker: its cores are spoken for
        return False
    if "distributed" in sys.modules:
        try:
            from distributed import get_worker

            get_worker()
            return False
        except (ImportError, ValueError):
            pass
    return True


def serve(inp: IO[bytes], out: IO[bytes]) -> None:
    """The helper's side: the take and options, then jobs until None or the parent goes away."""
    try:
        ctx, options, methods = receive(inp)
        runner = CheapRunner(ctx, options, {m: registry.METHODS[m].run for m in methods})
        registry.load_all()  # before the BLAS limit, which holds only for libraries loaded by then
        with single_blas_thread():
            send(out, "ready")
            while (job := receive(inp)) is not None:
                try:
                    send(out, runner.run(job, lambda f, m: None, lambda: False))
                except Exception:
                    send(out, Failed(traceback.format_exc()))
    except (EOFError, OSError, KeyboardInterrupt):
        pass


def main() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl+C is the parent's to handle; it ends us
    out = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    sys.stdout = sys.stderr  # whatever a library prints must not corrupt the replies
    serve(sys.stdin.buffer, out)


class Helper:
    """The helper process and a thread here that feeds it jobs taken from ``take()``.

    Finished results (and jobs it gave back undone) wait in ``done``; ``stop()`` ends it."""

    def __init__(self, ctx: FillContext, options: FillOptions, methods: tuple[str, ...],
                 take: Callable[[], CheapJob | None], got: Callable[[CheapResult], None]):  # fmt: skip
        self.done: queue.Queue[tuple[CheapJob, CheapResult | None]] = queue.Queue()
        self._take, self._got = take, got  # got(result) runs in the feed thread, before ``done`` hears of it
        self.current: CheapJob | None = None  # what the helper is working on, for progress
        self.jobs_done = 0
        self._stopping = threading.Event()
        flags = getattr(subprocess, "CREATE_NO_WINDOW", 0)  # no console window beside the GUI on Windows
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
        self._proc = subprocess.Popen(command(), stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env,
                                      creationflags=flags)  # fmt: skip
        # the prior is not the helper's business: it would be pickled with the options
        self._start = (ctx, replace(options, prior=None), methods)
        self._thread = threading.Thread(target=self._feed, name="auto helper feed", daemon=True)
        self._thread.start()

    def _feed(self) -> None:
        job = None
        inp, out = self._proc.stdin, self._proc.stdout
        assert inp is not None and out is not None
        try:
            send(inp, self._start)
            if receive(out) != "ready":
                raise EOFError("the helper did not start")
            while not self._stopping.is_set() and (job := self._take()) is not None:
                self.current = job
                send(inp, job)
                got = receive(out)
                if isinstance(got, Failed):
                    log.warning("auto helper: a job failed; it runs here instead:\n%s", got.why)
                    break
                self._got(got)
                self.done.put((job, got))
                self.jobs_done += 1
                job = self.current = None
        except (EOFError, OSError, ValueError, pickle.UnpicklingError) as e:
            if not self._stopping.is_set():
                log.warning("auto helper stopped: %s; its work runs here", e)
        finally:
            if job is not None:
                self.done.put((job, None))  # handed back undone
            self.current = None
            self._end()

    def _end(self) -> None:
        try:
            assert self._proc.stdin is not None
            send(self._proc.stdin, None)
            self._proc.stdin.close()
        except (OSError, ValueError):
            pass
        try:
            self._proc.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()

    def stop(self) -> None:
        """Stop now (Cancel, or the run ended): the process is killed, not waited for."""
        self._stopping.set()
        if self._proc.poll() is None:
            self._proc.kill()  # the feed thread's read then ends with EOFError
        self._thread.join(timeout=5.0)
        for f in (self._proc.stdin, self._proc.stdout):
            try:
                if f is not None:
                    f.close()
            except OSError:
                pass

    @property
    def busy(self) -> bool:
        """True while the helper may still hand in a result."""
        return self._thread.is_alive()


if __name__ == "__main__":
    main()
