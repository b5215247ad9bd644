"""Soil compaction assessment (src/bunker_exudyn/studies/analysis/compaction/) against closed forms and conservation laws.

Oracles implemented here, independently of the module: Boussinesq's point-load solution and the
Newmark (1935) / Steinbrenner corner formula for a uniformly loaded rectangle (xi = 3), itself
checked against a direct double integral. The contact fields are synthetic
(:func:`~bunker_exudyn.studies.analysis.compaction.field.result_from_patches`), no Exudyn run.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from bunker_exudyn.io.results import Result
from bunker_exudyn.studies.analysis import compaction as cp

Q_PA = 20e3  # uniform track pressure [Pa]
L_M, B_M = 0.6, 0.15  # one BUNKER PRO track: contact length and width [m]


def newmark_corner_Pa(q_Pa: float, a_m: float, b_m: float, z_m: float) -> float:
    """Boussinesq stress at depth z under the corner of a uniformly loaded a x b rectangle.

    sigma = q/(4 pi) [2mn sqrt(V)/(V + m^2 n^2) (V + 1)/V + atan2(2mn sqrt(V), V - m^2 n^2)],
    m = a/z, n = b/z, V = m^2 + n^2 + 1 (atan2 takes the branch beyond pi/2 when V < m^2 n^2).
    """
    m, n = a_m / z_m, b_m / z_m
    v = m * m + n * n + 1.0
    mn = m * n
    return q_Pa / (4.0 * math.pi) * (2.0 * mn * math.sqrt(v) / (v + mn * mn) * (v + 1.0) / v
                                     + math.atan2(2.0 * mn * math.sqrt(v), v - mn * mn))


def rectangle_tracks(n_along: int, n_across: int, pressure=None, times_s=(0.0,), speed_m_per_s: float = 0.0,
                     x0_m: float = 0.0, y0_m: float = 0.0, sinkage_m: float = 0.0, length_m: float = L_M,
                     width_m: float = B_M) -> dict:
    """One track: an L x B rectangle [x0, x0 + L] x [y0, y0 + B] of n_along elements with
    n_across points side by side, moving along +x; ``pressure(x_rel)`` per point [Pa]."""
    t = np.asarray(times_s, dtype=float)
    dx, dy = length_m / n_along, width_m / n_across
    xa = (np.arange(n_along) + 0.5) * dx
    ya = y0_m + (np.arange(n_across) + 0.5) * dy
    x = x0_m + xa[None, :, None] + speed_m_per_s * t[:, None, None] + 0.0 * ya[None, None, :]
    y = np.broadcast_to(ya[None, None, :], x.shape)
    p = np.broadcast_to((Q_PA * np.ones_like(xa) if pressure is None else pressure(xa))[None, :, None], x.shape)
    return {"xy_m": np.stack([x, y], axis=-1), "pressure_Pa": np.array(p),
            "area_m2": np.full((n_along, n_across), dx * dy), "soil_sinkage_m": np.full(x.shape, sinkage_m)}


def rectangle_field(n_along: int, n_across: int, **kw) -> cp.ContactField:
    times = kw.pop("times_s", (0.0,))
    return cp.contact_field(cp.result_from_patches(times, {"left": rectangle_tracks(n_along, n_across, times_s=times,
                                                                                    **kw)}))


# ------------------------------------------------------------------ point load

def test_point_load_on_the_axis_is_boussinesq():
    """xi = 3 on the axis: sigma_z = 3 P / (2 pi z^2); exact up to round-off."""
    for z in (0.05, 0.1, 0.3, 1.0):
        assert cp.point_load_vertical_stress_Pa(0.0, z, 1000.0, xi=3.0) == pytest.approx(
            3.0 * 1000.0 / (2.0 * math.pi * z * z), rel=1e-13)


def test_point_load_off_the_axis_is_boussinesq():
    """xi = 3 anywhere: sigma_z = 3 P z^3 / (2 pi R^5), R^2 = r^2 + z^2."""
    r = np.array([0.0, 0.02, 0.1, 0.3, 1.0, 3.0])
    for z in (0.1, 0.5):
        expected = 3.0 * 500.0 * z ** 3 / (2.0 * math.pi * (r * r + z * z) ** 2.5)
        np.testing.assert_allclose(cp.point_load_vertical_stress_Pa(r, z, 500.0, xi=3.0), expected, rtol=1e-13)


@pytest.mark.parametrize("xi", [1.5, 3.0, 4.0, 5.0, 6.0])
def test_point_load_stress_integrates_to_the_load(xi):
    """Equilibrium: the integral of sigma_z over any horizontal plane is P for every xi (quad, 1e-8)."""
    z, p = 0.2, 1000.0
    total, _ = integrate.quad(lambda r: 2.0 * math.pi * r * cp.point_load_vertical_stress_Pa(r, z, p, xi),
                              0.0, np.inf, limit=200)
    assert total == pytest.approx(p, rel=1e-8)


def test_xi_5_is_more_concentrated_than_xi_3():
    """On the axis sigma_z scales with xi (5/3), and it falls off faster with distance."""
    on_3, on_5 = (cp.point_load_vertical_stress_Pa(0.0, 0.2, 1000.0, xi) for xi in (3.0, 5.0))
    assert on_5 / on_3 == pytest.approx(5.0 / 3.0, rel=1e-13)
    far_3, far_5 = (cp.point_load_vertical_stress_Pa(0.4, 0.2, 1000.0, xi) for xi in (3.0, 5.0))
    assert far_5 < far_3


def test_superposition_matches_the_sum_of_point_loads_in_chunks():
    rng = np.random.default_rng(1)
    lx, ly, p = rng.uniform(-0.3, 0.3, 50), rng.uniform(-0.1, 0.1, 50), rng.uniform(10, 100, 50)
    x, y = rng.uniform(-0.5, 0.5, 37), rng.uniform(-0.5, 0.5, 37)
    direct = [sum(cp.point_load_vertical_stress_Pa(math.hypot(xa - a, ya - b), 0.15, pa, 4.0)
                  for a, b, pa in zip(lx, ly, p)) for xa, ya in zip(x, y)]
    np.testing.assert_allclose(cp.vertical_stress_Pa(x, y, 0.15, lx, ly, p, 4.0, max_pairs=120), direct, rtol=1e-12)


# ------------------------------------------------------------------ uniformly loaded rectangle

def test_newmark_formula_is_the_boussinesq_integral():
    """The oracle itself: direct double integral of the xi = 3 kernel (dblquad, 1e-8)."""
    a, b, z = 0.6, 0.15, 0.1
    direct, _ = integrate.dblquad(lambda y, x: 3.0 * Q_PA * z ** 3 / (2 * math.pi * (x * x + y * y + z * z) ** 2.5),
                                  0.0, a, 0.0, b, epsabs=1e-9, epsrel=1e-11)
    assert newmark_corner_Pa(Q_PA, a, b, z) == pytest.approx(direct, rel=1e-8)
    assert newmark_corner_Pa(Q_PA, 1e4, 1e4, 0.1) == pytest.approx(Q_PA / 4.0, rel=1e-6)  # quarter-space


@pytest.mark.parametrize("z", [0.1, 0.3])
def test_rectangle_centre_and_corner_converge_to_newmark(z):
    """Track rectangle 0.6 x 0.15 m at 20 kPa, xi = 3, through the whole chain (contact points ->
    sub-patches -> point loads). Midpoint rule of a smooth integrand: error O(h^2) as the load
    spacing h halves (measured ratios 3.5-4.0). Measured at 0.1 m, centre / corner: h = 2 cm
    (the default resolution there) 2.1e-3 / 3.5e-4, h = 2.5 mm 3.7e-5 / 6.3e-6."""
    field = rectangle_field(4, 2)  # 15 cm x 7.5 cm patches, split by the spacing
    centre = 4.0 * newmark_corner_Pa(Q_PA, L_M / 2, B_M / 2, z)
    corner = newmark_corner_Pa(Q_PA, L_M, B_M, z)
    errors = []
    for h in (0.04, 0.02, 0.01, 0.005, 0.0025):
        s = cp.vertical_stress_at_time_Pa(field, 0.0, [L_M / 2, 0.0], [B_M / 2, 0.0], z, xi=3.0, spacing_m=h)
        errors.append(np.abs(s / [centre, corner] - 1.0))
    errors = np.array(errors)
    assert (errors[-1] < 1e-4).all(), errors
    assert (errors[:-1] / errors[1:] > 3.0).all(), errors  # second order


def test_stress_converges_when_the_contact_field_is_refined():
    """A non-uniform track pressure (peaks under 5 road wheels) recorded at 16 x 2 ... 256 x 32
    points, loads at the points themselves (no sub-patches): the stress at 0.1 m converges at
    second order once the 12 cm wheel period is resolved (changes 1.4 %, 0.69 %, 0.17 %,
    0.043 % per halving)."""
    def wheels(x):
        return Q_PA * (1.0 + 0.6 * np.cos(2 * math.pi * 5 * x / L_M))
    x = np.linspace(-0.1, 0.7, 17)
    y = np.full_like(x, 0.5 * B_M)
    stresses = []
    for n_along, n_across in ((16, 2), (32, 4), (64, 8), (128, 16), (256, 32)):
        f = rectangle_field(n_along, n_across, pressure=wheels)
        stresses.append(cp.vertical_stress_at_time_Pa(f, 0.0, x, y, 0.1, xi=5.0, spacing_m=1.0))
    change = [np.abs(b - a).max() / np.abs(b).max() for a, b in zip(stresses, stresses[1:])]
    assert change[-1] < 5e-4, change
    assert all(c1 / c2 > 3.5 for c1, c2 in zip(change[1:-1], change[2:])), change


@pytest.mark.parametrize("z", [0.1, 0.3, 0.5])
def test_stress_map_matches_the_direct_superposition_and_newmark(z):
    """The map (loads shared out to cell centres, FFT superposition, cell z/10) against the
    direct sum at the same cell centres and the closed form under the centre, xi = 3.
    Measured: map vs direct 4.6e-3 / 3.3e-3 / 3.7e-3 of the peak, peak vs Newmark -1.4e-3 /
    -2.8e-3 / -4.5e-3 (the nearest cell centre is up to half a cell off the patch centre)."""
    field = rectangle_field(4, 2, times_s=(0.0, 0.01))
    m = cp.max_vertical_stress_map(field, z, xi=3.0)
    assert m.grid.cell_m == pytest.approx(z / 10)
    xc, yc = np.meshgrid(m.grid.x_centres_m, m.grid.y_centres_m)
    direct = cp.vertical_stress_at_time_Pa(field, 0.0, xc, yc, z, xi=3.0, spacing_m=m.grid.cell_m)
    centre = 4.0 * newmark_corner_Pa(Q_PA, L_M / 2, B_M / 2, z)
    assert np.abs(m.max_stress_Pa - direct).max() < 6e-3 * centre
    assert m.max_stress_Pa.max() == pytest.approx(centre, rel=6e-3)


# ------------------------------------------------------------------ footprint

def test_binning_conserves_force_at_one_instant():
    """Sum over cells of contact pressure x contact area = sum of point forces (round-off)."""
    rng = np.random.default_rng(7)
    tracks = {side: {"xy_m": rng.uniform(-0.4, 0.4, (1, 30, 4, 2)) + [0, y],
                     "pressure_Pa": rng.uniform(0, 9e4, (1, 30, 4)), "area_m2": rng.uniform(1e-4, 2e-3, (30, 4))}
              for side, y in (("left", 0.3), ("right", -0.3))}
    field = cp.contact_field(cp.result_from_patches([0.0], tracks))
    sub = field.sub_patches(0, 0.01)
    grid = cp.Grid.covering(sub.x_m, sub.y_m, 0.02)
    force, area = cp.bin_contact(sub.x_m, sub.y_m, sub.force_N, sub.area_m2, grid)
    pressure = np.divide(force, area, out=np.zeros_like(force), where=area > 0)
    total = sum((t["pressure_Pa"] * t["area_m2"]).sum() for t in tracks.values())
    assert (pressure * area).sum() == pytest.approx(total, rel=1e-12)
    assert force.sum() == pytest.approx(total, rel=1e-12) and sub.force_N.sum() == pytest.approx(total, rel=1e-12)
    assert area.sum() == pytest.approx(sum(t["area_m2"].sum() for t in tracks.values()), rel=1e-12)


@pytest.mark.parametrize("yaw_deg", [0.0, 30.0])
def test_uniform_patch_footprint_has_its_pressure_and_area(yaw_deg):
    """A standing 0.6 x 0.15 m patch at 20 kPa: every loaded cell shows exactly 20 kPa (the cell
    pressure is force / contact area, free of aliasing); the loaded cells cover the patch plus
    at most a cell-wide rim (2 cm grid), also when the heading is turned by 30 deg."""
    tracks = rectangle_tracks(20, 2, times_s=(0.0, 0.01), sinkage_m=0.01)
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    xy = tracks["xy_m"].copy()
    tracks["xy_m"] = np.stack([c * xy[..., 0] - s * xy[..., 1], s * xy[..., 0] + c * xy[..., 1]], axis=-1)
    field = cp.contact_field(cp.result_from_patches([0.0, 0.01], {"left": tracks}, yaw_rad=math.radians(yaw_deg)))
    assert field.width_m[0] == pytest.approx(B_M / 2, rel=1e-9)  # strip width from the point spacing
    fp = cp.footprint(field, cell_m=0.02)
    loaded = fp.peak_pressure_Pa > 0
    np.testing.assert_allclose(fp.peak_pressure_Pa[loaded], Q_PA, rtol=1e-12)
    np.testing.assert_allclose(fp.mean_pressure_Pa[loaded], Q_PA, rtol=1e-12)
    np.testing.assert_allclose(fp.max_soil_sinkage_m[loaded], 0.01, rtol=1e-12)
    assert L_M * B_M < fp.loaded_area_m2 < (L_M + 0.04) * (B_M + 0.04)


def test_moving_load_footprint():
    """A 0.6 x 0.15 m patch at 20 kPa moving 0.5 m/s along x for 2 s, sampled every 10 ms:
    cells on the middle of the path are loaded while any sub-patch centre is in them, for
    (L + cell - spacing) / v = (0.6 + 0.02 - 0.01) / 0.5 = 1.22 s (to one sample), all at 20 kPa;
    the loaded strip is (L + v T) long; the rut profile follows the sinkage."""
    t = np.arange(201) * 0.01
    v = 0.5
    path = np.stack([L_M / 2 + v * t, 0.0 * t], axis=1)  # chassis on y = 0, the track on its left
    track = rectangle_tracks(20, 2, times_s=t, speed_m_per_s=v, y0_m=0.2, sinkage_m=0.02)
    field = cp.contact_field(cp.result_from_patches(t, {"left": track}, path_m=path))
    fp = cp.footprint(field, cell_m=0.02)
    loaded = fp.peak_pressure_Pa > 0
    np.testing.assert_allclose(fp.peak_pressure_Pa[loaded], Q_PA, rtol=1e-12)
    xc = fp.grid.x_centres_m
    middle = (xc > 0.7) & (xc < 1.0)
    j = np.argmin(np.abs(fp.grid.y_centres_m - (0.2 + B_M / 2)))
    np.testing.assert_allclose(fp.contact_time_s[j, middle], (L_M + 0.02 - 0.01) / v, atol=0.0101)
    length = loaded.any(axis=0).sum() * fp.grid.cell_m
    assert L_M + v * t[-1] <= length <= L_M + v * t[-1] + 0.04
    rut = cp.rut_profile(fp, field)
    assert rut.station_m[-1] == pytest.approx(v * t[-1], rel=1e-9)
    np.testing.assert_allclose(rut.left_m, 0.02, rtol=1e-12)
    np.testing.assert_allclose(rut.right_m, 0.0)


def test_moving_load_stress_map_is_smooth_and_uniform_along_the_path():
    """Under the middle of the path every cell sees the same maximum stress (the load passes over
    each in turn): spread along the path below 1 % with the automatic time stride."""
    t = np.arange(201) * 0.01
    field = cp.contact_field(cp.result_from_patches(t, {"left": rectangle_tracks(20, 2, times_s=t, speed_m_per_s=0.5)}))
    m = cp.max_vertical_stress_map(field, 0.1, xi=5.0)
    assert m.time_stride >= 2  # 5 mm per sample, 2 cm resolution
    j = np.argmin(np.abs(m.grid.y_centres_m - B_M / 2))
    xc = m.grid.x_centres_m
    row = m.max_stress_Pa[j, (xc > 0.6) & (xc < 1.0)]
    assert row.std() / row.mean() < 0.01
    still = cp.vertical_stress_at_time_Pa(field, 1.0, [0.8], [B_M / 2], 0.1, xi=5.0, spacing_m=0.02)
    assert row.max() == pytest.approx(still[0], rel=0.01)


# ------------------------------------------------------------------ assessment and metrics

def test_metrics_of_a_standing_uniform_track():
    """Both tracks at 20 kPa: peak and mean ground pressure 20 kPa, stress at 0.1 m within 1 %
    of the xi = 3 closed form under one track (the other track 0.6 m away adds 0.1 %)."""
    both = (0.0, 0.01)
    tracks = {"left": rectangle_tracks(20, 2, times_s=both, y0_m=0.3, sinkage_m=0.01),
              "right": rectangle_tracks(20, 2, times_s=both, y0_m=-0.45)}
    result = cp.result_from_patches(both, tracks)
    metrics = cp.compaction_metrics(result, xi=3.0, depths_m=[0.1, 0.3], precompression_Pa=10e3)
    assert metrics["peak_ground_pressure_Pa"] == pytest.approx(Q_PA, rel=1e-12)
    assert metrics["mean_ground_pressure_Pa"] == pytest.approx(Q_PA, rel=1e-12)
    assert metrics["max_soil_sinkage_m"] == pytest.approx(0.01)
    centre = 4.0 * newmark_corner_Pa(Q_PA, L_M / 2, B_M / 2, 0.1)
    assert metrics["max_vertical_stress_Pa_at_100_mm"] == pytest.approx(centre, rel=0.01)
    assert metrics["max_stress_ratio_at_100_mm"] == pytest.approx(metrics["max_vertical_stress_Pa_at_100_mm"] / 10e3)
    assert metrics["area_above_precompression_m2_at_100_mm"] > 0
    assert all(isinstance(v, float) for v in metrics.values())
    assert "max_stress_ratio_at_100_mm" not in cp.compaction_metrics(result, depths_m=[0.1])


def test_risk_classes():
    np.testing.assert_array_equal(cp.compaction_risk_class([0.0, 0.49, 0.5, 0.99, 1.0, 3.0]), [0, 0, 1, 1, 2, 2])


def test_a_result_without_contact_points_is_refused():
    t = np.arange(3) * 0.01
    bare = Result({"time_s": t, "chassis/position_m": np.zeros((3, 3))}, {})
    with pytest.raises(cp.CompactionError, match="no contact-point channels"):
        cp.contact_field(bare, "run.h5")
    result = cp.result_from_patches(t, {"left": rectangle_tracks(4, 2, times_s=t)})
    result.attributes["contact_point_area_m2"] = "{}"
    with pytest.raises(cp.CompactionError, match="contact_point_area_m2"):
        cp.contact_field(result)


@pytest.mark.parametrize("kw,needle", [({"xi": 0.0}, "xi"), ({"depths_m": [-0.1]}, "depths_m"),
                                       ({"depths_m": []}, "depths_m"), ({"cell_m": 0.0}, "cell_m"),
                                       ({"precompression_Pa": -1.0}, "precompression_Pa"),
                                       ({"time_stride": 0}, "time_stride")])
def test_bad_settings_name_the_argument(kw, needle):
    result = cp.result_from_patches([0.0], {"left": rectangle_tracks(4, 2)})
    with pytest.raises(cp.CompactionError) as err:
        cp.assess_compaction(result, **kw)
    assert err.value.argument == needle


def test_verdict_lines_by_depth_and_a_rigid_floor_named():
    """One line per depth with the risk class of the ratio (low < 0.5 <= moderate < 1 <= high), the
    rigid floor named first (issue 35)."""
    from bunker_exudyn.studies.analysis.compaction.assessment import verdict_lines
    rows = [{"depth_m": d, "max_vertical_stress_Pa": s, "precompression_Pa": 60e3, "max_stress_ratio": s / 60e3,
             "area_moderate_risk_m2": a, "area_above_precompression_m2": b}
            for d, s, a, b in ((0.1, 66e3, 0.3, 0.1), (0.2, 36e3, 0.2, 0.0), (0.3, 12e3, 0.0, 0.0))]
    lines = verdict_lines({"rigid_floor": "concrete", "depths": rows})
    assert lines[0].startswith("the run was on a rigid floor (concrete)")
    assert lines[1] == ("at 0.1 m: peak vertical stress 66.0 kPa = 1.10 x the precompression stress 60 kPa: high risk "
                        "(area at moderate risk or above 0.30 m^2, above the precompression stress 0.10 m^2)")
    assert ": moderate risk" in lines[2] and ": low risk" in lines[3]
    assert verdict_lines({"rigid_floor": None, "depths": [{"depth_m": 0.5, "max_vertical_stress_Pa": 1e3}]}) == [
        "at 0.5 m: peak vertical stress 1.0 kPa (no verdict: give --precompression-kPa)"]
