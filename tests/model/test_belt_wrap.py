"""Belt wrapping over the documented element-count range (model tier: each wrap takes seconds)."""
from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize("n", [44, 52, 72, 105, 166])
def test_element_counts_that_once_failed_to_wrap(params, n):
    """Element counts inside the documented range that once ended in an internal error: the
    secant iterations jittered by a few ulps around their root (44, 52, 72), and the hull's
    gift wrapping passed the start circle when the sprocket's and the road wheels' bottoms lie on
    one line to 1e-10 m (105, 166). The belt closes with equal chords and a positive tension."""
    from bunker_exudyn.model.track_geometry import wrap_track
    layout = wrap_track(params, n, None)
    chords = np.linalg.norm(np.roll(layout.belt_vertices, -1, axis=0) - layout.belt_vertices, axis=1)
    assert len(chords) == n and np.ptp(chords) < 1e-9 and layout.pretension_N > 0.0
