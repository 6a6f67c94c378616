"""The application's executable in another role: the guarded reader's child, or auto's helper.

A frozen bundle has no interpreter to run ``python -m`` with, so both child processes are the
application itself started with a flag first (``core/loading/protocol.py``,
``engine/auto/helper_protocol.py``). Every entry point hands such a start over before anything
else: no argument parsing, no Qt, no fill method imported until the role is known.
"""

from __future__ import annotations

from mocapfill_gui.core.loading.protocol import CHILD_FLAG
from mocapfill_gui.engine.auto.helper_protocol import FLAG as HELPER_FLAG


def run_if_asked(argv: list[str]) -> int | None:
    """The exit code of the role ``argv`` asks for, or None for an ordinary start."""
    if argv[:1] == [CHILD_FLAG]:
        from mocapfill_gui.core.loading.child import main

        return main(argv[1:])
    if argv[:1] == [HELPER_FLAG]:
        from mocapfill_gui.engine.auto.helper_process import main as serve

        serve()
        return 0
    return None
