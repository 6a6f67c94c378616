"""Markers identified by subject and label: SUBJECTS group, label prefixes, name lookup."""

from __future__ import annotations

import pytest

from conftest import VENDORS
from mocapfill_gui.core.gaps import find_gaps
from mocapfill_gui.core.subjects import MarkerChoiceError, resolve_markers, resolve_subject, subjects_of
from mocapfill_gui.core.take import load_take


def test_subjects_of_reads_prefixes_names_and_a_lone_subject():
    labels = ["Ben:LWRA", "Anna:LWRA", "*0", "Prop:tip", "LWRA"]
    assert subjects_of(labels, ["Ben", "Anna"], ["Ben:", "Anna:"], True) == ["Ben", "Anna", "", "Prop", ""]
    # one declared subject and no prefixes (01_01.c3d): every labelled marker is that subject's
    assert subjects_of(["LFHD", "*1"], ["JustinFriday"], [""], False) == ["JustinFriday", ""]
    # a prefix naming a subject under another name
    assert subjects_of(["B1:LFHD"], ["Ben"], ["B1:"], True) == ["Ben"]


def test_real_files_subjects(shared_take):
    vicon = shared_take("Vicon.c3d", VENDORS)
    assert vicon.subject_names == ["boite", "Daphnee"] and vicon.multi_subject
    assert vicon.display_labels[0] == "boite:gauche_ext"
    hdm = shared_take("HDM_mm_01-02_03_120.c3d")
    assert hdm.subject_names == ["meinard", ""] and not hdm.multi_subject  # *0 *1 *2 belong to nobody
    assert hdm.display_labels[3] == "LFHD"


def test_two_actor_take(two_actors):
    path, hidden, _ = two_actors
    take = load_take(path)
    assert take.subject_names == ["Ben", "Anna"] and take.n_markers == 82 and take.first_frame == 100
    assert take.display_labels.count("Ben:LWRA") == 1 and take.canonical.count("LWRA") == 2
    gaps = find_gaps(take.positions).gaps
    by_subject = {s: [g for g in gaps if take.subject_of[g.marker] == s] for s in ("Ben", "Anna")}
    assert len(by_subject["Ben"]) == 5 and len(by_subject["Anna"]) == 5
    assert all((g.start, g.stop) == hidden["Ben"] for g in by_subject["Ben"])


def test_resolve_markers(two_actors):
    take = load_take(two_actors[0])
    args = (take.labels, take.canonical, take.subject_of)
    ben, anna = take.display_labels.index("Ben:LWRA"), take.display_labels.index("Anna:LWRA")
    assert resolve_markers(*args, ["Ben:LWRA", "Anna:LWRA"]) == [ben, anna]
    assert resolve_markers(*args, ["LWRA"], subject="Anna") == [anna]
    with pytest.raises(MarkerChoiceError) as e:
        resolve_markers(*args, ["LWRA"])
    assert e.value.ambiguous and e.value.choices == ["Ben:LWRA", "Anna:LWRA"]
    with pytest.raises(MarkerChoiceError) as e:
        resolve_markers(*args, ["NOPE"])
    assert not e.value.ambiguous
    assert resolve_subject(take.subject_of, "anna") == "Anna"
    with pytest.raises(MarkerChoiceError, match="subjects: Ben, Anna"):
        resolve_subject(take.subject_of, "Carl")
