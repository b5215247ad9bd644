"""The belt wrapped with a fine element count (N = 160, a static solve of about 7 s): the chords
close equal and the pretension is physical (the coarser counts: tests/unit/test_belt.py)."""
from __future__ import annotations

import numpy as np

from bunker_exudyn.model.track_geometry import layout_track


def test_wrapped_belt_closes_with_equal_chords_at_160_elements(params):
    lay = layout_track(params, 160)
    v = lay.belt_vertices
    chords = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
    assert np.allclose(chords, lay.chord_m, rtol=0, atol=1e-9)
    assert 0.0 < lay.pretension_N < 5000.0
