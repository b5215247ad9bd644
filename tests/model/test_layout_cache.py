"""Belt layouts kept on disk (io/disk_cache.py): bit-identical to the computed ones, and a
change of what the wrapping reads is a new key (a layout is never reused for another belt), a
change of anything else is not."""
from __future__ import annotations

import dataclasses

import numpy as np

from bunker_exudyn.io.disk_cache import CACHE_VARIABLE
from bunker_exudyn.model import track_geometry as tg


def test_a_kept_layout_is_the_computed_one(params, tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_VARIABLE, str(tmp_path))
    tg.layout_track.cache_clear()
    try:
        computed = tg.layout_track(params, 20)  # an empty cache: computed by wrap_track, and kept
        tg.layout_track.cache_clear()
        kept = tg.layout_track(params, 20)  # from disk
        np.testing.assert_array_equal(kept.belt_vertices, computed.belt_vertices)
        for name, centre in computed.wheel_centres.items():
            np.testing.assert_array_equal(kept.wheel_centres[name], centre)
        for field in ("sprocket_arm_angle_rad", "chord_m", "pretension_N", "path_length_m", "idler_rocker_angle_rad",
                      "contact_deflection_m"):
            assert getattr(kept, field) == getattr(computed, field), field
        assert kept is not computed
        assert len(list((tmp_path / "layouts").glob("*.json"))) == 1
    finally:
        tg.layout_track.cache_clear()


def test_another_belt_is_another_key(params, monkeypatch):
    """The key holds every value the wrapping reads: a belt changed in Python (which keeps the file
    hash) gets its own entry (checked on the keys, without computing the two layouts)."""
    keys = []
    monkeypatch.setattr(tg, "cached", lambda kind, key, *rest: keys.append(key))
    thicker = dataclasses.replace(params, belt=dataclasses.replace(params.belt, thickness_m=params.belt.thickness_m * 1.1))
    assert thicker.sha256 == params.sha256  # a change in Python keeps the file hash: the key must not use it
    tg.layout_track.cache_clear()
    try:
        for p, n, pretension in ((params, 20, None), (thicker, 20, None), (params, 21, None), (params, 20, 500.0)):
            tg.layout_track(p, n, pretension)
    finally:
        tg.layout_track.cache_clear()
    assert len(set(keys)) == 4


class _Recording:
    """Vehicle parameters that note which of their parts are read."""

    def __init__(self, params, read: set[str]) -> None:
        object.__setattr__(self, "_params", params)
        object.__setattr__(self, "_read", read)

    def __getattr__(self, name):
        object.__getattribute__(self, "_read").add(name)
        return getattr(object.__getattribute__(self, "_params"), name)


def test_the_layout_is_keyed_by_everything_the_wrapping_reads(params):
    """The key holds only :data:`LAYOUT_PARAMETERS` (a heavier chassis or another drive reuses the
    layout): the wrapping, traced on both profiles with and without a chosen pretension, reads
    nothing else."""
    for p in (params, params.with_profile("physical")):
        for pretension in (None, 900.0):
            read: set[str] = set()
            tg.wrap_track(_Recording(p, read), 20, pretension)
            assert read <= set(tg.LAYOUT_PARAMETERS), read - set(tg.LAYOUT_PARAMETERS)


def test_a_change_the_wrapping_does_not_read_keeps_the_key(params, monkeypatch):
    keys = []
    monkeypatch.setattr(tg, "cached", lambda kind, key, *rest: keys.append(key))
    heavier = params.replace_values({"chassis.mass_kg": 170.0, "drive.source": "motor"})
    tg.layout_track.cache_clear()
    try:
        for p in (params, heavier):
            tg.layout_track(p, 20)
    finally:
        tg.layout_track.cache_clear()
    assert len(keys) == 2 and keys[0] == keys[1]


def test_a_kept_layout_that_cannot_be_this_belt_is_computed_and_replaced(params, tmp_path, monkeypatch):
    """Issue 34, class 3: an entry that passes as JSON but is not a layout this belt can have is
    not used: the belt moved off its wheels (chords still equal), a chord that does not match the
    vertices, a boolean where the arm angle belongs, the wheels of another track. Each is
    computed anew (the wrapping called once) and the entry replaced by the good one."""
    import json
    monkeypatch.setenv(CACHE_VARIABLE, str(tmp_path))
    tg.layout_track.cache_clear()
    try:
        computed = tg.layout_track(params, 20)
        (entry,) = (tmp_path / "layouts").glob("*.json")
        good = json.loads(entry.read_text())
        value = good["value"]
        plants = {
            "belt off its wheels": {**value, "vertices": [[x + 1.0, z] for x, z in value["vertices"]]},
            "chord of another belt": {**value, "chord": value["chord"] * 1.5},
            "boolean arm angle": {**value, "arm": True},
            "wheels of another track": {**value, "centres": {"sprocket": [0.0, 0.0]}},
        }
        wraps = []  # the wrapping itself is tested elsewhere: count it, return the computed layout
        monkeypatch.setattr(tg, "wrap_track", lambda *args: wraps.append(args) or computed)
        for name, planted in plants.items():
            entry.write_text(json.dumps({**good, "value": planted}))
            tg.layout_track.cache_clear()
            kept = tg.layout_track(params, 20)
            assert len(wraps) == 1, name
            wraps.clear()
            np.testing.assert_array_equal(kept.belt_vertices, computed.belt_vertices, err_msg=name)
            assert json.loads(entry.read_text()) == good, name  # replaced by the good entry
        tg.layout_track.cache_clear()
        tg.layout_track(params, 20)  # the good entry is used again
        assert wraps == []
    finally:
        tg.layout_track.cache_clear()
