"""The engine's front door: what the GUI and the CLI use of it, and nothing they must not.

Qt-free fill methods (classic fills, the prior database, neighbour search, solver, auto's
choice) behind one request type (``FillContext`` + ``FillOptions``), one entry point
(``fill_gaps``) and one table of methods (``METHODS``). The front ends import the engine only
from here and from ``engine.prior`` (an import-linter contract in pyproject.toml). The face
imports a member when it is first used (``mocapfill_gui.lazy_exports``), so ``mocapfill
--help`` pays for none of it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mocapfill_gui.lazy_exports import exports

if TYPE_CHECKING:
    from mocapfill_gui.engine.api import (
        UNIT_SCALE,
        Cancel,
        Cancelled,
        Evidence,
        FillContext,
        FillError,
        FillOptions,
        FillOutcome,
        GapFill,
        LocalTest,
        NeighbourTrace,
        Partial,
        Progress,
        Unfillable,
    )
    from mocapfill_gui.engine.check.findings import FINDING_KINDS, Finding, FindingKind, edits_of, fix_order, hand_cut
    from mocapfill_gui.engine.check.stage import check_take
    from mocapfill_gui.engine.classic.fills import donor_candidates
    from mocapfill_gui.engine.dispatch import fill_gaps
    from mocapfill_gui.engine.evaluation import BODY_PARTS, Cut, cut_markers, cut_scattered, evaluate, labelled_only
    from mocapfill_gui.engine.fill_meta import (
        AutoChoice,
        BlendMember,
        DonorChoice,
        FillParams,
        MethodRef,
        MethodScore,
        Search,
        Skip,
        SkipReason,
    )
    from mocapfill_gui.engine.label_map import (
        check_pairs,
        format_label_map,
        read_label_map,
        relabel,
        suggest_label_map,
    )
    from mocapfill_gui.engine.registry import METHODS, Family, MethodInfo, all_loaded, load_all, method
    from mocapfill_gui.engine.subjects import split_by_subject

_API = "mocapfill_gui.engine.api"
_FINDINGS = "mocapfill_gui.engine.check.findings"
_EVALUATION = "mocapfill_gui.engine.evaluation"
_LABEL_MAP = "mocapfill_gui.engine.label_map"
_REGISTRY = "mocapfill_gui.engine.registry"
_META = "mocapfill_gui.engine.fill_meta"
EXPORTS = {
    # a request and its outcomes
    "FillContext": _API,
    "FillOptions": _API,
    "FillOutcome": _API,
    "GapFill": _API,
    "Unfillable": _API,
    "Evidence": _API,
    "LocalTest": _API,
    "NeighbourTrace": _API,
    "FillError": _API,
    "Cancelled": _API,
    "Cancel": _API,
    "Progress": _API,
    "Partial": _API,
    "UNIT_SCALE": _API,
    # what a fill says about itself (engine/fill_meta.py)
    "MethodRef": _META,
    "BlendMember": _META,
    "FillParams": _META,
    "DonorChoice": _META,
    "Search": _META,
    "AutoChoice": _META,
    "MethodScore": _META,
    "Skip": _META,
    "SkipReason": _META,
    # running one, and the methods it may name
    "fill_gaps": "mocapfill_gui.engine.dispatch",
    "METHODS": _REGISTRY,
    "MethodInfo": _REGISTRY,
    "Family": _REGISTRY,
    "method": _REGISTRY,
    "load_all": _REGISTRY,
    "all_loaded": _REGISTRY,
    "donor_candidates": "mocapfill_gui.engine.classic.fills",
    "split_by_subject": "mocapfill_gui.engine.subjects",
    # faults beyond gaps: label swaps, spikes, unlabelled fragments, and their fixes
    "check_take": "mocapfill_gui.engine.check.stage",
    "Finding": _FINDINGS,
    "FindingKind": _FINDINGS,
    "FINDING_KINDS": _FINDINGS,
    "edits_of": _FINDINGS,
    "fix_order": _FINDINGS,
    "hand_cut": _FINDINGS,
    # take labels that differ from a database's
    "read_label_map": _LABEL_MAP,
    "format_label_map": _LABEL_MAP,
    "check_pairs": _LABEL_MAP,
    "suggest_label_map": _LABEL_MAP,
    "relabel": _LABEL_MAP,
    # measuring methods on gaps cut into real data
    "evaluate": _EVALUATION,
    "Cut": _EVALUATION,
    "cut_markers": _EVALUATION,
    "cut_scattered": _EVALUATION,
    "labelled_only": _EVALUATION,
    "BODY_PARTS": _EVALUATION,
}
__all__ = sorted(EXPORTS)
__getattr__, __dir__ = exports(__name__, EXPORTS)
