"""The settings model: every setting typed in one place, INI strings read back as their types,
and settings files of earlier releases migrated step by step (a case for every migration)."""

from __future__ import annotations

import pytest
from PySide6 import QtCore

from mocapfill_gui.engine.api import FillOptions
from mocapfill_gui.gui import settings as keys
from mocapfill_gui.gui.settings import MIGRATIONS, VERSION, VERSION_KEY, AppSettings, Setting

# what a file holds before a migration step (its version is the step's index) and after it;
# None: the key is gone
CASES = {
    keys._drop_clipped_weights: [
        # the old 0..10 sliders clipped smoothness 1000 to 10: dropped, the default applies
        ({"fill/w_smooth": 10.0, "fill/w_pose": 1.0, "fill/k": 8}, {"fill/w_smooth": None, "fill/w_pose": None}),
        # weights saved by the logarithmic sliders (weights_version 2) stay; the marker key goes
        (
            {"fill/w_smooth": 500.0, "fill/w_skeleton": 2.5, "fill/weights_version": "2"},
            {"fill/w_smooth": 500.0, "fill/w_skeleton": 2.5, "fill/weights_version": None},
        ),
        # an older marker value is no better than none
        ({"fill/w_motion": 10.0, "fill/weights_version": "1"}, {"fill/w_motion": None, "fill/weights_version": None}),
    ],
    keys._layout_per_screen: [
        # the one layout of every screen goes (the review layout applies); nothing else does
        (
            {"window/geometry": "g", "window/state": "s", "window/split": "t", "window/bottom": "b", "view/trail": "1"},
            {"window/geometry": None, "window/state": None, "window/split": None, "window/bottom": None},
        ),
    ],
}


def _file(tmp_path, values: dict, name: str = "s.ini") -> QtCore.QSettings:
    qs = QtCore.QSettings(str(tmp_path / name), QtCore.QSettings.Format.IniFormat)
    for k, v in values.items():
        qs.setValue(k, v)
    qs.sync()
    return qs


def _same(got, want) -> bool:
    """Equal as the INI file holds it (Qt may hand back the number it was given, or its text)."""
    return str(got) == str(want) or (isinstance(want, float) and float(got) == want)


def test_every_migration_has_its_cases():
    assert list(CASES) == list(MIGRATIONS) and all(CASES.values())
    assert VERSION == len(MIGRATIONS)


@pytest.mark.parametrize(
    "step, before, after", [(MIGRATIONS.index(m), b, a) for m, cases in CASES.items() for b, a in cases]
)
def test_a_migration_step_turns_one_version_into_the_next(tmp_path, step, before, after):
    values = dict(before, **({VERSION_KEY: step} if step else {}))  # version 0 files have no version key
    qs = _file(tmp_path, values)
    MIGRATIONS[step](qs)
    for k, v in after.items():
        assert _same(qs.value(k), v) if v is not None else not qs.contains(k), k
    untouched = set(before) - set(after)
    assert all(_same(qs.value(k), before[k]) for k in untouched)


def test_an_unversioned_file_of_the_old_sliders_opens_with_the_default_weights(tmp_path):
    s = AppSettings(_file(tmp_path, {"fill/w_smooth": 10.0, "fill/k": 8, "view/follow": "false"}))
    assert s.found_version == 0 and int(s.qs.value(VERSION_KEY)) == VERSION
    assert s.get(keys.WEIGHTS["w_smooth"]) == FillOptions().w_smooth  # the clipped value is gone
    assert s.get(keys.FILL_K) == 8 and s.get(keys.FOLLOW) is False  # everything else as it was
    again = AppSettings(QtCore.QSettings(s.qs.fileName(), QtCore.QSettings.Format.IniFormat))
    assert again.found_version == VERSION  # migrated once, on disk


def test_a_file_of_a_newer_release_is_read_as_it_is(tmp_path):
    s = AppSettings(_file(tmp_path, {VERSION_KEY: VERSION + 3, "fill/w_smooth": 10.0}))
    assert s.found_version == VERSION + 3 and int(s.qs.value(VERSION_KEY)) == VERSION + 3
    assert s.get(keys.WEIGHTS["w_smooth"]) == 10.0  # never migrated down


def test_values_come_back_as_their_types_from_the_ini_file(tmp_path):
    s = AppSettings(_file(tmp_path, {}))
    s.set(keys.FOLLOW, False)
    s.set(keys.FILL_K, 12)
    s.set(keys.QUALITY_GREEN, 2.5)
    s.set(keys.RECENT, ["/takes/one.c3d"])  # one item: INI gives it back as a plain string
    s.set(keys.TABLE_HIDDEN, [])
    s.set(keys.PRIOR_SETS, [{"paths": ["/db"], "labels": ["LFHD"], "label_map": []}])
    s.set(keys.layout_setting("1600x1000", "geometry"), QtCore.QByteArray(b"\x01\x02geometry"))
    s.sync()
    back = AppSettings(QtCore.QSettings(s.qs.fileName(), QtCore.QSettings.Format.IniFormat))
    assert back.get(keys.FOLLOW) is False and back.get(keys.FILL_K) == 12 and back.get(keys.QUALITY_GREEN) == 2.5
    assert back.get(keys.RECENT) == ["/takes/one.c3d"]
    assert back.get(keys.TABLE_HIDDEN) in ([], None)  # an empty list: nothing hidden, or "not set" in old Qt
    assert back.get(keys.PRIOR_SETS) == [{"paths": ["/db"], "labels": ["LFHD"], "label_map": []}]
    assert bytes(back.get(keys.layout_setting("1600x1000", "geometry"))) == b"\x01\x02geometry"
    assert back.get(keys.layout_setting("1024x700", "geometry")) is None  # each screen size its own


@pytest.mark.parametrize(
    "setting, raw, expected",
    [
        (keys.TRAIL, "1", True),
        (keys.TRAIL, "no", False),
        (keys.TRAIL, "maybe", keys.TRAIL.default),  # nonsense: the default, never a traceback
        (keys.FILL_K, "eight", keys.FILL_K.default),
        (keys.QUALITY_AMBER, "x", keys.QUALITY_AMBER.default),
        (keys.PRIOR_SETS, "{not json", []),
        (keys.PRIOR_SETS, '[{"paths": ["/db"]}, 3, "x"]', [{"paths": ["/db"]}]),
    ],
)
def test_a_value_that_does_not_parse_is_its_default(tmp_path, setting: Setting, raw, expected):
    s = AppSettings(_file(tmp_path, {setting.key: raw}))
    assert s.get(setting) == expected


def test_each_setting_has_its_own_key():
    found = [v for v in vars(keys).values() if isinstance(v, Setting)] + list(keys.WEIGHTS.values())
    assert len({s.key for s in found}) == len(found) > 20
    assert VERSION_KEY not in {s.key for s in found}
