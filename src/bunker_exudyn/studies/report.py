"""The validation report: one self-contained HTML file over run directories, and the suite runner.

:func:`write_report` reads, per run directory, ``result.h5`` (only its attributes: setup,
provenance, wall time, summary), ``metrics.json`` if a reference was compared, and every PNG
figure, and writes one HTML file with the figures embedded as ``data:`` URIs (no external
resources, no scripts). Every name and text taken from a result is escaped. Metric rows with
TIC < 0.3 are marked as good agreement, the paper's criterion (Sec. 3, eq. 6).

:func:`run_validation` runs the paper's five validation studies (``fig15`` ... ``fig21``,
:mod:`~bunker_exudyn.studies.validation`) into ``OUT/<name>`` and writes ``OUT/report.html``.
"""
from __future__ import annotations

import base64
import contextlib
import datetime
import html
import json
import math
import numbers
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import h5py
import numpy as np

from bunker_exudyn.io.rescue import write_with_rescue
from bunker_exudyn.io.results import Result
from bunker_exudyn.params.profiles import DEFAULT_PROFILE
from bunker_exudyn.schema import InputError
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.studies import validation
from bunker_exudyn.studies.registry import figures_from_attributes, make_study, summarise, write_outputs
from bunker_exudyn.io.safe_files import write_text_atomic

#: Figures in the order the report shows them; any other PNG of a run directory follows. [-]
FIGURE_ORDER = ("manoeuvre.png", "fig19.png", "fig21.png", "drive_slip_sinkage.png", "sprocket_speeds.png",
                "ground_reaction.png")
#: What each figure shows (by file stem), the caption under it in the report.
FIGURE_CAPTIONS = {
    "manoeuvre": "Centre-of-mass trajectory, yaw, world velocities, forward speed and yaw rate of the run (red) "
                 "against the no-slip kinematic prediction of the same sprocket speeds (dashed): the gap is "
                 "the effect of track slip (paper Figs. 15, 16, 18, 20). The dotted line is the command, the "
                 "forward speed and yaw rate the robot's controller map turns into those sprocket speeds.",
    "drive_slip_sinkage": "Drive power of each sprocket and of both (chain torque x sprocket speed), the slip of "
                          "each track, and the deepest soil sinkage under the tracks with the chassis' height "
                          "change since the start.",
    "ground_reaction": "Total vertical ground reaction against the weight m g: at rest and in steady driving "
                       "they agree (the balance check of the model).",
    "sprocket_speeds": "Filtered input and measured sprocket speeds (relative to the chassis) of both sides.",
    "fig19": "Soil sinkage of the grouser tips of the paper's 13th element on both tracks (paper Fig. 19).",
    "fig21": "Step climb: side view of the path over the step, pitch rate, pitch and longitudinal acceleration "
             "in the IMU frame (paper Fig. 21).",
}
SETUP_KEYS = ("study", "description", "model_profile", "terrain", "soil", "inputs_source", "duration_s", "settle_s",
              "elements_per_track", "initial_pose", "solver_settings", "belt_pretension_N", "total_mass_kg")
PROVENANCE_KEYS = ("bunker_exudyn_version", "git_commit", "git_dirty", "source_sha256", "exudyn_version", "numpy_version", "python_version",
                   "vehicle_parameters_file", "vehicle_parameters_sha256", "inputs_sha256")
EFFORT_KEYS = ("status", "wall_time_s", "cpu_time_s", "build_time_s", "steps", "newton_iterations",
               "jacobian_evaluations")
#: Attributes stored as JSON text by :meth:`Result.to_hdf5`. [-]
JSON_ATTRIBUTES = ("initial_pose", "solver_settings", "summary")
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

_STYLE = """
body { font-family: sans-serif; margin: 2em; max-width: 1300px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.2em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #eee; }
td.num { text-align: right; font-family: monospace; }
tr.good td.verdict { background: #d8f5d0; }
tr.poor td.verdict { background: #f8d8d0; }
img { max-width: 100%; border: 1px solid #ccc; margin: 0.3em 0; }
section { border-top: 2px solid #888; margin-top: 2em; }
.note { color: #666; font-size: 0.9em; }
"""


