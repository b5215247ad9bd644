"""Three run directories for report tests, written without simulating: a validation study
compared with measurements, a step steer on soil with a summary of today's format, and a run
written before issue 35 (per-side values as unlabelled ``[right, left]`` lists)."""
from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from bunker_exudyn.io.results import Result  # noqa: E402

#: The summaries of the three runs (folder name -> summary). [-]
SUMMARIES = {
    "fig15": {"study": "fig15", "status": "completed", "simulated_s": 39.0, "steady_forward_speed_m_per_s": 0.50365,
              "no_slip_forward_speed_m_per_s": 0.49681, "steady_yaw_rate_rad_per_s": 0.92612,
              "no_slip_yaw_rate_rad_per_s": 1.21159,
              "energy_steady_window": {"cost_of_transport": 0.29213, "energy_per_metre_J_per_m": 515.9,
                                       "mean_drive_power_W": [304.12, -44.4], "peak_drive_power_W": [458.0, 59.9],
                                       "dissipation_share": {"terrain_shear": 0.88, "belt_bushings": 0.0516,
                                                             "bulldozing": 4e-6},
                                       "balance_residual_fraction": 0.000436}},
    "step-steer": {"study": "step-steer", "status": "completed", "simulated_s": 2.0,
                   "steady_forward_speed_m_per_s": 0.38542, "no_slip_forward_speed_m_per_s": 0.46897,
                   "steady_yaw_rate_rad_per_s": 0.64253, "no_slip_yaw_rate_rad_per_s": 1.14369,
                   "locomotion": {"slip": {"right": 0.28637, "left": -0.42901}, "lateral_drift_m": 0.018545,
                                  "heading_change_deg": 15.533, "chassis_height_change_m": -0.0031,
                                  "deepest_grouser_tip_sinkage_m": 0.0166, "rut_depth_m": None},
                   "energy_steady_window": {"cost_of_transport": 0.68547, "energy_per_metre_J_per_m": 1210.0,
                                            "mean_drive_power_W": {"right": 491.03, "left": -21.109,
                                                                   "total": 469.921},
                                            "peak_drive_power_W": {"right": 969.58, "left": 84.368, "total": 990.1},
                                            "mean_drive_torque_N_m": {"right": 52.068, "left": -12.705},
                                            "dissipation_share": {"terrain_shear": 0.69, "roller_belt": 0.154,
                                                                  "belt_bushings": 0.156},
                                            "balance_residual_fraction": 0.012982},
                   "warnings": ["the steady window starts before the command's last change"]},
    "pivot-turn": {"study": "pivot-turn", "status": "diverged at t = 1.2 s", "simulated_s": 1.2},
}
TERRAINS = {"fig15": "flat linoleum", "step-steer": "flat sandy_loam_paper", "pivot-turn": "flat sandy_loam_paper"}


def write_runs(folder: Path) -> list[Path]:
    """The three run directories under ``folder``, each with result.h5 and one or two PNGs; fig15
    with a metrics.json of two signals (one in good agreement)."""
    dirs = []
    t = np.linspace(0.0, 1.0, 11)
    for i, (name, summary) in enumerate(SUMMARIES.items()):
        d = folder / f"run_{i}_{name}"
        channels = {"time_s": t, "chassis/position_m": np.column_stack([t, 0 * t, 0.3 + 0 * t])}
        attrs = {"study": name, "description": f"synthetic {name}", "status": summary["status"],
                 "model_profile": "physical" if i else "authors", "terrain": TERRAINS[name], "wall_time_s": 12.5,
                 "elements_per_track": 80, "solver_settings": {"step_s": 0.002}, "git_commit": "abc123",
                 "summary": summary}
        Result(channels, attrs).to_hdf5(d / "result.h5")
        for figure in ("manoeuvre", "drive_slip_sinkage")[: 1 + (i == 1)]:
            fig, ax = plt.subplots(figsize=(3, 2))
            ax.plot(t, t ** 2)
            ax.set_title(f"{name} {figure}")
            fig.savefig(d / f"{figure}.png", dpi=50)
            plt.close(fig)
        if name == "fig15":
            (d / "metrics.json").write_text(json.dumps({"reference_file": "fig15.csv", "signals": [
                {"signal": "yaw", "unit": "rad", "tic": 0.05, "paper_tic": 0.004},
                {"signal": "vx", "unit": "m_per_s", "tic": 0.45}]}))
        dirs.append(d)
    return dirs
