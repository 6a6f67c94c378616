"""Which prior database serves which marker set, remembered across sessions.

A lab has takes of several marker sets (a CMU full body, a Plug-in Gait, an upper-body set);
the prior chosen for one must not be forced on the others, nor greet them with an error on
every open. Each prior that served a take is remembered with its database labels; a take
gets the remembered prior that shares the most of its markers.
"""

from __future__ import annotations

from pathlib import Path

from mocapfill_gui.core.markersets import describe_marker_set
from mocapfill_gui.engine.prior import MIN_SHARED_FRACTION
from mocapfill_gui.gui.settings import PRIOR_SETS, AppSettings

MAX_ENTRIES = 12


class PriorMemory:
    def __init__(self, settings: AppSettings):
        self.settings = settings

    def entries(self) -> list[dict]:
        return [e for e in self.settings.get(PRIOR_SETS) if isinstance(e.get("paths"), list)]

    def _save(self, items: list[dict]) -> None:
        self.settings.set(PRIOR_SETS, items[:MAX_ENTRIES])

    def record(self, paths: list[str], labels: list[str], label_map: tuple = ()) -> None:
        """``paths`` served a take; remember them with the database's labels (most recent first)."""
        items = [e for e in self.entries() if e["paths"] != list(paths)]
        items.insert(0, {"paths": list(paths), "labels": list(labels), "label_map": [list(p) for p in label_map]})
        self._save(items)

    def entry(self, paths: list[str]) -> dict | None:
        return next((e for e in self.entries() if e["paths"] == list(paths)), None)

    @staticmethod
    def shared(entry: dict, take_labels: list[str]) -> int:
        mapping = dict(tuple(p) for p in entry.get("label_map") or [])
        return len({mapping.get(lab, lab) for lab in take_labels} & set(entry.get("labels") or []))

    @classmethod
    def fits(cls, entry: dict, take_labels: list[str]) -> bool:
        labels = entry.get("labels") or []
        return bool(labels) and cls.shared(entry, take_labels) >= MIN_SHARED_FRACTION * len(labels)

    def best_for(self, take_labels: list[str]) -> dict | None:
        """The remembered prior (still on disk) that shares the most of these labels, if any fits."""
        fitting = [e for e in self.entries() if self.fits(e, take_labels) and all(Path(p).exists() for p in e["paths"])]
        return max(fitting, key=lambda e: self.shared(e, take_labels) / len(e["labels"]), default=None)

    @classmethod
    def mismatch_text(cls, entry: dict, take_labels: list[str]) -> str:
        labels = entry.get("labels") or []
        return (
            f"this database uses {describe_marker_set(labels)}; this take shares {cls.shared(entry, take_labels)} "
            f"of its {len(labels)} markers"
        )
