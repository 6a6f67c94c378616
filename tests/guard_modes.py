"""The conditions technicians' machines put the guarded loader under, simulated on Linux.

- ``native``: this machine as it is (Linux: the child also sets ``RLIMIT_AS``).
- ``no-resource``: Windows, where the ``resource`` module does not exist. Every child Python
  starts with a ``sitecustomize`` that makes ``import resource`` fail (after psutil, whose Linux
  backend needs it, took its own reference); the test process itself gets the same.
- ``macos``: ``setrlimit(RLIMIT_AS)`` raises "current limit exceeds maximum limit".
- ``ulimit``: a shared or cluster node with a hard ``ulimit -v 1200000``: loads run in a
  subprocess started under that limit (the whole process tree inherits it).
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

from mocapfill_gui.core.errors import TakeError

ULIMIT_KB = 1200000
SITE = {
    "no-resource": """
        import sys
        import psutil  # its Linux backend imports resource; ours must do without
        sys.modules["resource"] = None
    """,
    "macos": """
        import resource

        def setrlimit(which, limits):
            raise ValueError("current limit exceeds maximum limit")

        resource.setrlimit = setrlimit
    """,
}
BATCH = """
import pickle, sys
from mocapfill_gui.core.errors import TakeError
from mocapfill_gui.core.take import load_take
out = []
for p in sys.argv[2:]:
    try:
        out.append(("take", load_take(p, timeout=float(sys.argv[1]))))
    except TakeError as e:
        out.append(("error", e.path, e.problem))
sys.stdout.buffer.write(pickle.dumps(out))
"""


def under_ulimit(cmd: list[str]) -> list[str]:
    return ["bash", "-c", f'ulimit -v {ULIMIT_KB} && exec "$@"', "bash", *cmd]


class Guard:
    """Loads takes under one mode; ``wrap`` turns a command into one run under it."""

    def __init__(self, mode: str, tmp: Path, monkeypatch):
        self.mode = mode
        if mode in SITE:
            site = tmp / f"site-{mode}"
            site.mkdir(exist_ok=True)
            (site / "sitecustomize.py").write_text(textwrap.dedent(SITE[mode]))
            monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(site), os.environ.get("PYTHONPATH")])))
        if mode == "no-resource":
            monkeypatch.setitem(sys.modules, "resource", None)

    def wrap(self, cmd: list[str]) -> list[str]:
        return under_ulimit(cmd) if self.mode == "ulimit" else cmd

    def load_many(self, paths, timeout: float = 30.0) -> list:
        """Each path's Take, or its TakeError (returned, not raised)."""
        if self.mode != "ulimit":
            from mocapfill_gui.core.take import load_take

            out = []
            for p in paths:
                try:
                    out.append(load_take(p, timeout=timeout))
                except TakeError as e:
                    out.append(e)
            return out
        cmd = self.wrap([sys.executable, "-c", BATCH, str(timeout), *map(str, paths)])
        p = subprocess.run(cmd, capture_output=True, timeout=timeout * len(paths) + 60)
        assert p.returncode == 0, p.stderr.decode(errors="replace")[-3000:]
        return [r[1] if r[0] == "take" else TakeError(r[1], r[2]) for r in pickle.loads(p.stdout)]

    def load(self, path, timeout: float = 30.0):
        (result,) = self.load_many([path], timeout)
        if isinstance(result, TakeError):
            raise result
        return result