class ReportError(InputError):
    """A run directory cannot be reported; the message is one line naming it."""


@dataclass(frozen=True)
class StudyRecord:
    """What the report shows of one run directory.

    Parameters
    ----------
    directory : Path
    attributes : dict
        Result attributes (JSON attributes decoded). [-]
    metrics : dict or None
        Content of ``metrics.json``. [-]
    figures : tuple of Path
        PNG files in display order. [-]
    """

    directory: Path
    attributes: dict
    metrics: dict | None
    figures: tuple[Path, ...]

    @property
    def summary(self) -> dict:
        summary = self.attributes.get("summary")
        return summary if isinstance(summary, dict) else {}

    @property
    def name(self) -> str:
        return str(self.attributes.get("study", self.directory.name))


def read_study_dir(directory: str | Path, figure_dir: str | Path | None = None) -> StudyRecord:
    """Read the report's view of a run directory. A directory without figures (e.g. a result
    saved by the stepping API) gets them made from its result into ``figure_dir`` when given.

    Raises
    ------
    ReportError
        Missing directory, no or unreadable ``result.h5``, malformed ``metrics.json``.
    """
    d = Path(directory)
    if not d.is_dir():
        raise ReportError(f"{d}: not a directory")
    h5 = d / "result.h5"
    if not h5.is_file():
        raise ReportError(f"{d}: no result.h5 in this directory (run 'bunker-exudyn run STUDY --out {d}' first)")
    try:
        with h5py.File(h5, "r") as f:
            attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    except (OSError, ValueError, KeyError, TypeError) as exc:  # ValueError: e.g. an attribute that is not UTF-8
        raise ReportError(f"{h5}: not a readable HDF5 result ({' '.join(str(exc).split())})") from None
    for key in JSON_ATTRIBUTES:
        if isinstance(attrs.get(key), str):
            try:
                attrs[key] = json.loads(attrs[key])
            except json.JSONDecodeError:
                pass  # shown as the text it is
    metrics = None
    if (d / "metrics.json").is_file():
        try:
            metrics = json.loads((d / "metrics.json").read_text(encoding="utf-8"))
            if not isinstance(metrics.get("signals"), list):
                raise ValueError("no 'signals' list")
            for row in metrics["signals"]:
                if not isinstance(row, dict) or not all(
                        row.get(k) is None or (isinstance(row[k], numbers.Real) and not isinstance(row[k], bool))
                        for k in ("tic", "paper_tic", "rmse", "max_abs_error", "correlation", "n_samples")):
                    raise ValueError(f"'signals' rows must be tables with numeric tic, rmse, ... (got {str(row)[:80]})")
        except (ValueError, AttributeError) as exc:
            raise ReportError(f"{d / 'metrics.json'}: malformed ({' '.join(str(exc).split())})") from None
    pngs = list(d.glob("*.png"))
    if not pngs and figure_dir is not None:
        result = Result.from_hdf5(h5)
        pngs = figures_from_attributes(result, figure_dir) if len(result.channels.get("time_s", ())) >= 2 else []
    pngs = sorted(pngs, key=lambda p: (FIGURE_ORDER.index(p.name) if p.name in FIGURE_ORDER else len(FIGURE_ORDER),
                                       p.name))
    return StudyRecord(d, attrs, metrics, tuple(pngs))


# --------------------------------------------------------------------------------------------
# HTML
# --------------------------------------------------------------------------------------------
def _e(value: object) -> str:
    return html.escape(str(value), quote=True)


