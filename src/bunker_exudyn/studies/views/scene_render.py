"""A rendered 3-D animation of a run: the scene of :mod:`bunker_exudyn.studies.views.scene` drawn off
screen by VTK (the ``vtk`` extra: ``pip install 'bunker-exudyn[vtk]'``; its wheels render through
EGL or OSMesa without a display) and written as a GIF.

The camera follows the vehicle from behind its left side (:data:`CAMERA_OFFSET_M` in the heading
frame). The belt elements and grousers are coloured by their mean ground pressure (viridis, 0 to
the 99th percentile of the frames), the wheels grey, the chassis box orange, the terrain sand with
its ruts darker. Without VTK, or where VTK finds no off-screen OpenGL, the functions raise
:class:`~bunker_exudyn.studies.views.animation.AnimationError` with the one line that says so.
"""
from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.io.safe_files import atomic_target
from bunker_exudyn.io.vtk_xml import Mesh
from bunker_exudyn.physics.kinematics import rotation_from_rpy
from bunker_exudyn.studies.views import scene
from bunker_exudyn.studies.views.animation import AnimationError, frame_indices

#: Camera position relative to the chassis centre in its heading frame (x forward, y left, z up). [m]
CAMERA_OFFSET_M = np.array([-1.9, 1.7, 1.1])
#: Colours (RGB 0-255) of the parts that are not coloured by pressure. [-]
WHEEL_RGB, CHASSIS_RGB, SAND_RGB, RUT_RGB = (150, 150, 150), (235, 140, 40), (214, 190, 140), (120, 95, 60)
#: Share of ambient light on every surface (the rest diffuse, from the camera's headlight). [-]
AMBIENT = 0.45
VTK_EXTRA = "pip install 'bunker-exudyn[vtk]'"


def _vtk():
    """The VTK modules the renderer uses, or :class:`AnimationError` naming the extra."""
    try:
        from vtkmodules.util import numpy_support
        from vtkmodules.vtkCommonCore import vtkPoints
        from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
        from vtkmodules.vtkRenderingCore import (vtkActor, vtkPolyDataMapper, vtkRenderer, vtkRenderWindow,
                                                 vtkTextActor, vtkWindowToImageFilter)
        for backend in ("vtkmodules.vtkRenderingOpenGL2", "vtkmodules.vtkRenderingFreeType"):
            importlib.import_module(backend)  # registers the OpenGL back end and the text renderer
    except ImportError as exc:
        raise AnimationError(f"the 3-D animation needs VTK ({VTK_EXTRA}): {exc}") from None
    return {"numpy_support": numpy_support, "vtkPoints": vtkPoints, "vtkCellArray": vtkCellArray,
            "vtkPolyData": vtkPolyData, "vtkActor": vtkActor, "vtkPolyDataMapper": vtkPolyDataMapper,
            "vtkRenderer": vtkRenderer, "vtkRenderWindow": vtkRenderWindow, "vtkTextActor": vtkTextActor,
            "vtkWindowToImageFilter": vtkWindowToImageFilter}


def _polydata(vtk: dict, mesh: Mesh, colours: np.ndarray):
    """A vtkPolyData of ``mesh`` with per-cell (polygons) or per-point RGB ``colours``."""
    ns = vtk["numpy_support"]
    points = vtk["vtkPoints"]()
    points.SetData(ns.numpy_to_vtk(np.ascontiguousarray(mesh.points, dtype=np.float64), deep=True))
    cells = vtk["vtkCellArray"]()
    offsets = np.concatenate([[0], mesh.offsets]).astype(np.int64)
    cells.SetData(ns.numpy_to_vtkIdTypeArray(offsets, deep=True),
                  ns.numpy_to_vtkIdTypeArray(np.asarray(mesh.connectivity, np.int64), deep=True))
    data = vtk["vtkPolyData"]()
    data.SetPoints(points)
    data.SetPolys(cells)
    rgb = ns.numpy_to_vtk(np.ascontiguousarray(colours, dtype=np.uint8), deep=True)
    rgb.SetName("rgb")
    (data.GetCellData() if len(colours) == mesh.n_cells else data.GetPointData()).SetScalars(rgb)
    return data


def vehicle_colours(mesh: Mesh, pressure_max_Pa: float) -> np.ndarray:
    """RGB per cell of a vehicle mesh: belt and grousers by pressure (viridis), wheels, chassis."""
    from matplotlib import colormaps
    part = mesh.cell_data["part"]
    share = np.clip(mesh.cell_data["pressure_Pa"] / max(pressure_max_Pa, 1.0), 0.0, 1.0)
    rgb = (255 * colormaps["viridis"](share)[:, :3]).astype(np.uint8)
    rgb[part == scene.PART_WHEEL] = WHEEL_RGB
    rgb[part == scene.PART_CHASSIS] = CHASSIS_RGB
    return rgb


