"""Every method's fills of the shared takes are identical to the bit to the recorded ones.

The guard of refactors: values, per-frame costs and neighbour traces by sha256, quality
estimates, donors, method names and refusal reasons, against ``tests/recorded_fills.json``.
A deliberate change of behaviour re-records it: ``.venv/bin/python -m tests.record_fills``
(see tests/record_fills.py). The classic methods run in the quick tier; auto and the prior
(which read and index the other actors' takes) are slow.
"""

from __future__ import annotations

import pytest

from tests import record_fills

SLOW = {"auto", "prior"}


@pytest.fixture(scope="module")
def recorded():
    why = record_fills.available()
    if why:
        pytest.skip(why)
    return record_fills.load_recorded()


def test_the_recording_covers_every_case_and_method(recorded):
    assert set(recorded) == {record_fills.key(n, m) for n in record_fills.CASES for m in record_fills.METHODS}


@pytest.mark.parametrize(
    "method", [pytest.param(m, marks=pytest.mark.slow) if m in SLOW else m for m in record_fills.METHODS]
)
@pytest.mark.parametrize("case", list(record_fills.CASES))
def test_fills_are_identical_to_the_recorded_ones(recorded, case, method):
    key = record_fills.key(case, method)
    got = {key: record_fills.fill(case, method)}
    assert record_fills.differences({key: recorded[key]}, got) == []
