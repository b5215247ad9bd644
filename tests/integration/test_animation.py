"""``bunker-exudyn animate``: a short straight run (N = 40, 0.3 s at 10 rad/s)
rendered to a GIF whose frames change as the vehicle moves; the wheel positions it draws are
recorded in the result."""
from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from bunker_exudyn.cli import main
from bunker_exudyn.simulation.study import Study, straight_inputs
from bunker_exudyn.studies.runs.registry import summarise, write_outputs
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain


@pytest.fixture(scope="module")
def saved(params, tmp_path_factory):
    study = Study("straight", params, FlatTerrain(load_soil("linoleum")), straight_inputs(10.0, 0.3, start_s=0.0),
                  duration_s=0.3, elements_per_track=40, settle_s=0.1)
    result = study.run()
    out = tmp_path_factory.mktemp("run")
    write_outputs(study, result, summarise(study, result), out)
    return result, out / "result.h5"


def test_wheel_positions_are_recorded(saved):
    result, _ = saved
    for side in ("left", "right"):
        wheels = result[f"track_{side}/wheel_position_m"]
        assert wheels.shape == (len(result["time_s"]), 8, 3)
    # the sprocket moves forward with the chassis (vehicle x = world x here)
    forward = result["track_left/wheel_position_m"][-1, 0, 0] - result["track_left/wheel_position_m"][0, 0, 0]
    assert forward == pytest.approx(result["chassis/position_m"][-1, 0] - result["chassis/position_m"][0, 0], abs=2e-3)


def test_animation_frames_change(saved, tmp_path):
    _, path = saved
    gif = tmp_path / "run.gif"
    assert main(["animate", str(path), "--out", str(gif), "--fps", "10", "--speed", "0.5", "--max-frames", "6"]) == 0
    image = Image.open(gif)
    assert image.n_frames >= 4
    frames = []
    for k in (0, image.n_frames - 1):
        image.seek(k)
        frames.append(np.asarray(image.convert("RGB"), dtype=float))
    assert np.abs(frames[0] - frames[1]).mean() > 0.1  # the vehicle and its path moved


def test_animation_refuses_what_it_cannot_write(saved, tmp_path, capsys):
    _, path = saved
    assert main(["animate", str(path), "--out", str(tmp_path / "run.avi")]) == 2
    assert "gif or .mp4" in capsys.readouterr().err


def test_every_written_channel_is_documented(saved):
    """docs/results.md is tested against the writer: every channel of a study run with element
    fields (and the stepping API's commands, listed there too) is named on the page."""
    import re
    from pathlib import Path
    page = (Path(__file__).resolve().parents[2] / "docs" / "results.md").read_text()
    result, _ = saved
    missing = []
    for name in result.channels:
        if name.startswith("energy/dissipated_"):
            ok = "dissipated_<mechanism>_J" in page and name[len("energy/dissipated_"):-2] in page
        elif re.match(r"track_(left|right)/", name):
            ok = name.split("/", 1)[1] in page
        else:
            generic = re.sub(r"(?<=[/_])(left|right)(?=[/_])", "{right,left}", name)
            ok = name in page or generic in page or re.sub(r"^(left|right)/", "{left,right}/", name) in page
        if not ok:
            missing.append(name)
    assert not missing, missing
