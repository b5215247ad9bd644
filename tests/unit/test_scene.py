"""The 3-D scene (issue 35): ``export --vtk`` writes the belt elements with their grousers, the
wheels, the chassis, the contact points and the terrain with its ruts as one ParaView series, read
back here with VTK's own reader; the rendered 3-D animation where VTK can render off screen."""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from bunker_exudyn.cli import main
from bunker_exudyn.io.results import Result
from bunker_exudyn.model.track_geometry import WHEEL_NAMES
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.physics.belt import grouser_layout
from bunker_exudyn.studies.views import scene

vtk_xml = pytest.importorskip("vtkmodules.vtkIOXML", reason="VTK is not installed (pip install '.[test]')")
numpy_support = pytest.importorskip("vtkmodules.util.numpy_support")

N_ELEMENTS, N_SAMPLES = 80, 5
PARAMS = load_vehicle()


def _quaternion_about_y(angle_rad: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(angle_rad / 2), 0 * angle_rad, np.sin(angle_rad / 2), 0 * angle_rad], axis=-1)


def _result(memory: bool = False) -> Result:
    """A run written without simulating: elements on a straight row (element k tilted by k mrad
    about y), the vehicle driving 0.1 m per sample along x, yawed by 0.3 rad at the end."""
    t = np.linspace(0.0, 0.4, N_SAMPLES)
    le = PARAMS.belt.length_m / N_ELEMENTS
    channels = {"time_s": t, "chassis/position_m": np.column_stack([t / 4, 0 * t, 0.2 + 0 * t]),
                "chassis/rpy_rad": np.column_stack([0 * t, 0 * t, 0.75 * t]),
                "chassis/velocity_vehicle_m_per_s": np.column_stack([0.25 + 0 * t, 0 * t, 0 * t]),
                "chassis/angular_velocity_rad_per_s": np.column_stack([0 * t, 0 * t, 0.75 + 0 * t]),
                "inputs/sprocket_speed_right_rad_per_s": 3 + 0 * t, "inputs/sprocket_speed_left_rad_per_s": 3 + 0 * t}
    for y, side in ((-0.287, "right"), (0.287, "left")):
        x = (np.arange(N_ELEMENTS) - N_ELEMENTS / 2) * le
        pos = np.stack([np.column_stack([x + s, np.full(N_ELEMENTS, y), np.full(N_ELEMENTS, 0.0125)])
                        for s in t / 4])
        channels[f"track_{side}/element_position_m"] = pos
        channels[f"track_{side}/element_quaternion_1"] = np.broadcast_to(
            _quaternion_about_y(1e-3 * np.arange(N_ELEMENTS)), (N_SAMPLES, N_ELEMENTS, 4)).copy()
        channels[f"track_{side}/element_pressure_Pa"] = np.full((N_SAMPLES, N_ELEMENTS), 2e4)
        channels[f"track_{side}/wheel_position_m"] = np.stack(
            [np.column_stack([np.linspace(-0.4, 0.4, 8) + s, np.full(8, y), np.full(8, 0.1)]) for s in t / 4])
        channels[f"track_{side}/point_position_m"] = pos[:, :, None, :] + np.array([0.0, 0.0, -0.0125])
        channels[f"track_{side}/point_pressure_Pa"] = np.full((N_SAMPLES, N_ELEMENTS, 1), 2e4)
    if memory:  # a rut 5 mm deep on a 1 cm grid, half of it by the snapshot at 0.2 s
        gx = np.arange(-0.5, 0.6, 0.01)
        gy = np.arange(-0.35, 0.36, 0.01)
        rut = np.where(np.abs(np.abs(gy)[:, None] - 0.287) < 0.08, 0.005, 0.0) * np.ones(len(gx))
        for group, depth in (("terrain/snapshot_0", 0.5), ("terrain", 1.0)):
            channels.update({f"{group}/x_m": gx, f"{group}/y_m": gy, f"{group}/permanent_sinkage_m": depth * rut,
                             f"{group}/max_soil_sinkage_m": 2 * rut, f"{group}/passes": (rut > 0) * 1.0,
                             f"{group}/peak_pressure_per_pass_Pa": np.zeros((8,) + rut.shape)})
        channels["terrain/snapshot_time_s"] = np.array([0.2])
    return Result(channels, {"study": "synthetic", "terrain": "flat_linoleum"})


