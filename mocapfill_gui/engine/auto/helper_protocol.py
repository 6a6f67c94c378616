"""What auto's two processes agree on (``helper_process``): how the helper is started, and the
framing of the pickles they exchange over its stdin and stdout.

Apart from ``helper_process`` so that an entry point can tell a start as the helper by its flag
without importing any fill code (``mocapfill_gui/process_modes.py``), and so that a failure the
helper reports unpickles in the parent whichever way the helper was started.
"""

from __future__ import annotations

import pickle
import struct
import sys
from typing import IO, Any

ENV_SWITCH = "MOCAPFILL_AUTO_HELPER"  # "0" keeps auto in one process
FLAG = "--mocapfill-auto-helper"  # a frozen bundle's executable, given this first, is the helper
MODULE = "mocapfill_gui.engine.auto.helper_process"  # ``python -m`` this, where there is an interpreter
_HEADER = struct.Struct("<Q")


class Failed:
    """The helper's answer to a job that raised: the traceback, for the parent's log."""

    def __init__(self, why: str):
        self.why = why


def command() -> list[str]:
    if getattr(sys, "frozen", False):  # the bundle: its executable serves when given FLAG first
        return [sys.executable, FLAG]
    return [sys.executable, "-m", MODULE]


def send(stream: IO[bytes], obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_HEADER.pack(len(data)))
    stream.write(data)
    stream.flush()


def receive(stream: IO[bytes]) -> Any:
    head = stream.read(_HEADER.size)
    if len(head) < _HEADER.size:
        raise EOFError("the other process went away")
    (n,) = _HEADER.unpack(head)
    data = stream.read(n)
    if len(data) < n:
        raise EOFError("the other process went away")
    return pickle.loads(data)
