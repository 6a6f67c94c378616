"""The fill report and the batch report are the same, key for key and value for value, as recorded.

The guard of refactors of the outcomes (``tests/record_reports.py`` made the recording from the
code before them): the method names ("auto:prior"), qualities, reasons and settings a script
reads from ``mocapfill fill --report`` and ``mocapfill batch`` do not change.
"""

from __future__ import annotations

import pytest

from tests import record_reports

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def recorded():
    why = record_reports.available()
    if why:
        pytest.skip(why)
    return record_reports.load_recorded()


def test_the_fill_report_is_unchanged(recorded, tmp_path):
    got = record_reports.fill_report(tmp_path)
    assert record_reports.differences(recorded["fill"], got) == []
    assert {g["method"] for g in got["gaps"]} >= {"auto:prior", "auto:rigid", "auto:average"}


def test_the_batch_report_is_unchanged(recorded, tmp_path):
    got = record_reports.batch_report(tmp_path)
    assert record_reports.differences(recorded["batch"], got) == []
    assert any(not g["written"] and g["reason"] for g in got["gaps"])
