"""Qt-free check of a take beyond its gaps: label swaps, spikes and unlabelled fragments.

``check_take(ctx)`` returns findings (``findings.Finding``), each with the fix it proposes as an
edit of recorded samples (``core.edits``), a confidence and its basis in words.
"""

from mocapfill_gui.engine.check.findings import KINDS, Finding, Kind, edits_of, fix_order, hand_cut
from mocapfill_gui.engine.check.stage import check_take

__all__ = ["KINDS", "Finding", "Kind", "check_take", "edits_of", "fix_order", "hand_cut"]
