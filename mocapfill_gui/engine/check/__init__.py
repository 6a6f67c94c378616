"""Qt-free check of a take beyond its gaps: label swaps, spikes and unlabelled fragments.

``check_take(ctx)`` returns findings (``findings.Finding``), each with the fix it proposes as an
edit of recorded samples (``core.edits``), a confidence and its basis in words. Members are
imported when first used (``mocapfill_gui.lazy_exports``), so a module that only names a
finding does not load the detectors.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mocapfill_gui.lazy_exports import exports

if TYPE_CHECKING:
    from mocapfill_gui.engine.check.findings import KINDS, Finding, Kind, edits_of, fix_order, hand_cut
    from mocapfill_gui.engine.check.stage import check_take

_FINDINGS = "mocapfill_gui.engine.check.findings"
EXPORTS = {
    "KINDS": _FINDINGS,
    "Finding": _FINDINGS,
    "Kind": _FINDINGS,
    "edits_of": _FINDINGS,
    "fix_order": _FINDINGS,
    "hand_cut": _FINDINGS,
    "check_take": "mocapfill_gui.engine.check.stage",
}
__all__ = sorted(EXPORTS)
__getattr__, __dir__ = exports(__name__, EXPORTS)