def _fmt(value: object) -> str:
    """Plain text of an attribute value (floats to 6 significant digits, dicts as k = v)."""
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        number = float(value)
        return "-" if math.isnan(number) else f"{number:.6g}"
    if isinstance(value, dict):
        return ", ".join(f"{k} = {_fmt(v)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def _key_value_table(items: Iterable[tuple[str, object]]) -> str:
    rows = "".join(f"<tr><th>{_e(k)}</th><td>{_e(_fmt(v))}</td></tr>" for k, v in items)
    return f"<table>{rows}</table>"


def _num(value: object) -> str:
    return f'<td class="num">{_e(_fmt(value))}</td>'


def metrics_table(metrics: dict) -> str:
    """HTML table of metric rows; TIC < 0.3 is marked as good agreement (paper Sec. 3)."""
    head = ("signal", "unit", "TIC", "paper TIC", "RMSE", "max |error|", "correlation", "samples", "window [s]",
            "agreement")
    rows = []
    for row in metrics.get("signals", []):
        tic = row.get("tic")
        if tic is None:
            cls, verdict = "na", f"not compared: {row.get('note', '')}"
        elif tic < validation.GOOD_AGREEMENT_TIC:
            cls, verdict = "good", f"good agreement (TIC < {validation.GOOD_AGREEMENT_TIC:g})"
        else:
            cls, verdict = "poor", f"TIC >= {validation.GOOD_AGREEMENT_TIC:g}"
        window = (f"{_fmt(row.get('t_start_s'))} - {_fmt(row.get('t_end_s'))}"
                  if row.get("t_start_s") is not None else "-")
        rows.append(f'<tr class="{cls}"><td>{_e(row.get("signal", ""))}</td><td>{_e(row.get("unit", ""))}</td>'
                    + "".join(_num(row.get(k)) for k in ("tic", "paper_tic", "rmse", "max_abs_error", "correlation",
                                                         "n_samples"))
                    + f'<td>{_e(window)}</td><td class="verdict">{_e(verdict)}</td></tr>')
    header = "".join(f"<th>{_e(h)}</th>" for h in head)
    source = (f'<p class="note">reference {_e(metrics.get("reference_file", ""))} '
              f'(sha256 {_e(metrics.get("reference_sha256", ""))}); {_e(metrics.get("criterion", ""))}; '
              f"RMSE and errors in the reference's unit</p>")
    return f"{source}<table><tr>{header}</tr>{''.join(rows)}</table>"


def _figure(path: Path) -> str:
    data = path.read_bytes()
    if not data.startswith(_PNG_SIGNATURE):
        return f'<p class="note">{_e(path.name)}: not a PNG file, left out</p>'
    uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
    caption = FIGURE_CAPTIONS.get(path.stem, "")
    text = f"{caption} ({path.name})" if caption else path.name
    return f'<figure><img alt="{_e(path.name)}" src="{uri}"><figcaption>{_e(text)}</figcaption></figure>'


#: Columns of the overview table: (summary key, heading). [-]
OVERVIEW_COLUMNS = (("status", "status"), ("wall_time_s", "wall [s]"), ("simulated_s", "simulated [s]"),
                    ("steady_forward_speed_m_per_s", "steady V [m/s]"),
                    ("no_slip_forward_speed_m_per_s", "no-slip V [m/s]"),
                    ("steady_yaw_rate_rad_per_s", "steady yaw rate [rad/s]"),
                    ("no_slip_yaw_rate_rad_per_s", "no-slip yaw rate [rad/s]"),
                    ("peak_nose_up_pitch_deg", "peak nose-up pitch [deg]"), ("final_pitch_deg", "final pitch [deg]"),
                    ("ends_on_top", "ends on top"), ("max_contact_penetration_m", "max penetration along the surface normal [m]"),
                    ("energy.mean_drive_power_W", "mean drive power right, left [W]"),
                    ("energy.mean_drive_torque_N_m", "mean drive torque right, left [N m]"),
                    ("energy.cost_of_transport", "cost of transport [-]"),
                    ("energy.balance_residual_fraction", "energy balance residual / drive work [-]"))


def _overview(records: list[StudyRecord]) -> str:
    header = "<th>study</th>" + "".join(f"<th>{_e(h)}</th>" for _, h in OVERVIEW_COLUMNS)
    rows = []
    for i, rec in enumerate(records):
        energy = rec.summary.get("energy_steady_window")
        values = {**rec.summary, "status": rec.attributes.get("status", rec.summary.get("status")),
                  **{f"energy.{k}": v for k, v in (energy.items() if isinstance(energy, dict) else ())}}
        rows.append(f'<tr><td><a href="#study-{i}">{_e(rec.name)}</a></td>'
                    + "".join(_num(values.get(k)) for k, _ in OVERVIEW_COLUMNS) + "</tr>")
    return f"<table><tr>{header}</tr>{''.join(rows)}</table>"


def _study_section(index: int, rec: StudyRecord) -> str:
    a = rec.attributes
    parts = [f'<section id="study-{index}"><h2>{_e(rec.name)}</h2>',
             f"<p>{_e(a.get('description', ''))}</p>",
             f'<p class="note">directory {_e(rec.directory)}</p>',
             "<h3>Setup</h3>", _key_value_table((k, a[k]) for k in SETUP_KEYS if k in a),
             "<h3>Provenance</h3>", _key_value_table((k, a[k]) for k in PROVENANCE_KEYS if k in a),
             "<h3>Wall time and solver effort</h3>", _key_value_table((k, a[k]) for k in EFFORT_KEYS if k in a),
             "<h3>Key numbers</h3>", _key_value_table(rec.summary.items()),
             "<h3>Comparison with measurements</h3>",
             metrics_table(rec.metrics) if rec.metrics else
             '<p class="note">no reference given (bunker-exudyn run STUDY --reference REF.csv)</p>',
             "<h3>Figures</h3>"]
    parts += [_figure(p) for p in rec.figures] or ['<p class="note">no figures</p>']
    parts.append("</section>")
    return "\n".join(parts)


def render_report(records: list[StudyRecord], title: str = "BUNKER PRO validation report") -> str:
    """The HTML text of the report (self-contained)."""
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    body = [f"<h1>{_e(title)}</h1>",
            f'<p class="note">generated {_e(stamp)}; paper: Febbraro et al., Comput. Electron. Agric. 230 (2025) '
            f"109921, Section 3; TIC = Theil's inequality coefficient, eq. (6), TIC &lt; 0.3 = good agreement</p>",
            "<h2>Overview</h2>", _overview(records)]
    body += [_study_section(i, rec) for i, rec in enumerate(records)]
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_e(title)}</title><style>{_STYLE}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def write_report(directories: Iterable[str | Path], out: str | Path) -> Path:
    """Read every run directory and write the report to ``out``.

    Raises
    ------
    ReportError
        A directory cannot be read (nothing is written then).
    """
    with tempfile.TemporaryDirectory() as made:  # figures made for directories that have none
        records = [read_study_dir(d, Path(made) / str(i)) for i, d in enumerate(directories)]
        if not records:
            raise ReportError("no run directory given")
        path = Path(out)
        path.parent.mkdir(parents=True, exist_ok=True)
        # errors="replace": an attribute h5py decoded with surrogate escapes (bytes that are not UTF-8)
        write_text_atomic(path, render_report(records))  # undecodable bytes replaced
    return path