def terrain_colours(mesh: Mesh) -> np.ndarray:
    """RGB per point of a terrain mesh: sand, blending to dark at the deepest rut."""
    rut = mesh.point_data["rut_depth_m"]
    share = np.clip(rut / max(float(rut.max(initial=0.0)), 1e-6), 0.0, 1.0)[:, None]
    return ((1.0 - share) * np.array(SAND_RGB) + share * np.array(RUT_RGB)).astype(np.uint8)


def render_scene_animation(result: Result, out_path: str | Path, params, terrain=None, fps: float = 20.0,
                           speed: float = 1.0, max_frames: int = 600, size: tuple[int, int] = (800, 450)) -> Path:
    """Render the 3-D scene of ``result`` frame by frame and write it as a GIF; returns the path.

    Raises :class:`AnimationError` (no VTK, no off-screen OpenGL, not a .gif) or
    :class:`~bunker_exudyn.studies.views.scene.SceneError` (a result without the element poses).
    """
    from PIL import Image
    out = Path(out_path)
    if out.suffix.lower() != ".gif":
        raise AnimationError(f"{out}: the 3-D animation is written as .gif")
    vtk = _vtk()
    scene.check_channels(result)
    t = np.asarray(result["time_s"], float)
    frames = frame_indices(t, fps, speed, max_frames)
    shape = scene.VehicleShape.of(params, int(np.shape(result["track_left/element_position_m"])[1]))
    ground = scene.terrain_states(result, terrain)
    pressures = np.concatenate([np.ravel(np.nan_to_num(result[f"track_{side}/element_pressure_Pa"][frames]))
                                for side in ("right", "left") if f"track_{side}/element_pressure_Pa" in result.channels]
                               or [np.zeros(1)])
    pressure_max = float(np.percentile(pressures, 99))

    renderer, window = vtk["vtkRenderer"](), vtk["vtkRenderWindow"]()
    window.SetOffScreenRendering(1)
    window.SetSize(*size)
    window.AddRenderer(renderer)
    renderer.SetBackground(0.85, 0.9, 0.97)
    vehicle_mapper, terrain_mapper = vtk["vtkPolyDataMapper"](), vtk["vtkPolyDataMapper"]()
    for mapper in (vehicle_mapper, terrain_mapper):
        mapper.SetColorModeToDirectScalars()
        actor = vtk["vtkActor"]()
        actor.SetMapper(mapper)
        actor.GetProperty().SetAmbient(AMBIENT)  # the ground seen at a grazing angle stays its colour
        actor.GetProperty().SetDiffuse(1.0 - AMBIENT)
        renderer.AddActor(actor)
    label = vtk["vtkTextActor"]()
    label.GetTextProperty().SetFontSize(18)
    label.GetTextProperty().SetColor(0.1, 0.1, 0.1)
    label.SetDisplayPosition(10, size[1] - 30)
    renderer.AddViewProp(label)
    grab = vtk["vtkWindowToImageFilter"]()
    grab.SetInput(window)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    camera = renderer.GetActiveCamera()
    images, shown_state = [], None
    title = f"{result.attributes.get('study', 'run')} on {result.attributes.get('terrain', '?')}"
    for i in frames:
        vehicle = scene.vehicle_mesh(result, shape, i)
        vehicle_mapper.SetInputData(_polydata(vtk, vehicle, vehicle_colours(vehicle, pressure_max)))
        state = ground.state_at(t[i])
        if state != shown_state:
            surface = ground.mesh(state)
            terrain_mapper.SetInputData(_polydata(vtk, surface, terrain_colours(surface)))
            shown_state = state
        com = np.asarray(result["chassis/position_m"][i], float)
        yaw = float(result["chassis/rpy_rad"][i][2])
        camera.SetFocalPoint(*com)
        camera.SetPosition(*(com + rotation_from_rpy(np.array([0.0, 0.0, yaw])) @ CAMERA_OFFSET_M))
        camera.SetViewUp(0.0, 0.0, 1.0)
        renderer.ResetCameraClippingRange()
        label.SetInput(f"{title}   t = {t[i]:6.2f} s   (belt coloured by ground pressure, 0-{pressure_max / 1e3:.0f} kPa)")
        try:
            window.Render()
        except Exception as exc:  # noqa: BLE001 (VTK raises its own types where GL is missing)
            raise AnimationError(f"VTK found no off-screen OpenGL here ({exc}); use the 2-D animation") from None
        grab.Modified()
        grab.Update()
        image = grab.GetOutput()
        width, height, _ = image.GetDimensions()
        pixels = vtk["numpy_support"].vtk_to_numpy(image.GetPointData().GetScalars()).reshape(height, width, -1)
        images.append(Image.fromarray(np.ascontiguousarray(pixels[::-1, :, :3])))
    window.Finalize()
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_target(out) as temporary:
        images[0].save(temporary, format="GIF", save_all=True, append_images=images[1:],
                       duration=max(1, round(1000.0 / fps)), loop=0)
    return out
