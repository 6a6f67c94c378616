"""Which actor (subject) each marker belongs to, and finding markers by name.

A take of two actors labels its markers ``Ben:LWRA`` and ``Anna:LWRA``; Vicon writes the
subjects in the ``SUBJECTS`` group (``NAMES`` and ``LABEL_PREFIXES``). A marker is identified
by subject and label together; a bare label is enough only where it names one marker.
"""

from __future__ import annotations

from collections.abc import Sequence

from mocapfill_gui.core.errors import MocapfillError


class MarkerChoiceError(MocapfillError):
    """A marker or subject name that matches none or several; ``choices`` lists what would match.

    ``ambiguous`` tells a name that matches several (a usage error: the user must say which)
    from one that matches nothing.
    """

    def __init__(self, problem: str, choices: Sequence[str] = (), ambiguous: bool = False):
        super().__init__(None, problem)
        self.choices = list(choices)
        self.ambiguous = ambiguous


def _strings(value) -> list[str]:
    if value is None:
        return []
    if isinstance(value, str):
        return [value.strip()]
    try:
        return [str(v).strip() for v in value]
    except TypeError:
        return []


def subjects_of(labels: Sequence[str], names=None, prefixes=None, uses_prefixes=None) -> list[str]:
    """The subject of every marker ("" for none), from ``SUBJECTS:NAMES``/``LABEL_PREFIXES`` and
    label prefixes.

    A label that starts with a declared prefix belongs to that subject; any other ``name:``
    prefix names a subject of its own; a take that declares exactly one subject and no
    prefixes (``USES_PREFIXES`` 0, as in 01_01.c3d) gives it every labelled marker.
    Unlabelled points (``*0``) belong to nobody.
    """
    names_, prefixes_ = _strings(names), _strings(prefixes)
    declared = [(p, n or p.rstrip(":")) for p, n in zip(prefixes_, names_ + [""] * len(prefixes_)) if p]
    declared.sort(key=lambda pn: -len(pn[0]))  # the longest prefix wins ("Ben:" before "B:")
    only = names_[0] if len([n for n in names_ if n]) == 1 and not declared and not uses_prefixes else ""
    out = []
    for label in labels:
        hit = next((n for p, n in declared if label.startswith(p)), None)
        if hit is not None:
            out.append(hit)
        elif ":" in label:
            out.append(label.rsplit(":", 1)[0].strip())
        elif only and label and not label.startswith("*"):
            out.append(only)
        else:
            out.append("")
    return out


def qualified(subject: str, label: str) -> str:
    """How a marker is named where several actors share a take: ``Ben:LWRA``."""
    return f"{subject}:{label}" if subject else label


def display_names(canonical: Sequence[str], subjects: Sequence[str]) -> list[str]:
    """Qualified names when the take holds more than one subject, else the plain labels."""
    if len({s for s in subjects if s}) > 1:
        return [qualified(s, c) for s, c in zip(subjects, canonical)]
    return list(canonical)


def subject_names(subjects: Sequence[str]) -> list[str]:
    """The subjects in the order their first marker appears ("" last, if any marker has none)."""
    seen = list(dict.fromkeys(s for s in subjects if s))
    return seen + ([""] if "" in subjects and seen else [])


def resolve_subject(subjects: Sequence[str], name: str) -> str:
    known = subject_names(subjects)
    if name in known:
        return name
    folded = [s for s in known if s.lower() == name.lower()]
    if len(folded) == 1:
        return folded[0]
    listed = ", ".join(s for s in known if s) or "none"
    raise MarkerChoiceError(f"no subject named {name!r} in this take (subjects: {listed})", known, ambiguous=True)


def resolve_markers(
    labels: Sequence[str],
    canonical: Sequence[str],
    subjects: Sequence[str],
    names: Sequence[str],
    subject: str | None = None,
) -> list[int]:
    """Marker indices for ``names`` (``Ben:LWRA``, the file's own label, or a bare ``LWRA``).

    A bare label that names markers of several subjects is refused with the choices listed,
    unless ``subject`` picks one. Raises ``MarkerChoiceError``.
    """
    out: list[int] = []
    for name in names:
        hits = [i for i, lab in enumerate(labels) if lab == name]
        if not hits:
            hits = [i for i, (s, c) in enumerate(zip(subjects, canonical)) if s and qualified(s, c) == name]
        if not hits:
            hits = [i for i, c in enumerate(canonical) if c == name]
        if subject is not None:
            hits = [i for i in hits if subjects[i] == subject]
        if not hits:
            where = f" of subject {subject}" if subject else ""
            raise MarkerChoiceError(f"no marker named {name!r}{where} in this take")
        if len(hits) > 1:
            choices = [qualified(subjects[i], canonical[i]) if subjects[i] else labels[i] for i in hits]
            if len(set(choices)) < len(choices):  # the same name twice: only the point number tells them apart
                choices = [f"{c} (point {i + 1})" for c, i in zip(choices, hits)]
            raise MarkerChoiceError(
                f"{name!r} names {len(hits)} markers in this take: {', '.join(choices)}; "
                "name one of them (or choose the actor with --subject)",
                choices,
                ambiguous=True,
            )
        out.append(hits[0])
    return out
