"""Every method's fills of the shared takes are identical to the bit to the recorded ones.

The guard of refactors: values, per-frame costs and neighbour traces by sha256, quality
estimates, donors, method names and refusal reasons, against ``tests/recorded_fills.json``.
A deliberate change of behaviour re-records it: ``.venv/bin/python -m tests.record_fills``
(see tests/record_fills.py). The classic methods run in the quick tier; auto and the prior
(which read and index the other actors' takes) are slow.

The fills run in a child process of their own, as the recording did (``python -m
tests.record_fills``): what ran before in the test process must not reach them. It did: after a
fill in a Qt pool thread (any GUI test's), threadpoolctl can no longer hold OpenBLAS to one thread,
so the next prior fill ran its sums on two and changed in the last bits.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests import record_fills

SLOW = {"auto", "prior"}
CHILD = (
    "import json, sys\n"
    "from tests import record_fills\n"
    "for line in sys.stdin:\n"
    "    case, method = line.split()\n"
    "    print(json.dumps(record_fills.fill(case, method)), flush=True)\n"
)


@pytest.fixture(scope="module")
def recorded():
    why = record_fills.available()
    if why:
        pytest.skip(why)
    return record_fills.load_recorded()


@pytest.fixture(scope="module")
def fresh_fill():
    """``fresh_fill(case, method)``: the fingerprints computed in one child process for the module."""
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD], cwd=record_fills.REPO, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )

    def fill(case: str, method: str) -> list:
        assert child.stdin is not None and child.stdout is not None
        child.stdin.write(f"{case} {method}\n")
        child.stdin.flush()
        line = child.stdout.readline()
        assert line, f"the child filling {case} with {method} ended (exit {child.wait()})"
        return json.loads(line)

    yield fill
    assert child.stdin is not None
    child.stdin.close()
    child.wait(timeout=60)


def test_the_recording_covers_every_case_and_method(recorded):
    assert set(recorded) == {record_fills.key(n, m) for n in record_fills.CASES for m in record_fills.METHODS}


@pytest.mark.parametrize(
    "method", [pytest.param(m, marks=pytest.mark.slow) if m in SLOW else m for m in record_fills.METHODS]
)
@pytest.mark.parametrize("case", list(record_fills.CASES))
def test_fills_are_identical_to_the_recorded_ones(recorded, fresh_fill, case, method):
    key = record_fills.key(case, method)
    got = {key: fresh_fill(case, method)}
    assert record_fills.differences({key: recorded[key]}, got) == []
