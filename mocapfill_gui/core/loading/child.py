"""Child process of the guarded reader (see ``guard``): parse one file, hand the take back.

``python -m mocapfill_gui.core.loading.child SRC FOLDER BUDGET``, or the frozen application with
``protocol.CHILD_FLAG`` first. The result goes to ``FOLDER/take.pickle`` (renamed into place
when complete) or ``FOLDER/error.json``; files, not stderr, since a windowed application on
Windows may have no usable stderr.
"""

from __future__ import annotations

import json
import os
import pickle
import shutil
import sys
import threading
from pathlib import Path

from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.loading import protocol
from mocapfill_gui.core.take import parse_take


def limit_address_space(budget: int) -> str:
    """Cap this process's address space at what it maps now plus ``budget``, where the OS lets
    us; returns what happened, in words. Never raises: the parent's watch is the real bound."""
    try:
        import resource
    except ImportError:
        return "no address-space limit on this OS (the parent watches memory)"
    try:
        import psutil

        want = psutil.Process().memory_info().vms + int(budget)
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        if hard != resource.RLIM_INFINITY:
            want = min(want, hard)  # never above an inherited hard limit (ulimit -v)
        if soft != resource.RLIM_INFINITY and soft <= want:
            return f"address space already limited to {soft} bytes"
        resource.setrlimit(resource.RLIMIT_AS, (want, hard))
        return f"address space limited to {want} bytes"
    except (ValueError, OSError, AttributeError) as e:  # macOS: "current limit exceeds maximum limit"
        return f"address-space limit not set ({e}); the parent watches memory"


def die_with_parent(folder: Path) -> None:
    """When the parent goes away (its end of our stdin closes), remove our output and exit."""
    try:
        fd = sys.stdin.fileno() if sys.stdin is not None else -1
    except (OSError, ValueError):
        fd = -1
    if fd < 0:
        return

    def watch() -> None:
        try:  # the raw descriptor: a buffered reader's lock would abort the interpreter's exit
            while os.read(fd, 1):
                pass
        except OSError:
            pass
        shutil.rmtree(folder, ignore_errors=True)
        os._exit(4)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _report(folder: Path, kind: str, problem: str) -> None:
    tmp = folder / (protocol.ERROR + ".part")
    tmp.write_text(json.dumps({"kind": kind, "problem": problem}))
    os.replace(tmp, folder / protocol.ERROR)


def _publish(folder: Path, name: str, take) -> None:
    tmp = folder / (name + ".part")
    with open(tmp, "wb") as f:
        pickle.dump(take, f, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, folder / name)


def _report_as(folder: Path, name: str, kind: str, problem: str) -> None:
    tmp = folder / (name + ".part")
    tmp.write_text(json.dumps({"kind": kind, "problem": problem}))
    os.replace(tmp, folder / name)


def main_many(argv: list[str]) -> int:
    """``--many LIST FOLDER BUDGET``: the files named in LIST (JSON), one after the other; the
    parent learns which one is being read by the answers written so far (``batch``)."""
    listing, folder, budget = Path(argv[0]), Path(argv[1]), int(argv[2])
    die_with_parent(folder)
    print(limit_address_space(budget), file=sys.stderr, flush=True)
    for j, src in enumerate(json.loads(listing.read_text())):
        try:
            take = parse_take(Path(src))
            _publish(folder, protocol.result_name(j), take)
            del take
        except TakeError as e:
            _report_as(folder, protocol.error_name(j), "take", e.problem)
        except MemoryError:
            _report_as(folder, protocol.error_name(j), "memory", "")
            return protocol.MEMORY_EXIT  # the address space may be fragmented: a fresh child reads the rest
        except Exception as e:
            _report_as(folder, protocol.error_name(j), "crash", f"{type(e).__name__}: {e}")
    return 0


def main(argv: list[str]) -> int:
    if argv[:1] == [protocol.MANY]:
        return main_many(argv[1:])
    src, folder, budget = Path(argv[0]), Path(argv[1]), int(argv[2])
    die_with_parent(folder)
    print(limit_address_space(budget), file=sys.stderr, flush=True)
    try:
        take = parse_take(src)
        tmp = folder / (protocol.RESULT + ".part")
        with open(tmp, "wb") as f:
            pickle.dump(take, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, folder / protocol.RESULT)
    except TakeError as e:
        _report(folder, "take", e.problem)
        return 1
    except MemoryError:
        _report(folder, "memory", "")
        return protocol.MEMORY_EXIT
    except Exception as e:
        _report(folder, "crash", f"{type(e).__name__}: {e}")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
