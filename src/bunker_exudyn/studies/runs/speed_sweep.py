"""Motion resistance and rut against speed on a soil, for both model profiles (issue 31).

``python bench/soil_speed_sweep.py --out DIR`` (:func:`run_speed_sweep`, about 25 min on 2
cores): straight driving, each case built as ``bunker-exudyn run straight --terrain SOIL
--sprocket-speed-rad-per-s W --duration 2.5 [--profile physical]`` builds it (the speeds are track
speeds: W = V / r with the model's rolling radius), with its steady part (the run summary's window).
Per case: forward speed and slip, drive power and drive force P / V, the soil's motion resistance
(the power the terrain mechanisms take, normal, shear, bulldozing and grouser traction, over V),
the terrain-normal loss, the deepest element soil sinkage (the rut under the track) and the
chassis height. Writes ``speed_sweep.json`` atomically and prints a table.
"""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from bunker_exudyn.io.safe_files import write_text_atomic
from bunker_exudyn.model.track_geometry import effective_rolling_radius, layout_track
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.studies.runs.registry import make_study, summarise

#: Track speeds of the sweep [m/s]; the model's rolling radius (summary ``model_rolling_radius_m``,
#: 0.085621 m at N = 80) turns them into sprocket speeds.
SPEEDS_M_PER_S = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5)
#: The terrain mechanisms of the energy account (the soil's share of the drive power).
SOIL_MECHANISMS = ("terrain_normal", "terrain_shear", "bulldozing", "grouser_traction")


def run_case(profile: str, speed_m_per_s: float, soil: str = "sandy_loam_paper", duration_s: float = 2.5) -> dict:
    """One case of the sweep (see the module docstring); a dict of its numbers (SI)."""
    options = replace(RunOptions(), profile=profile, terrain=soil, duration_s=duration_s)
    params = options.parameters().vehicle
    omega = speed_m_per_s / effective_rolling_radius(params, layout_track(params, options.elements))
    options = replace(options, sprocket_speed_rad_per_s=omega)
    study = make_study("straight", options)
    result = study.run()
    summary = summarise(study, result)
    energy = summary["energy_steady_window"]
    power = float(energy["mean_drive_power_W"]["total"])
    share = energy["dissipation_share"]
    v = float(summary["steady_forward_speed_m_per_s"])
    t = result["time_s"]
    w0, w1 = summary["steady_window_s"]
    window = (t >= w0) & (t <= w1)
    sinkage = np.maximum(result["track_left/element_soil_sinkage_m"], result["track_right/element_soil_sinkage_m"])
    return {"profile": profile, "track_speed_m_per_s": speed_m_per_s, "sprocket_rad_per_s": omega,
            "status": result.status, "speed_m_per_s": v, "slip": 1.0 - v / speed_m_per_s,
            "drive_power_W": power, "drive_force_N": power / v,
            "soil_resistance_N": sum(share[m] for m in SOIL_MECHANISMS) * power / v,
            "terrain_normal_W": share["terrain_normal"] * power,
            "deepest_soil_sinkage_m": float(np.nanmax(sinkage[window])),
            "chassis_height_m": float(result["chassis/position_m"][window, 2].mean()),
            "wall_s": float(result.attributes["wall_time_s"])}


def run_speed_sweep(out_dir: str | Path, profiles: tuple[str, ...] = ("authors", "physical"),
                    speeds_m_per_s: tuple[float, ...] = SPEEDS_M_PER_S, soil: str = "sandy_loam_paper",
                    log: Callable[[str], None] = lambda line: None) -> list[dict]:
    """All cases; ``speed_sweep.json`` in ``out_dir`` (rewritten after every case)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for profile in profiles:
        for v in speeds_m_per_s:
            rows.append(run_case(profile, v, soil))
            log(format_table(rows[-1:]).splitlines()[-1])
            write_text_atomic(out / "speed_sweep.json", json.dumps(rows, indent=1))
    return rows


def format_table(rows: list[dict]) -> str:
    """The sweep as a markdown table."""
    lines = ["| profile | track speed [m/s] | V [m/s] | slip | drive power [W] | drive force P/V [N] | soil resistance "
             "[N] | terrain normal [W] | deepest soil sinkage [mm] | chassis height [mm] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['profile']} | {r['track_speed_m_per_s']:.2f} | {r['speed_m_per_s']:.4f} | {r['slip']:.3f} | "
                     f"{r['drive_power_W']:.1f} | {r['drive_force_N']:.1f} | {r['soil_resistance_N']:.1f} | "
                     f"{r['terrain_normal_W']:.1f} | {1e3 * r['deepest_soil_sinkage_m']:.2f} | "
                     f"{1e3 * r['chassis_height_m']:.2f} |")
    return "\n".join(lines)
