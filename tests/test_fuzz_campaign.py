"""A small run of the fault campaign (tests/fuzz/campaign.py) on every test run: seeded mutations,
truncations and damaged manifests each end in a clear error or a load, never a traceback."""

from __future__ import annotations

import pytest

from fuzz import campaign


@pytest.mark.slow
def test_seeded_file_mutations_and_truncations(tmp_path):
    result = campaign.run(cases=25, seed=7, cli=False, work=tmp_path)
    assert not result["bugs"], result["bugs"]
    assert sum(n for (_, o), n in result["table"].items() if o == "clear error") > 0


def test_seeded_manifest_damage(tmp_path):
    result = campaign.run_databases(cases=15, seed=7, work=tmp_path)
    assert not result["bugs"], result["bugs"]