def _read(path):
    reader = vtk_xml.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    return reader.GetOutput()


def _cells(data, name):
    return numpy_support.vtk_to_numpy(data.GetCellData().GetArray(name))


def test_scene_reads_back_with_vtk_at_every_step(tmp_path):
    result = _result()
    pvd = scene.export_vtk_scene(result, tmp_path, PARAMS, load_terrain("flat_linoleum"), every=2)
    entries = ET.parse(pvd).getroot().findall("./Collection/DataSet")
    times = sorted({float(e.get("timestep")) for e in entries})
    assert times == pytest.approx(result["time_s"][::2])
    grousers = sum(s.has_grouser for s in grouser_layout(PARAMS.belt, N_ELEMENTS))
    for time in times:  # one series: every step has its vehicle, contact points and terrain
        parts = {int(e.get("part")): tmp_path / e.get("file") for e in entries if float(e.get("timestep")) == time}
        assert sorted(parts) == [0, 1, 2]
        vehicle = _read(parts[0])
        part = _cells(vehicle, "part").astype(int)
        counts = np.bincount(part, minlength=4)
        assert counts[scene.PART_ELEMENT] == 2 * N_ELEMENTS * 6  # a box per element, 6 faces
        assert counts[scene.PART_GROUSER] == 2 * grousers * 6
        assert counts[scene.PART_WHEEL] == 2 * len(WHEEL_NAMES) * (scene.WHEEL_FACETS + 2)
        assert counts[scene.PART_CHASSIS] == 6
        assert _cells(vehicle, "pressure_Pa")[part == scene.PART_ELEMENT] == pytest.approx(2e4)
        points = _read(parts[1])
        assert points.GetNumberOfPoints() == 2 * N_ELEMENTS and points.GetNumberOfVerts() == 2 * N_ELEMENTS
        terrain = _read(parts[2])
        assert terrain.GetNumberOfPolys() > 1000
        bounds = terrain.GetBounds()  # the path plus the margin, at the floor's height
        assert bounds[0] <= -scene.TERRAIN_MARGIN_M + 1e-6 and bounds[1] >= 0.1 + scene.TERRAIN_MARGIN_M - 0.03
        assert bounds[4] == pytest.approx(0.0, abs=1e-9) and bounds[5] == pytest.approx(0.0, abs=1e-9)


def test_scene_geometry_is_the_vehicle(tmp_path):
    """Element k's box: its centre at the recorded position, its edges l_e x w_e x h along its
    rotated axes; each wheel a cylinder of its radius about the chassis' lateral axis."""
    result = _result()
    shape = scene.VehicleShape.of(PARAMS, N_ELEMENTS)
    mesh = scene.vehicle_mesh(result, shape, N_SAMPLES - 1)
    part, element, side = (mesh.cell_data[k] for k in ("part", "element", "side"))
    begins = np.concatenate([[0], mesh.offsets[:-1]])

    def cell_points(cells):
        return mesh.points[np.unique(np.concatenate([mesh.connectivity[begins[c]:mesh.offsets[c]] for c in cells]))]

    belt = PARAMS.belt
    k = 7  # right side, element 7
    corners = cell_points(np.nonzero((part == scene.PART_ELEMENT) & (element == k) & (side == 0))[0])
    assert len(corners) == 8
    assert corners.mean(axis=0) == pytest.approx(result["track_right/element_position_m"][-1, k], abs=1e-12)
    centred = corners - corners.mean(axis=0)
    a = 1e-3 * k  # the element's tilt about y
    along, across, normal = np.array([math.cos(a), 0, -math.sin(a)]), np.array([0, 1.0, 0]), np.array(
        [math.sin(a), 0, math.cos(a)])
    for axis, size in ((along, belt.length_m / N_ELEMENTS), (across, belt.width_m), (normal, belt.thickness_m)):
        assert np.ptp(centred @ axis) == pytest.approx(size, rel=1e-12)
    # a road wheel: every rim point at its radius from the axis through the centre
    wheel = len(WHEEL_NAMES) - 1
    wheel_cells = np.nonzero((part == scene.PART_WHEEL) & (side == 0) & (element == wheel))[0]
    assert len(wheel_cells) == scene.WHEEL_FACETS + 2
    rim = cell_points(wheel_cells)
    assert len(rim) == 2 * scene.WHEEL_FACETS
    centre = result["track_right/wheel_position_m"][-1, wheel]
    yaw = result["chassis/rpy_rad"][-1, 2]
    lateral = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    offset = rim - centre
    radial = offset - np.outer(offset @ lateral, lateral)
    assert np.linalg.norm(radial, axis=1) == pytest.approx(PARAMS.wheels.road_wheel.radius_m, rel=1e-12)
    assert np.ptp(offset @ lateral) == pytest.approx(PARAMS.wheels.road_wheel.width_m, rel=1e-12)


