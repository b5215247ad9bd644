"""Unit tests of bunker_exudyn.params.terrain (terrain library, paper Sec. 2.5)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import (
    AnalyticTerrain, FlatTerrain, GridTerrain, InclinedPlane, StepTerrain, TerrainError, surface_heights)
from bunker_exudyn.params.terrain_files import list_terrains, load_terrain

DATA = Path(__file__).resolve().parents[2] / "src" / "bunker_exudyn" / "data"
BUILT_IN = {"flat_linoleum", "step_0153_concrete", "slope_10deg_sandy_loam",
            "side_slope_10deg_sandy_loam", "example_grid"}
POINTS = [(-3.2, 1.7), (0.0, 0.0), (0.3, -0.4), (0.30001, 2.5), (12.0, -7.5)]


@pytest.fixture(scope="module")
def rigid():
    return load_soil("linoleum")


@pytest.fixture(scope="module")
def sand():
    return load_soil("dry_sand_lll")


def _central(fn, x: float, y: float, h: float) -> tuple[float, float]:
    """Central differences of fn(x, y) (independent of the module's own)."""
    return ((fn(x + h, y) - fn(x - h, y)) / (2 * h), (fn(x, y + h) - fn(x, y - h)) / (2 * h))


def _grid(f, x: np.ndarray, y: np.ndarray, soil, **kwargs) -> GridTerrain:
    """GridTerrain of f sampled on the nodes (heights[j, i] = f(x[i], y[j]))."""
    xx, yy = np.meshgrid(x, y)
    return GridTerrain(x, y, f(xx, yy), [soil], **kwargs)


# ---------------------------------------------------------------- analytic terrains -------
def test_inclined_plane_heights_and_gradient(rigid) -> None:
    plane = InclinedPlane(rigid, longitudinal_slope_deg=10.0, side_slope_deg=-5.0, height_m=0.2)
    sx, sy = math.tan(math.radians(10.0)), math.tan(math.radians(-5.0))
    for x, y in POINTS:
        assert plane.height(x, y) == pytest.approx(0.2 + sx * x + sy * y, abs=1e-15)
        assert plane.gradient(x, y) == pytest.approx((sx, sy), abs=1e-15)
        assert plane.soil_at(x, y) is rigid
    assert plane.is_uniform and plane.name == "inclined"
    assert InclinedPlane(rigid).height(3.0, -4.0) == 0.0


def test_side_slope_raises_the_left(rigid) -> None:
    """REP 103: y is left, so a positive side slope puts the left track uphill."""
    plane = InclinedPlane(rigid, side_slope_deg=10.0)
    assert plane.height(0.0, 0.3) > plane.height(0.0, -0.3)
    assert plane.gradient(0.0, 0.0)[0] == 0.0


def test_step_matches_closed_form(rigid) -> None:
    """Facts sheet §7: z = 0.153 * 0.5 * (tanh(1e4 (x - 0.3)) + 1)."""
    step = StepTerrain(rigid)
    for x in (-1.0, 0.2999, 0.29999, 0.3, 0.30001, 0.3001, 5.0):
        expected = 0.153 * 0.5 * (math.tanh(1e4 * (x - 0.3)) + 1.0)
        assert step.height(x, 7.0) == pytest.approx(expected, rel=1e-15, abs=1e-18)
    assert step.height(0.3, 0.0) == pytest.approx(0.0765, rel=1e-15)
    assert step.height(-1.0, 0.0) == 0.0 and step.height(1.0, 0.0) == 0.153
    # 80 % of the rise within +-0.11 mm of the edge (docs/authors_model.md §7)
    rise = step.height(0.30011, 0.0) - step.height(0.29989, 0.0)
    assert rise == pytest.approx(0.8 * 0.153, rel=0.01)


def test_step_gradient_matches_finite_differences(rigid) -> None:
    step = StepTerrain(rigid)
    # h = 1e-8 m is 1e-4 of the tanh width 1/a: relative truncation error ~ (a h)^2 ~ 1e-8
    for x in (0.2997, 0.29995, 0.3, 0.30002, 0.3004):
        gx, gy = step.gradient(x, 0.4)
        fx, fy = _central(step.height, x, 0.4, 1e-8)
        assert gx == pytest.approx(fx, rel=1e-6)
        assert gy == 0.0 and fy == 0.0
    assert step.gradient(0.3, 0.0)[0] == pytest.approx(0.5 * 0.153 * 1e4, rel=1e-15)


def test_step_far_from_edge_no_overflow(rigid) -> None:
    step = StepTerrain(rigid, height_m=-0.1, sharpness_per_m=1e12)  # a step down, very sharp
    for x in (-1e300, -1.0, 1.0, 1e300, math.inf, -math.inf):
        assert step.gradient(x, 0.0) == (0.0, 0.0)
        assert math.isfinite(step.height(x, 0.0))
    assert step.height(1e300, 0.0) == -0.1


def test_analytic_terrain_with_and_without_gradient(rigid) -> None:
    def f(x, y):
        return 0.05 * math.sin(x) * math.cos(2.0 * y)

    def g(x, y):
        return 0.05 * math.cos(x) * math.cos(2.0 * y), -0.1 * math.sin(x) * math.sin(2.0 * y)

    given = AnalyticTerrain(rigid, f, g, name="waves")
    by_differences = AnalyticTerrain(rigid, f)
    for x, y in POINTS:
        assert given.height(x, y) == f(x, y)
        assert given.gradient(x, y) == g(x, y)
        # default step 1e-5 m: error ~ h^2 |f'''| / 6 + eps |f| / h ~ 1e-11
        assert by_differences.gradient(x, y) == pytest.approx(g(x, y), abs=1e-10)
    assert given.name == "waves" and given.is_uniform


@pytest.mark.parametrize("make", [
    lambda s: FlatTerrain(s, height_m=1),
    lambda s: InclinedPlane(s, 3, -2, 1),
    lambda s: StepTerrain(s, 1, 0, 10),
    lambda s: AnalyticTerrain(s, lambda x, y: np.float64(x * y)),
    lambda s: _grid(lambda x, y: x + y, np.arange(3.0), np.arange(4.0), s),
], ids=["flat", "inclined", "step", "analytic", "grid"])
def test_height_and_gradient_are_python_floats(rigid, make) -> None:
    terrain = make(rigid)
    for x, y in POINTS:
        assert type(terrain.height(x, y)) is float
        assert all(type(v) is float for v in terrain.gradient(x, y))
    assert isinstance(terrain.name, str) and isinstance(terrain.is_uniform, bool)


@pytest.mark.parametrize("make", [
    lambda s: FlatTerrain(s, height_m=1),
    lambda s: InclinedPlane(s, 3, -2, 1),
    lambda s: StepTerrain(s, 0.153, 0.3, 1e4),
    lambda s: AnalyticTerrain(s, lambda x, y: np.float64(np.sin(x) * y)),
    lambda s: _grid(lambda x, y: x * x + y, np.arange(3.0), np.arange(4.0), s),
], ids=["flat", "inclined", "step", "analytic", "grid"])
def test_surface_heights_equal_the_scalar_heights(rigid, make) -> None:
    # the contact manager's vectorised heights must be the user functions' scalar ones: a
    # difference would switch connectors on or off at the wrong points (equal up to rounding:
    # numpy's tanh may differ from math's by an ulp of the 1 it is added to, 1e-16 m absolute)
    terrain = make(rigid)
    rng = np.random.default_rng(3)
    x = np.concatenate([[p[0] for p in POINTS], rng.uniform(-4, 4, 200), 0.3 + rng.normal(0, 1e-4, 50)])
    y = np.concatenate([[p[1] for p in POINTS], rng.uniform(-4, 4, 250)])
    z = surface_heights(terrain, x.reshape(5, -1), y.reshape(5, -1))
    assert z.shape == (5, len(x) // 5)
    expected = np.array([terrain.height(a, b) for a, b in zip(x, y)])
    np.testing.assert_allclose(z.ravel(), expected, rtol=4e-16, atol=1e-16)


@pytest.mark.parametrize("make, key", [
    (lambda s: InclinedPlane(s, longitudinal_slope_deg=90.0), "longitudinal_slope_deg"),
    (lambda s: InclinedPlane(s, side_slope_deg=math.nan), "side_slope_deg"),
    (lambda s: StepTerrain(s, sharpness_per_m=0.0), "sharpness_per_m"),
    (lambda s: StepTerrain(s, edge_x_m="0.3"), "edge_x_m"),
    (lambda s: FlatTerrain("linoleum"), "soil"),
    (lambda s: AnalyticTerrain(s, 0.0), "height_fn"),
    (lambda s: AnalyticTerrain(s, math.hypot, fd_step_m=-1e-5), "fd_step_m"),
])
def test_constructors_validate(rigid, make, key) -> None:
    with pytest.raises(TerrainError, match=f"key '{key}'"):
        make(rigid)


# ---------------------------------------------------------------- grid terrain -----------
def _biquadratic(x, y):
    return 0.1 + 0.2 * x - 0.3 * y + 0.05 * x * x + 0.04 * x * y - 0.02 * y * y \
        + 0.01 * x * x * y - 0.03 * x * y * y + 0.007 * x * x * y * y


def _smooth(x, y):
    return np.sin(2.0 * x) * np.cos(1.5 * y) + 0.1 * x * y


def _smooth_gradient(x, y):
    return (2.0 * np.cos(2.0 * x) * np.cos(1.5 * y) + 0.1 * y,
            -1.5 * np.sin(2.0 * x) * np.sin(1.5 * y) + 0.1 * x)


@pytest.fixture(scope="module")
def random_points() -> np.ndarray:
    return np.random.default_rng(7).uniform(0.0, 2.0, (400, 2))


def test_grid_reproduces_biquadratic_exactly(rigid, random_points) -> None:
    """Second-order node slopes are exact for degree <= 2 in x and in y, so is the patch."""
    x = np.array([0.0, 0.3, 0.5, 1.1, 1.4, 2.0])     # non-uniform on purpose
    y = np.array([0.0, 0.7, 1.0, 1.6, 2.0])
    grid = _grid(_biquadratic, x, y, rigid)
    for px, py in random_points:
        assert grid.height(px, py) == pytest.approx(_biquadratic(px, py), abs=1e-13)
        exact = _central(_biquadratic, px, py, 1e-6)
        assert grid.gradient(px, py) == pytest.approx(exact, abs=1e-8)


def test_grid_converges_at_third_order(rigid, random_points) -> None:
    """Max error over the domain: heights O(h^3), slopes O(h^2) (one-sided edge slopes too)."""
    errors = []
    for n in (11, 21, 41):
        axis = np.linspace(0.0, 2.0, n)
        grid = _grid(_smooth, axis, axis, rigid)
        e_z = max(abs(grid.height(px, py) - _smooth(px, py)) for px, py in random_points)
        e_g = max(np.max(np.abs(np.subtract(grid.gradient(px, py), _smooth_gradient(px, py))))
                  for px, py in random_points)
        errors.append((e_z, e_g))
    assert errors[0][0] < 5e-3 and errors[0][1] < 0.1  # 0.2 m grid on a unit-amplitude surface
    for coarse, fine in zip(errors, errors[1:]):
        assert math.log2(coarse[0] / fine[0]) > 2.7   # observed 2.9 and 3.5
        assert math.log2(coarse[1] / fine[1]) > 1.8   # observed 2.0 and 2.2


def test_grid_passes_through_nodes(rigid) -> None:
    x, y = np.linspace(-1.0, 1.0, 7), np.array([0.0, 0.5, 0.6, 1.5])
    grid = _grid(_smooth, x, y, rigid)
    for j, yj in enumerate(y):
        for i, xi in enumerate(x):
            assert grid.height(float(xi), float(yj)) == pytest.approx(grid.heights_m[j, i],
                                                                      abs=1e-15)


def test_grid_gradient_matches_finite_differences(rigid, random_points) -> None:
    axis = np.linspace(0.0, 2.0, 9)
    grid = _grid(_smooth, axis, axis, rigid)
    for px, py in random_points:
        # h = 1e-6 m inside a 0.25 m cell: error ~ h^2 |z'''| + eps / h ~ 1e-10
        assert grid.gradient(px, py) == pytest.approx(_central(grid.height, px, py, 1e-6),
                                                      abs=1e-8)


def test_grid_is_c1_across_cell_boundaries(rigid) -> None:
    axis = np.linspace(0.0, 2.0, 6)
    grid = _grid(_smooth, axis, axis, rigid)
    eps = 1e-10
    for node in axis[1:-1]:
        for other in (0.13, 0.77, 1.91):
            for below, above in (((node - eps, other), (node + eps, other)),
                                 ((other, node - eps), (other, node + eps))):
                assert grid.height(*below) == pytest.approx(grid.height(*above), abs=1e-9)
                assert grid.gradient(*below) == pytest.approx(grid.gradient(*above), abs=1e-8)


def test_grid_outside_is_clamped_to_edge(rigid) -> None:
    axis = np.linspace(0.0, 2.0, 5)
    grid = _grid(_smooth, axis, axis, rigid)
    assert grid.height(-3.0, 0.7) == grid.height(0.0, 0.7)
    assert grid.height(2.5, 9.0) == pytest.approx(grid.height(2.0, 2.0), abs=1e-15)
    gx, gy = grid.gradient(-3.0, 0.7)
    assert gx == 0.0 and gy == pytest.approx(grid.gradient(0.0, 0.7)[1], abs=1e-15)
    assert grid.gradient(5.0, -5.0) == (0.0, 0.0)
    assert math.isnan(grid.height(math.nan, 0.5))  # a diverged state is not hidden


def test_grid_soil_per_cell(rigid, sand) -> None:
    clay = load_soil("heavy_clay_wes")
    x, y = np.array([0.0, 1.0, 2.0, 4.0]), np.array([-1.0, 0.0, 1.0])
    index = np.array([[0, 1, 0],
                      [1, 1, 0]])           # rows = y cells, columns = x cells
    grid = GridTerrain(x, y, np.zeros((3, 4)), [rigid, sand], index, default_soil=clay)
    assert grid.soil_at(0.5, -0.5) is rigid
    assert grid.soil_at(1.5, -0.5) is sand
    assert grid.soil_at(0.5, 0.5) is sand
    assert grid.soil_at(3.9, 0.9) is rigid
    assert grid.soil_at(1.0, -0.5) is sand      # on a node line: the cell above
    assert grid.soil_at(4.0, 1.0) is rigid      # far corner belongs to the last cell
    assert grid.soil_at(4.01, 0.0) is clay and grid.soil_at(1.0, -1.2) is clay
    assert not grid.is_uniform
    assert _grid(lambda a, b: a * 0.0, x, y, rigid).is_uniform
    assert not _grid(lambda a, b: a * 0.0, x, y, rigid, default_soil=sand).is_uniform


def test_grid_arrays_are_read_only_copies(rigid) -> None:
    heights = np.zeros((2, 3))
    grid = GridTerrain(np.arange(3.0), np.arange(2.0), heights, [rigid])
    heights[0, 0] = 1.0
    assert grid.height(0.0, 0.0) == 0.0
    with pytest.raises(ValueError):
        grid.heights_m[0, 0] = 1.0


def test_every_compiled_surface_has_one_numba_type(rigid) -> None:
    """The contact kernels take the surface tuple: a grid's (read-only axes and soil index on the
    terrain object) must type like the flat one's, else each kernel compiles a second signature
    (about 35 s on a first field run)."""
    numba = pytest.importorskip("numba")
    grid = GridTerrain(np.arange(3.0), np.arange(2.0), np.zeros((2, 3)), [rigid],
                       soil_index=np.zeros((1, 2), dtype=int))
    flat = numba.typeof(FlatTerrain(rigid).surface)
    for terrain in (grid, StepTerrain(rigid), InclinedPlane(rigid, 1.0, 2.0)):
        assert numba.typeof(terrain.surface) == flat, terrain


@pytest.mark.parametrize("kwargs, key", [
    (dict(x_m=[0.0, 1.0, 1.0]), "x_m"),
    (dict(y_m=[[0.0, 1.0]]), "y_m"),
    (dict(heights_m=np.zeros((3, 2))), "heights_m"),
    (dict(heights_m=np.array([[0.0, 1.0, np.nan], [0.0, 0.0, 0.0]])), "heights_m"),
    (dict(soils=[]), "soils"),
    (dict(soil_index=[[0, 2]]), "soil_index"),
    (dict(soil_index=[[0]]), "soil_index"),
    (dict(default_soil="linoleum"), "default_soil"),
])
def test_grid_constructor_validates(rigid, kwargs, key) -> None:
    args = dict(x_m=[0.0, 1.0, 2.0], y_m=[0.0, 1.0], heights_m=np.zeros((2, 3)), soils=[rigid])
    with pytest.raises(TerrainError, match=f"key '{key}'"):
        GridTerrain(**{**args, **kwargs})


# ---------------------------------------------------------------- built-in files ---------
def test_list_terrains() -> None:
    assert set(list_terrains()) == BUILT_IN


@pytest.mark.parametrize("name", sorted(BUILT_IN))
def test_load_every_built_in(name: str) -> None:
    terrain = load_terrain(name)
    assert terrain.name == name
    assert type(terrain.height(0.1, 0.2)) is float
    assert len(terrain.gradient(0.1, 0.2)) == 2


def test_built_in_parameters() -> None:
    step = load_terrain("step_0153_concrete")
    assert isinstance(step, StepTerrain) and step.soil.name == "concrete"
    assert (step.height_m, step.edge_x_m, step.sharpness_per_m) == (0.153, 0.3, 1e4)
    slope = load_terrain("slope_10deg_sandy_loam")
    assert slope.soil.name == "sandy_loam_paper"
    assert slope.gradient(0.0, 0.0) == pytest.approx((math.tan(math.radians(10.0)), 0.0))
    side = load_terrain("side_slope_10deg_sandy_loam")
    assert side.gradient(0.0, 0.0) == pytest.approx((0.0, math.tan(math.radians(10.0))))
    flat = load_terrain("flat_linoleum")
    assert isinstance(flat, FlatTerrain) and flat.soil.name == "linoleum"
    grid = load_terrain("example_grid")
    assert isinstance(grid, GridTerrain) and grid.heights_m.shape == (7, 9)
    assert grid.height(1.0, 0.0) == 0.05
    assert grid.soil_at(1.2, 0.1).name == "dry_sand_lll"
    assert grid.soil_at(-0.8, 1.2).name == "sandy_loam_paper"
    assert grid.soil_at(10.0, 0.0).name == "sandy_loam_paper"


def test_soil_name_and_soil_file_give_flat_terrain(tmp_path: Path) -> None:
    by_name = load_terrain("linoleum")
    assert isinstance(by_name, FlatTerrain) and by_name.soil == load_soil("linoleum")
    assert by_name.name == "flat linoleum"
    by_path = load_terrain(DATA / "soils" / "concrete.toml")
    assert isinstance(by_path, FlatTerrain) and by_path.soil.name == "concrete"


def test_user_terrain_files_resolve_relative_paths(tmp_path: Path, sand) -> None:
    (tmp_path / "soils").mkdir()
    (tmp_path / "soils" / "mine.toml").write_text(
        (DATA / "soils" / "concrete.toml").read_text().replace('"concrete"', '"mine"', 1))
    np.save(tmp_path / "z.npy", np.array([[0.0, 0.1, 0.2], [0.1, 0.2, 0.3]]))
    _write(tmp_path, "t.toml", 'type = "grid"\nheights = "z.npy"\nsoil = "soils/mine.toml"\n'
                               'x_m = [0.0, 1.0, 2.0]\ny_m = { start = 5.0, step = 0.5 }\n')
    grid = load_terrain(tmp_path / "t.toml", default_soil=sand)
    assert grid.name == "t" and grid.soils[0].name == "mine" and grid.default_soil is sand
    assert grid.height(1.0, 5.5) == pytest.approx(0.2, abs=1e-15)
    assert grid.height(0.5, 5.25) == pytest.approx(0.1, abs=1e-15)
    _write(tmp_path, "f.toml", 'type = "inclined"\nlongitudinal_slope_deg = 45\n')
    plane = load_terrain(str(tmp_path / "f.toml"), default_soil=sand)
    assert plane.soil is sand and plane.gradient(0.0, 0.0)[0] == pytest.approx(1.0)


# ---------------------------------------------------------------- bad input --------------
def _write(folder: Path, name: str, body: str) -> Path:
    """A terrain file ``folder/name`` with the schema header and ``body``."""
    path = folder / name
    path.write_text("schema_version = 1\n" + body if "schema_version" not in body else body,
                    encoding="utf-8")
    return path


GRID = ('type = "grid"\nheights = "h.csv"\nx_m = [0.0, 1.0, 2.0]\ny_m = [0.0, 1.0]\n'
        'soils = ["linoleum", "dry_sand_lll"]\n')
HEIGHTS = "0,0,0\n0,1,0\n"

BAD_INPUT = [
    # (id, TOML body, extra files {name: text}, key named in the message, expected fragment)
    ("NaN height", GRID, {"h.csv": "0,0,0\n0,nan,0\n"}, "heights", "must be finite"),
    ("wrong shape", GRID.replace("[0.0, 1.0, 2.0]", "[0.0, 1.0, 2.0, 3.0]"),
     {"h.csv": HEIGHTS}, "x_m", "'heights' has 3"),
    ("1-d heights", GRID, {"h.csv": "0,0,0\n"}, "heights", "2-d table"),
    ("ragged heights", GRID, {"h.csv": "0,0,0\n0,1\n"}, "heights", "not a numeric table"),
    ("non-increasing axis", GRID.replace("[0.0, 1.0, 2.0]", "[0.0, 2.0, 1.0]"),
     {"h.csv": HEIGHTS}, "x_m", "strictly increasing"),
    ("zero axis step", GRID.replace("y_m = [0.0, 1.0]", "y_m = { start = 0.0, step = 0.0 }"),
     {"h.csv": HEIGHTS}, "y_m", "strictly increasing"),
    ("axis count mismatch", GRID.replace("y_m = [0.0, 1.0]", "y_m = { start = 0, step = 1, "
                                         "count = 3 }"), {"h.csv": HEIGHTS}, "y_m", "has 3"),
    ("unknown axis key", GRID.replace("y_m = [0.0, 1.0]", "y_m = { start = 0, stp = 1 }"),
     {"h.csv": HEIGHTS}, "y_m.stp", "did you mean 'step'"),
    ("missing axis", GRID.replace("y_m = [0.0, 1.0]\n", ""), {"h.csv": HEIGHTS}, "y_m",
     "missing"),
    ("unknown type", 'type = "hill"\nsoil = "linoleum"\n', {}, "type", "allowed"),
    ("missing type", 'soil = "linoleum"\n', {}, "type", "missing"),
    ("missing soil", 'type = "flat"\n', {}, "soil", "missing"),
    ("unknown soil", 'type = "flat"\nsoil = "linolium"\n', {}, "soil", "did you mean 'linoleum'"),
    ("missing soil file", 'type = "flat"\nsoil = "no/such.toml"\n', {}, "soil", "cannot read"),
    ("unknown field", 'type = "step"\nsoil = "concrete"\nedge_x = 0.3\n', {}, "edge_x",
     "did you mean 'edge_x_m'"),
    ("field of another type", 'type = "inclined"\nsoil = "concrete"\nedge_x_m = 0.3\n', {},
     "edge_x_m", "type 'step'"),
    ("slope out of range", 'type = "inclined"\nsoil = "concrete"\nside_slope_deg = -95\n', {},
     "side_slope_deg", "in (-90, 90) deg"),
    ("negative sharpness", 'type = "step"\nsoil = "concrete"\nsharpness_per_m = -1.0\n', {},
     "sharpness_per_m", "in (0, 1e+15] 1/m"),
    ("height as text", 'type = "flat"\nsoil = "concrete"\nheight_m = "0"\n', {}, "height_m",
     "must be a number"),
    ("bad soil index", GRID + 'soil_index = "s.csv"\n', {"h.csv": HEIGHTS, "s.csv": "0,2\n"},
     "soil_index", "integers 0 .. 1"),
    ("fractional soil index", GRID + 'soil_index = "s.csv"\n',
     {"h.csv": HEIGHTS, "s.csv": "0,0.5\n"}, "soil_index", "integers"),
    ("soil index shape", GRID + 'soil_index = "s.csv"\n', {"h.csv": HEIGHTS, "s.csv": "0\n"},
     "soil_index", "one entry per cell"),
    ("soil index without soils", GRID.replace('soils = ["linoleum", "dry_sand_lll"]',
                                              'soil = "linoleum"') + 'soil_index = "s.csv"\n',
     {"h.csv": HEIGHTS, "s.csv": "0,0\n"}, "soil_index", "needs the list 'soils'"),
    ("soil and soils", GRID + 'soil = "linoleum"\n', {"h.csv": HEIGHTS}, "soils", "only one"),
    ("missing grid file", GRID, {}, "heights", "cannot read"),
    ("grid file type", GRID.replace("h.csv", "h.txt"), {"h.txt": HEIGHTS}, "heights",
     ".csv or .npy"),
    ("schema version", 'schema_version = 2\ntype = "flat"\nsoil = "linoleum"\n', {},
     "schema_version", "must be 1"),
    ("empty name", 'type = "flat"\nsoil = "linoleum"\nname = ""\n', {}, "name", "non-empty"),
]


@pytest.mark.parametrize("body, files, key, fragment", [case[1:] for case in BAD_INPUT],
                         ids=[case[0] for case in BAD_INPUT])
def test_bad_terrain_files(tmp_path: Path, body: str, files: dict, key: str,
                           fragment: str) -> None:
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    path = _write(tmp_path, "bad.toml", body)
    with pytest.raises(TerrainError) as info:
        load_terrain(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    assert f"key '{key}'" in message
    assert fragment in message


def test_pickled_npy_is_refused(tmp_path: Path) -> None:
    np.save(tmp_path / "h.npy", np.array([[0.0, {}], [0.0, 1.0]], dtype=object),
            allow_pickle=True)
    path = _write(tmp_path, "bad.toml", GRID.replace("h.csv", "h.npy"))
    with pytest.raises(TerrainError, match="key 'heights'.*allow_pickle"):
        load_terrain(path)


@pytest.mark.parametrize("spec, fragment", [
    ("no_such_terrain", "unknown terrain or soil"),
    ("step_0153_concret", "did you mean 'step_0153_concrete'"),
    ("missing/file.toml", "cannot read"),
])
def test_bad_spec(spec: str, fragment: str) -> None:
    with pytest.raises(TerrainError, match=fragment):
        load_terrain(spec)


def test_invalid_toml_and_bad_soil_file(tmp_path: Path) -> None:
    path = _write(tmp_path, "broken.toml", "type = \n")
    with pytest.raises(TerrainError, match="invalid TOML"):
        load_terrain(path)
    soil = tmp_path / "soil.toml"
    soil.write_text((DATA / "soils" / "concrete.toml").read_text().replace("n = 1.0", "n = -1"))
    with pytest.raises(TerrainError, match="key 'n'"):
        load_terrain(soil)
