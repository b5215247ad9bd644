"""Convergence studies: time step (halving) and belt element count (N = 40/80/160).

Run ``python bench/convergence.py --out DIR`` (:func:`run_convergence`); writes
``convergence.json`` and prints a table. Each case is a commanded step steer (V = 0.5 m/s, omega = 1 rad/s from t = 0 after
settling) on linoleum; steady values are means over the last 40 % of the run. The first case is
the default (N = 80, the default step h), then h/2, h/4, N = 40 and N = 160; changes are against
the first.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.simulation.solver import SolverSettings
from bunker_exudyn.simulation.study import Study, step_steer_inputs, straight_inputs


def steady(result, fraction: float = 0.4) -> dict:
    t = result["time_s"]
    m = t >= t[-1] - fraction * (t[-1] - t[0])
    return {"status": result.status, "wall_s": round(float(result.attributes["wall_time_s"]), 1),
            "speed_m_per_s": float(result["chassis/velocity_vehicle_m_per_s"][m, 0].mean()),
            "yaw_rate_rad_per_s": float(result["chassis/angular_velocity_rad_per_s"][m, 2].mean())}


def run_case(manoeuvre: str, n: int, step_s: float, duration_s: float) -> dict:
    p = load_vehicle()
    inputs = (straight_inputs(10.0, duration_s, start_s=0.0) if manoeuvre == "straight"
              else step_steer_inputs(0.5, 1.0, duration_s, start_s=0.0))
    study = Study(manoeuvre, p, FlatTerrain(load_soil("linoleum")), inputs, duration_s, n,
                  SolverSettings(step_s=step_s), settle_s=0.4, record_element_fields=False)
    out = steady(study.run())
    out.update({"manoeuvre": manoeuvre, "elements": n, "step_s": step_s, "duration_s": duration_s})
    return out


def run_convergence(out_dir: str | Path, duration_s: float = 2.5,
                    log: Callable[[str], None] | None = print) -> list[dict]:
    """Run the five cases for ``duration_s`` [s] each; write ``out_dir/convergence.json`` after
    every case (an interrupted study keeps what it finished); return the rows with the changes
    against the first case [%]."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    h = SolverSettings().step_s
    cases = [("step-steer", 80, h), ("step-steer", 80, h / 2), ("step-steer", 80, h / 4), ("step-steer", 40, h),
             ("step-steer", 160, h)]
    rows = []
    for manoeuvre, n, step in cases:
        row = run_case(manoeuvre, n, step, duration_s)
        rows.append(row)
        if log:
            log(json.dumps(row))
        (out / "convergence.json").write_text(json.dumps(rows, indent=2))
    ref = rows[0]
    for r in rows[1:]:
        for k in ("speed_m_per_s", "yaw_rate_rad_per_s"):
            r[f"{k}_change_vs_first_pct"] = 100.0 * (r[k] - ref[k]) / ref[k]
    (out / "convergence.json").write_text(json.dumps(rows, indent=2))
    return rows


def format_table(rows: list[dict]) -> str:
    """The rows of :func:`run_convergence` as a text table."""
    lines = [f"{'case':<12} {'N':>4} {'h [s]':>7} {'V [m/s]':>9} {'yaw [rad/s]':>11} {'dV %':>7} {'dyaw %':>7} "
             f"{'wall s':>7}"]
    for r in rows:
        lines.append(f"{r['manoeuvre']:<12} {r['elements']:>4} {r['step_s']:>7.0e} {r['speed_m_per_s']:>9.4f} "
                     f"{r['yaw_rate_rad_per_s']:>11.4f} {r.get('speed_m_per_s_change_vs_first_pct', 0):>7.2f} "
                     f"{r.get('yaw_rate_rad_per_s_change_vs_first_pct', 0):>7.2f} {r['wall_s']:>7.0f}")
    return "\n".join(lines)
