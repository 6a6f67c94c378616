"""Method ``auto``: per gap group, the method that best recovers visible data hidden nearby.

``choice`` runs it (its docstring tells the stages); ``classic_jobs`` are the classic methods'
share as self-contained jobs, which ``schedule`` hands to this process or to the second one
(``helper_process``); ``scores`` and ``average`` score and blend the candidates, ``evidence``
keeps the chosen method's local tests. The face imports a member when it is first used
(``mocapfill_gui.lazy_exports``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mocapfill_gui.lazy_exports import exports

if TYPE_CHECKING:
    from mocapfill_gui.engine.auto.choice import Candidate, run_auto

EXPORTS = {"Candidate": "mocapfill_gui.engine.auto.choice", "run_auto": "mocapfill_gui.engine.auto.choice"}
__all__ = ["Candidate", "run_auto"]
__getattr__, __dir__ = exports(__name__, EXPORTS)