def test_the_rut_grows_through_the_series(tmp_path):
    pvd = scene.export_vtk_scene(_result(memory=True), tmp_path, PARAMS, None, every=1)
    entries = [e for e in ET.parse(pvd).getroot().findall("./Collection/DataSet") if e.get("part") == "2"]
    files = [e.get("file") for e in entries]
    assert files == ["terrain_00.vtp", "terrain_00.vtp", "terrain_01.vtp", "terrain_01.vtp", "terrain_02.vtp"]
    deepest = []
    for name in ("terrain_00.vtp", "terrain_01.vtp", "terrain_02.vtp"):
        data = _read(tmp_path / name)
        deepest.append(float(numpy_support.vtk_to_numpy(data.GetPointData().GetArray("rut_depth_m")).max()))
        assert data.GetBounds()[4] == pytest.approx(-deepest[-1], abs=1e-7)  # the surface is the rut
    assert deepest == pytest.approx([0.0, 0.0025, 0.005], abs=1e-7)


def test_cli_exports_the_scene_and_refuses_a_result_without_poses(tmp_path, capsys):
    path = _result().to_hdf5(tmp_path / "run" / "result.h5")
    assert main(["export", str(path), "--vtk", str(tmp_path / "vtk"), "--every", "2"]) == 0
    assert '"frames": 3' in capsys.readouterr().out
    bare = Result({k: v for k, v in _result().channels.items() if "element_quaternion" not in k})
    path = bare.to_hdf5(tmp_path / "old" / "result.h5")
    assert main(["export", str(path), "--vtk", str(tmp_path / "vtk2")]) == 2
    err = capsys.readouterr().err.strip()
    assert "no channel track_left/element_quaternion_1" in err and "\n" not in err
    assert main(["animate", str(path), "--out", str(tmp_path / "a.gif"), "--view", "3d"]) == 2
    assert "element_quaternion_1" in capsys.readouterr().err


def test_rendered_3d_animation(tmp_path):
    """Where VTK renders off screen (EGL or OSMesa; the vtk wheels carry both), a GIF of the
    scene; frames differ as the vehicle turns."""
    from PIL import Image, ImageChops
    from bunker_exudyn.studies.views.animation import AnimationError
    from bunker_exudyn.studies.views.scene_render import render_scene_animation
    out = tmp_path / "scene.gif"
    try:
        render_scene_animation(_result(memory=True), out, PARAMS, None, fps=10.0, speed=0.2, max_frames=3,
                               size=(320, 180))
    except AnimationError as exc:
        if "no off-screen OpenGL" in str(exc):
            pytest.skip(str(exc))
        raise
    with Image.open(out) as gif:
        assert gif.n_frames == 3 and gif.size == (320, 180)
        first = gif.convert("RGB")
        gif.seek(2)
        last = gif.convert("RGB")
    assert ImageChops.difference(first, last).getbbox() is not None
    assert len(np.unique(np.asarray(first).reshape(-1, 3), axis=0)) > 20  # a drawn scene, not a blank window