# --------------------------------------------------------------------------------------------
# the suite
# --------------------------------------------------------------------------------------------
def run_validation(out_dir: str | Path, duration_scale: float = 1.0, duration_s: float | None = None,
                   elements: int = 80, lead_in_s: float | None = None, settle_s: float | None = None,
                   inputs_dir: str | Path | None = None, reference_dir: str | Path | None = None,
                   max_wall_s: float | None = None,
                   progress_factory: Callable | None = None, log: Callable[[str], None] | None = None,
                   checkpoint_every_s: float = 30.0, settle_cache=None, stop=None,
                   profile: str = DEFAULT_PROFILE) -> tuple[Path, list[dict]]:
    """Run the paper's five validation studies into ``out_dir/<name>`` and write ``out_dir/report.html``.

    All studies and reference files are built and checked before the first run starts.

    Parameters
    ----------
    out_dir : str or Path
    duration_scale : float
        Factor on each study's duration after its first command (1 = the paper). [-]
    duration_s : float, optional
        One duration for every study (smoke runs); wins over ``duration_scale``. [s]
    elements : int
        Belt elements per track. [-]
    lead_in_s, settle_s : float, optional
        Standstill before the first command and settling time; defaults the paper's / the study's. [s]
    inputs_dir : str or Path, optional
        Folder with the authors' recorded ``Fig_NN_speeds.mat``: a study whose file is there is
        driven by it instead of its command. [-]
    reference_dir : str or Path, optional
        Folder with ``<name>.csv`` reference files (e.g. ``fig15.csv``) to compare with. [-]
    max_wall_s : float, optional
        Wall-time limit per study. [s]
    checkpoint_every_s : float
        Wall-time interval between checkpoints of ``<name>/result.h5`` while a study runs. [s]
    settle_cache : bunker_exudyn.simulation.settling.SettleCache, optional
        Where settled states are kept and restored (see ``Study.run``). [-]
    stop : bunker_exudyn.simulation.stopping.StopRequest, optional
        A signal stops the running study with its data and the suite after it. [-]
    profile : str
        Model profile of every study (``authors``, the paper's model, or ``physical``). [-]
    progress_factory : callable, optional
        ``progress_factory(study)`` returns the progress callback of that study's run. [-]
    log : callable, optional
        Receives one line per study. [-]

    Returns
    -------
    tuple
        (report path, list of the run summaries). A study whose folder cannot take its results
        is written to a rescue folder (:mod:`bunker_exudyn.io.rescue`); its summary then holds
        ``written_to`` and ``write_failure``, and the report goes where it can.

    Raises
    ------
    bunker_exudyn.studies.agreement.ReferenceFileError
        A reference file is invalid.
    """
    out = Path(out_dir)
    plan = []
    for name, case in validation.VALIDATION_CASES.items():
        recorded = Path(inputs_dir) / case.recorded_file if inputs_dir and case.recorded_file else None
        options = RunOptions(elements=elements, duration_scale=duration_scale, duration=duration_s,
                             lead_in_s=lead_in_s, settle_s=settle_s, profile=profile,
                             inputs=str(recorded) if recorded and recorded.is_file() else None)
        ref_path = Path(reference_dir) / f"{name}.csv" if reference_dir else None
        reference = (ref_path, validation.load_reference(ref_path)) if ref_path and ref_path.is_file() else None
        plan.append((make_study(name, options), reference))
    summaries, folders = [], []
    for study, reference in plan:
        if log:
            log(f"{study.name}: {study.description} ({study.duration_s:g} s) -> {out / study.name}")
        with contextlib.suppress(OSError):  # a folder that cannot be made: the checkpoints say so, the run goes on
            (out / study.name).mkdir(parents=True, exist_ok=True)
        # checkpointed while it runs, so a killed validation keeps each study's data so far
        result = study.run(progress=progress_factory(study) if progress_factory else None, max_wall_s=max_wall_s,
                           checkpoint_path=out / study.name / "result.h5", checkpoint_every_s=checkpoint_every_s,
                           settle_cache=settle_cache, stop=stop)
        summary = summarise(study, result)
        # a study whose folder cannot take its results is written to a rescue folder (io.rescue)
        folder, failure = write_with_rescue(lambda f: write_outputs(study, result, summary, f, reference),
                                            out / study.name)
        if failure is not None:
            summary.update({"written_to": str(folder), "write_failure": failure})
            if log:
                log(f"{study.name}: cannot write to {out / study.name} ({failure}); its results are in {folder}")
        folders.append(folder)
        summaries.append(summary)
        if stop is not None and stop.reason is not None:  # a signal: the studies not begun are not run
            break
    report_folder, _ = write_with_rescue(lambda f: write_report(folders, f / "report.html"), out)
    return report_folder / "report.html", summaries

