"""A label map lets a prior database serve a take whose marker labels differ only in names.

The map pairs a take label with the database label of the same marker (``L_WRA`` ->
``LWRA``). It is applied where the prior is matched by label, and nowhere else: the take,
its gaps and the written file keep their own names.

File format (``--label-map FILE``, the GUI's Label map dialog saves the same): one pair per
line, ``take_label database_label`` separated by ``=``, ``,``, a tab or spaces; ``#``
starts a comment. A ``.json`` file holds one object ``{"take_label": "database_label"}``.
A map is a few kB even for hundreds of markers: a file over ``MAX_BYTES`` (or a pipe, a device)
is refused unread, and JSON nested deeper than the one object is refused before it is parsed.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path

from mocapfill_gui.core.errors import MocapfillError
from mocapfill_gui.core.regular_files import NotRegularFile, read_regular
from mocapfill_gui.engine.api import FillContext, FillOptions, FillOutcome, MethodRunner

Pairs = tuple[tuple[str, str], ...]
MAX_BYTES = 1 << 20  # 1 MB: some 40,000 pairs
MAX_PAIRS = 10_000
MAX_DEPTH = 2  # one object, whose values are strings: nothing in it nests


def check_pairs(pairs: Iterable[tuple[str, str]], where: str = "label map") -> Pairs:
    """The pairs, refused when a label is mapped twice or two labels map to one."""
    out: list[tuple[str, str]] = []
    sources: set[str] = set()
    targets: dict[str, str] = {}
    for a, b in pairs:
        a, b = str(a).strip(), str(b).strip()
        if not a or not b:
            raise MocapfillError(where, "a label map entry has an empty label")
        if a in sources:
            raise MocapfillError(where, f"maps {a!r} twice")
        if b in targets:
            raise MocapfillError(where, f"maps both {targets[b]!r} and {a!r} to {b!r}")
        sources.add(a)
        targets[b] = a
        out.append((a, b))
    return tuple(out)


def parse_label_map(text: str, where: str = "label map") -> Pairs:
    stripped = text.strip()
    if stripped[:1] in ("{", "["):  # JSON (an array is refused as one, not read as lines)
        if _depth(stripped) > MAX_DEPTH:
            raise MocapfillError(where, "is nested too deeply for a label map (one JSON object of label pairs)")
        try:
            doc = json.loads(stripped)
        except (ValueError, RecursionError) as e:
            raise MocapfillError(where, f"is not valid JSON: {e}") from None
        if not isinstance(doc, dict) or not all(isinstance(v, str) for v in doc.values()):
            raise MocapfillError(where, 'must be one JSON object of "take label": "database label"')
        return check_pairs(_few(list(doc.items()), where), where)
    pairs = []
    for n, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        parts = [p for p in re.split(r"\s*[=,\t]\s*|\s+", line) if p]
        if len(parts) != 2:
            raise MocapfillError(where, f"line {n}: expected 'take_label database_label', got {_shown(line)}")
        pairs.append((parts[0], parts[1]))
    if not pairs:
        raise MocapfillError(where, "holds no label pairs")
    return check_pairs(_few(pairs, where), where)


def _shown(line: str, most: int = 60) -> str:
    """A line quoted for a message, cut: a map that is one long line must not fill the terminal."""
    return repr(line) if len(line) <= most else f"{line[:most]!r}... ({len(line)} characters)"


def _few(pairs: list[tuple[str, str]], where: str) -> list[tuple[str, str]]:
    if len(pairs) > MAX_PAIRS:
        raise MocapfillError(where, f"holds {len(pairs)} label pairs; a label map has at most {MAX_PAIRS}")
    return pairs


def _depth(text: str) -> int:
    """How deep JSON brackets nest in ``text`` (outside strings), counted without parsing, so a
    file nested 200,000 deep is refused before the parser recurses into it."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > MAX_DEPTH:
                    return deepest
        elif ch in "]}":
            depth -= 1
    return deepest


def read_label_map(path: str | Path) -> Pairs:
    p = Path(path).expanduser()
    try:
        text = read_regular(p, MAX_BYTES).decode("utf-8")
    except NotRegularFile as e:
        raise MocapfillError(p, f"the label map {e}; a label map is a small text or JSON file") from None
    except OSError as e:
        raise MocapfillError(p, f"cannot read the label map: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise MocapfillError(p, "the label map is not a text file") from None
    return parse_label_map(text, str(p))


def format_label_map(pairs: Sequence[tuple[str, str]]) -> str:
    lines = ["# mocapfill label map: take label = database label"]
    lines += [f"{a} = {b}" for a, b in pairs]
    return "\n".join(lines) + "\n"


def relabel(ctx: FillContext, pairs: Pairs) -> FillContext:
    """The context with its labels renamed through the map (labels not in it stay)."""
    if not pairs:
        return ctx
    mapping = dict(pairs)
    labels = [mapping.get(lab, lab) for lab in ctx.labels]
    return replace(ctx, labels=labels)


def with_label_map(runner: MethodRunner) -> MethodRunner:
    """``runner`` matching the database through ``options.label_map``."""

    def run(ctx: FillContext, gaps, options: FillOptions, progress, cancel, partial=None) -> list[FillOutcome]:
        return runner(relabel(ctx, options.label_map), gaps, options, progress, cancel, partial)

    return run


def _key(label: str) -> str:
    return re.sub(r"[^a-z0-9]", "", label.lower())


def suggest_label_map(take_labels: Sequence[str], db_labels: Sequence[str]) -> dict[str, str]:
    """Database label for every take label that names it but for case and separators (``l_wra`` -> ``LWRA``)."""
    by_key: dict[str, list[str]] = {}
    for lab in db_labels:
        by_key.setdefault(_key(lab), []).append(lab)
    out = {}
    taken = set(take_labels)
    for lab in take_labels:
        hits = by_key.get(_key(lab), [])
        if len(hits) == 1 and hits[0] != lab and hits[0] not in taken:
            out[lab] = hits[0]
    return out


def map_from(mapping: Mapping[str, str] | Pairs | None) -> Pairs:
    if not mapping:
        return ()
    items = mapping.items() if isinstance(mapping, Mapping) else mapping
    return check_pairs(items)
