"""Convergence studies: time step (halving) and belt element count.

Run ``python bench/convergence.py --out DIR`` (:func:`run_convergence`); writes
``convergence.json`` and prints a table. Each case is a commanded step steer (V = 0.5 m/s, omega = 1 rad/s from t = 0 after
settling) on linoleum or straight driving at 10 rad/s; steady values are means over the last
40 % of the run, with the drive power and the power each mechanism takes over the same window
(the energy account). The default set: N = 80 at the default step h, then h/2, h/4, N = 40 and
N = 160 (authors' profile); ``--set elements`` (issue 29): N = 76, 114 and 152 (multiples of the
38 grousers) for both profiles plus 80 and 160 for the authors'; ``--set physical``: the
physical profile's part of it. Changes are against the first
case of the same profile and manoeuvre.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

import numpy as np

from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain
from bunker_exudyn.params.profiles import DEFAULT_PROFILE, load_profile
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.physics.belt import BUSHING_TERMS
from bunker_exudyn.simulation.energy import MECHANISMS
from bunker_exudyn.simulation.solver import SolverSettings
from bunker_exudyn.simulation.study import Study, step_steer_inputs, straight_inputs
from bunker_exudyn.io.safe_files import write_text_atomic


def steady(result, fraction: float = 0.4) -> dict:
    """Means over the last ``fraction`` of the run: speed [m/s], yaw rate [rad/s], drive power of
    both sprockets [W], the power each mechanism dissipates [W] and the energy balance's
    residual as a fraction of the drive work [-] (the last three if the run kept the account)."""
    t = result["time_s"]
    m = t >= t[-1] - fraction * (t[-1] - t[0])
    out = {"status": result.status, "wall_s": round(float(result.attributes["wall_time_s"]), 1),
           "cpu_s": round(float(result.attributes["cpu_time_s"]), 1),
           "speed_m_per_s": float(result["chassis/velocity_vehicle_m_per_s"][m, 0].mean()),
           "yaw_rate_rad_per_s": float(result["chassis/angular_velocity_rad_per_s"][m, 2].mean())}
    if "energy/drive_work_J" in result.channels and m.sum() >= 2:
        span = float(t[m][-1] - t[m][0])
        work = result["energy/drive_work_J"][m]
        drive = float(work[-1].sum() - work[0].sum())
        out["drive_power_W"] = drive / span
        out["dissipated_W"] = {name: float(result[f"energy/dissipated_{name}_J"][m][-1]
                                           - result[f"energy/dissipated_{name}_J"][m][0]) / span
                               for name in MECHANISMS}
        if "energy/dissipated_belt_hysteresis_J" in result.channels:
            out["belt_bushings_W"] = bushing_split_W(result, m, span)
        residual = result["energy/balance_residual_J"][m]
        out["balance_residual_fraction"] = float(residual[-1] - residual[0]) / drive if drive else float("nan")
    return out


def bushing_split_W(result, mask, span_s: float) -> dict:
    """The bushings' loss over the samples ``mask`` (``span_s`` [s] long) split by term [W]:
    the viscous damping of each of :data:`~bunker_exudyn.physics.belt.BUSHING_TERMS`
    (``energy/dissipated_belt_bushings_viscous_J``), ``hysteresis`` (the branches' loss,
    ``energy/dissipated_belt_hysteresis_J``), ``bending`` = hysteresis + the wrapping bending's
    viscous part (the loss issue 29 bounds), ``other_terms`` the viscous loss of the five others
    and ``books_error``, what ``belt_bushings`` holds beyond them (the quadrature's error on the
    stiff elastic terms)."""
    def rate(name: str) -> np.ndarray:
        data = result[name][mask]
        return (data[-1] - data[0]) / span_s
    viscous = rate("energy/dissipated_belt_bushings_viscous_J")
    terms = {name: float(viscous[c]) for c, name in enumerate(BUSHING_TERMS)}
    terms["hysteresis"] = float(rate("energy/dissipated_belt_hysteresis_J"))
    terms["bending"] = terms["hysteresis"] + terms["wrap_bending"]
    terms["other_terms"] = sum(terms[name] for name in BUSHING_TERMS if name != "wrap_bending")
    terms["books_error"] = float(rate("energy/dissipated_belt_bushings_J")) - terms["bending"] - terms["other_terms"]
    return terms


def run_case(manoeuvre: str, n: int, step_s: float | None, duration_s: float, profile: str = DEFAULT_PROFILE) -> dict:
    """One case: ``manoeuvre`` (``step-steer`` or ``straight``) on linoleum with ``n`` elements
    per track, step ``step_s`` [s] (None: the profile's default) for ``duration_s`` [s] after
    0.4 s of settling, model profile ``profile``; :func:`steady` of it."""
    p = load_vehicle().with_profile(profile)
    inputs = (straight_inputs(10.0, duration_s, start_s=0.0) if manoeuvre == "straight"
              else step_steer_inputs(0.5, 1.0, duration_s, start_s=0.0))
    solver = SolverSettings(**load_profile(profile).solver)
    if step_s is not None:
        solver = SolverSettings(**{**load_profile(profile).solver, "step_s": step_s})
    study = Study(manoeuvre, p, FlatTerrain(load_soil("linoleum")), inputs, duration_s, n,
                  solver, settle_s=0.4, record_element_fields=False)
    out = steady(study.run())
    out.update({"manoeuvre": manoeuvre, "profile": profile, "elements": n, "step_s": solver.step_s,
                "duration_s": duration_s})
    return out


#: The case sets of :func:`run_convergence`: (manoeuvre, elements, step [s] or None, profile).
CASE_SETS = {
    "default": [("step-steer", 80, None, "authors"), ("step-steer", 80, 1e-3, "authors"),
                ("step-steer", 80, 5e-4, "authors"), ("step-steer", 40, None, "authors"),
                ("step-steer", 160, None, "authors")],
    "elements": [(m, n, None, prof) for m in ("step-steer", "straight") for prof in ("physical", "authors")
                 for n in ((76, 114, 152) if prof == "physical" else (76, 80, 114, 152, 160))],
    "physical": [(m, n, None, "physical") for m in ("step-steer", "straight") for n in (76, 114, 152)],
}


def run_convergence(out_dir: str | Path, duration_s: float = 2.5,
                    log: Callable[[str], None] | None = print, case_set: str = "default",
                    manoeuvre: str | None = None) -> list[dict]:
    """Run the cases of ``CASE_SETS[case_set]`` (of one ``manoeuvre`` only, if given) for
    ``duration_s`` [s] each; write
    ``out_dir/convergence.json`` after every case (an interrupted study keeps what it finished);
    return the rows with the changes against the first case of the same manoeuvre and profile
    [%]."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for case, n, step, profile in CASE_SETS[case_set]:
        if manoeuvre is not None and case != manoeuvre:
            continue
        row = run_case(case, n, step, duration_s, profile)
        rows.append(row)
        if log:
            log(json.dumps(row))
        _write_json(out / "convergence.json", rows)
    for r in rows:
        ref = next(x for x in rows if (x["manoeuvre"], x["profile"]) == (r["manoeuvre"], r["profile"]))
        if r is ref:
            continue
        for k in ("speed_m_per_s", "yaw_rate_rad_per_s", "drive_power_W"):
            # no change against a value of about zero (the yaw rate of straight driving)
            if k in r and abs(ref.get(k, 0.0)) > 1e-4:
                r[f"{k}_change_vs_first_pct"] = 100.0 * (r[k] - ref[k]) / ref[k]
    _write_json(out / "convergence.json", rows)
    return rows


def _write_json(path: Path, rows: list[dict]) -> None:
    """Write ``rows`` atomically (:func:`bunker_exudyn.io.safe_files.write_text_atomic`)."""
    write_text_atomic(path, json.dumps(rows, indent=2))


def format_table(rows: list[dict]) -> str:
    """The rows of :func:`run_convergence` as a text table."""
    lines = [f"{'case':<12} {'profile':<9} {'N':>4} {'h [s]':>7} {'V [m/s]':>9} {'yaw [rad/s]':>11} {'dV %':>7} "
             f"{'dyaw %':>7} {'P [W]':>7} {'dP %':>6} {'bush W':>7} {'bend W':>7} {'roll W':>7} {'shear W':>7} {'cpu s':>7}"]
    for r in rows:
        lost = r.get("dissipated_W", {})
        lines.append(f"{r['manoeuvre']:<12} {r.get('profile', DEFAULT_PROFILE):<9} {r['elements']:>4} {r['step_s']:>7.0e} "
                     f"{r['speed_m_per_s']:>9.4f} {r['yaw_rate_rad_per_s']:>11.4f} "
                     f"{r.get('speed_m_per_s_change_vs_first_pct', 0):>7.2f} "
                     f"{r.get('yaw_rate_rad_per_s_change_vs_first_pct', 0):>7.2f} {r.get('drive_power_W', 0):>7.1f} "
                     f"{r.get('drive_power_W_change_vs_first_pct', 0):>6.2f} {lost.get('belt_bushings', 0):>7.1f} "
                     f"{r.get('belt_bushings_W', {}).get('bending', float('nan')):>7.1f} "
                     f"{lost.get('roller_belt', 0):>7.1f} {lost.get('terrain_shear', 0):>7.1f} {r.get('cpu_s', 0):>7.0f}")
    return "\n".join(lines)
