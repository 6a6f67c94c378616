"""Names for marker sets, so a mismatch reads "the CMU 41-marker set", not a list of labels."""

from __future__ import annotations

from collections.abc import Iterable

from mocapfill_gui.core.skeleton import CMU_MARKERS

_PIG_SIDE = ["FHD", "BHD", "SHO", "UPA", "ELB", "FRM", "WRA", "WRB", "FIN", "ASI", "PSI", "THI", "KNE", "TIB", "ANK"]
_PIG_SIDE += ["HEE", "TOE"]
PLUG_IN_GAIT = sorted([s + m for s in "LR" for m in _PIG_SIDE] + ["C7", "T10", "CLAV", "STRN", "RBAK"])

KNOWN_SETS: list[tuple[str, frozenset[str]]] = [
    (f"the CMU {len(CMU_MARKERS)}-marker set", frozenset(CMU_MARKERS)),
    (f"the Plug-in Gait full-body set ({len(PLUG_IN_GAIT)} markers)", frozenset(PLUG_IN_GAIT)),
]


def describe_marker_set(labels: Iterable[str]) -> str:
    """A known set's name when at least 90 % of it is there, else "a 23-marker set (LFHD, RFHD, …)"."""
    have = set(labels)
    for name, members in KNOWN_SETS:
        if len(have & members) >= 0.9 * len(members) and len(have - members) <= 0.1 * len(members):
            return name
    shown = ", ".join(sorted(have)[:4]) + (", …" if len(have) > 4 else "")
    article = "an" if str(len(have)).startswith("8") or len(have) in (11, 18) else "a"
    return f"{article} {len(have)}-marker set ({shown})"
