"""The paper's signals and the comparison of a result with a measured reference (split from
:mod:`bunker_exudyn.studies.runs.validation`, which re-exports the names it always had).

Comparison with measurements (:func:`load_reference`, :func:`compare_with_reference`): a reference
CSV (``time_s,<signal>_<unit>,...``, :func:`bunker_exudyn.studies.analysis.agreement.load_reference_csv`)
names signals of :data:`SIGNALS`; each is compared on the reference time base with TIC (paper
eq. 6), RMSE, largest error and correlation (:func:`~bunker_exudyn.studies.analysis.agreement.compare_signals`)
in the reference's unit. TIC < 0.3 is the paper's "good agreement" (Sec. 3). Reference signals are
in the project's frames: world REP 103 (z up) with result time (0 = end of settling), vehicle
x forward, y left, z up; angles about those axes (pitch positive = nose down).
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.io.safe_files import write_text_atomic
from bunker_exudyn.studies.analysis.agreement import ReferenceData, ReferenceFileError, compare_signals, load_reference_csv

#: The paper's criterion of good agreement (Sec. 3, after eq. 6): TIC below this value. [-]
GOOD_AGREEMENT_TIC = 0.3
#: Standard gravity, the unit "g" of the IMU accelerations (authors' IMU_sensor.a). [m/s^2]
STANDARD_GRAVITY_M_PER_S2 = 9.80665
#: Column of the paper's "13th element" (Fig. 19) in the per-element channels. [-]
FIG19_ELEMENT_INDEX = 12


@dataclass(frozen=True)
class Signal:
    """A comparable signal of a result.

    Parameters
    ----------
    unit : str
        SI unit of the extracted values (a unit suffix of the reference CSV). [-]
    channel : str
        Result channel. [-]
    column : int or None
        Column of a 2-D channel. [-]
    angle : bool
        Continuous angle: unwrapped, and the reference moved by whole turns to the simulation. [-]
    description : str
    """

    unit: str
    channel: str
    column: int | None
    angle: bool = False
    description: str = ""

    def values(self, result: Result) -> np.ndarray:
        """The signal over result time, in :attr:`unit`."""
        data = np.asarray(result[self.channel], dtype=float)
        y = data if self.column is None else data[:, self.column]
        return np.unwrap(y) if self.angle else y


SIGNALS: dict[str, Signal] = {
    "x": Signal("m", "chassis/position_m", 0, description="CoM world x (panel a)"),
    "y": Signal("m", "chassis/position_m", 1, description="CoM world y (panel a)"),
    "yaw": Signal("rad", "chassis/rpy_rad", 2, True, "yaw, counter-clockwise from world x (panel b)"),
    "vx": Signal("m_per_s", "chassis/velocity_m_per_s", 0, description="CoM velocity along world x (panel c)"),
    "vy": Signal("m_per_s", "chassis/velocity_m_per_s", 1, description="CoM velocity along world y (panel d)"),
    "linear_velocity": Signal("m_per_s", "chassis/velocity_vehicle_m_per_s", 0,
                              description="forward velocity of the CoM, vehicle x (panel e)"),
    "angular_velocity": Signal("rad_per_s", "chassis/angular_velocity_rad_per_s", 2,
                               description="yaw rate about world z (panel f)"),
    "roll": Signal("rad", "chassis/rpy_rad", 0, True, "roll about vehicle x"),
    "pitch": Signal("rad", "chassis/rpy_rad", 1, True, "pitch about vehicle y (left), positive = nose down (Fig. 21c)"),
    "pitch_rate": Signal("rad_per_s", "imu/angular_rate_rad_per_s", 1,
                         description="IMU rate about vehicle y (left), positive = nose down (Fig. 21b)"),
    "longitudinal_acceleration": Signal("m_per_s2", "imu/specific_force_m_per_s2", 0,
                                        description="IMU specific force along vehicle x (Fig. 21d)"),
    "grouser_sinkage_left": Signal("m", "track_left/element_grouser_sinkage_m", FIG19_ELEMENT_INDEX,
                                   description="grouser sinkage of element 13, left track (Fig. 19a)"),
    "grouser_sinkage_right": Signal("m", "track_right/element_grouser_sinkage_m", FIG19_ELEMENT_INDEX,
                                    description="grouser sinkage of element 13, right track (Fig. 19b)"),
}

#: Reference units accepted per SI unit, with their factor to the SI unit. [-]
UNIT_FACTORS: dict[str, dict[str, float]] = {
    "m": {"m": 1.0},
    "rad": {"rad": 1.0, "deg": math.pi / 180.0},
    "m_per_s": {"m_per_s": 1.0},
    "rad_per_s": {"rad_per_s": 1.0, "deg_per_s": math.pi / 180.0},
    "m_per_s2": {"m_per_s2": 1.0, "g": STANDARD_GRAVITY_M_PER_S2},
}


def load_reference(path: str | Path) -> ReferenceData:
    """Read a reference CSV and check that every column is a known signal in a fitting unit.

    Parameters
    ----------
    path : str or Path
        CSV ``time_s,<signal>_<unit>,...``, e.g. ``time_s,yaw_deg,angular_velocity_deg_per_s``. [-]

    Returns
    -------
    ReferenceData

    Raises
    ------
    ReferenceFileError
        One line naming the file and the column (unknown signal, unit not convertible).
    """
    data = load_reference_csv(path)
    label = Path(path).name
    for name, (unit, _) in data.signals.items():
        signal = SIGNALS.get(name)
        if signal is None:
            raise ReferenceFileError(f"{label}: column '{name}_{unit}' is no known signal "
                                     f"(signals: {', '.join(SIGNALS)})")
        if unit not in UNIT_FACTORS[signal.unit]:
            raise ReferenceFileError(f"{label}: column '{name}_{unit}' has unit '{unit}'; signal '{name}' "
                                     f"takes {', '.join(UNIT_FACTORS[signal.unit])}")
    return data


def compare_with_reference(result: Result, reference: ReferenceData, paper_tic: dict[str, float] | None = None
                           ) -> list[dict]:
    """Per reference signal: TIC (paper eq. 6), RMSE, largest error, correlation, on the reference times.

    The simulation is converted to the reference's unit and interpolated onto the reference
    samples inside the common time range (:func:`~bunker_exudyn.studies.analysis.agreement.compare_signals`).
    A signal that cannot be compared (channel missing, NaN in the simulation, no overlap) gets
    ``None`` metrics and a ``note``.

    Parameters
    ----------
    result : Result
    reference : ReferenceData
        From :func:`load_reference`. [-]
    paper_tic : dict, optional
        The paper's TIC per signal, carried into the rows. [-]

    Returns
    -------
    list of dict
        Rows: signal, unit, tic, rmse, max_abs_error, correlation (None if undefined), n_samples,
        t_start_s, t_end_s, good_agreement (TIC < 0.3), paper_tic, note. [unit of the reference]
    """
    rows = []
    t_sim = result["time_s"]
    for name, (unit, y_ref) in reference.signals.items():
        signal = SIGNALS[name]
        row = {"signal": name, "unit": unit, "tic": None, "rmse": None, "max_abs_error": None,
               "correlation": None, "n_samples": 0, "t_start_s": None, "t_end_s": None,
               "good_agreement": None, "paper_tic": (paper_tic or {}).get(name), "note": ""}
        try:
            if signal.channel not in result.channels:
                raise ValueError(f"the result has no channel {signal.channel}")
            y_sim = signal.values(result) / UNIT_FACTORS[signal.unit][unit]
            y = _aligned_angle(t_sim, y_sim, reference.time_s, y_ref, unit) if signal.angle else y_ref
            cmp = compare_signals(t_sim, y_sim, reference.time_s, y, name=name)
        except ValueError as exc:
            row["note"] = str(exc)
            rows.append(row)
            continue
        row.update(tic=cmp.tic, rmse=cmp.rmse, max_abs_error=cmp.max_abs_error,
                   correlation=None if math.isnan(cmp.correlation) else cmp.correlation,
                   n_samples=cmp.n_samples, t_start_s=cmp.t_start_s, t_end_s=cmp.t_end_s,
                   good_agreement=bool(cmp.tic < GOOD_AGREEMENT_TIC))
        rows.append(row)
    return rows


def _aligned_angle(t_sim: np.ndarray, y_sim: np.ndarray, t_ref: np.ndarray, y_ref: np.ndarray,
                   unit: str) -> np.ndarray:
    """Reference angle unwrapped and moved by whole turns to within half a turn of the simulation."""
    turn = 360.0 if unit == "deg" else 2.0 * math.pi
    y = np.unwrap(y_ref, period=turn)
    t0 = max(t_sim[0], t_ref[0])
    offset = float(np.interp(t0, t_sim, y_sim) - np.interp(t0, t_ref, y))
    return y + turn * round(offset / turn)


METRIC_COLUMNS = ("signal", "unit", "tic", "rmse", "max_abs_error", "correlation", "n_samples", "t_start_s",
                  "t_end_s", "good_agreement", "paper_tic", "note")


def write_metrics(rows: list[dict], reference_path: str | Path, out_dir: str | Path) -> tuple[Path, Path]:
    """metrics.json and metrics.csv into ``out_dir`` (None = not defined, empty in the CSV)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ref = Path(reference_path)
    doc = {"reference_file": str(ref), "reference_sha256": hashlib.sha256(ref.read_bytes()).hexdigest(),
           "criterion": f"TIC < {GOOD_AGREEMENT_TIC:g} = good agreement (paper Sec. 3, eq. 6)", "signals": rows}
    json_path = out / "metrics.json"
    write_text_atomic(json_path, json.dumps(doc, indent=2, allow_nan=False))
    csv_path = out / "metrics.csv"
    stream = io.StringIO(newline="")
    writer = csv.DictWriter(stream, fieldnames=METRIC_COLUMNS)
    writer.writeheader()
    writer.writerows({k: ("" if row.get(k) is None else row.get(k)) for k in METRIC_COLUMNS} for row in rows)
    write_text_atomic(csv_path, stream.getvalue())
    return json_path, csv_path
