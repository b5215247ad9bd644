"""The report: one self-contained HTML file over run directories, and the validation suite runner.

:func:`write_report` reads, per run directory, ``result.h5`` (only its attributes: setup,
provenance, wall time, summary), ``metrics.json`` if a reference was compared, and every PNG
figure, and writes one HTML page (:mod:`~bunker_exudyn.studies.views.report_page`: the figures embedded
as ``data:`` URIs, no external resources, no scripts, every text from a result escaped). Metric
rows with TIC < 0.3 are marked as good agreement, the paper's criterion (Sec. 3, eq. 6).

:func:`run_validation` runs the paper's five validation studies (``fig15`` ... ``fig21``,
:mod:`~bunker_exudyn.studies.runs.validation`) into ``OUT/<name>`` and writes ``OUT/report.html``.
"""
from __future__ import annotations

import contextlib
import json
import numbers
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import h5py

from bunker_exudyn.io.rescue import write_with_rescue
from bunker_exudyn.io.results import Result
from bunker_exudyn.params.profiles import DEFAULT_PROFILE
from bunker_exudyn.schema import InputError
from bunker_exudyn.simulation.options import RunOptions
from bunker_exudyn.simulation.stepping import Simulation
from bunker_exudyn.simulation.study import RunControl
from bunker_exudyn.studies.runs import validation
from bunker_exudyn.studies.runs.registry import figures_from_attributes, make_study, summarise, write_outputs
from bunker_exudyn.studies.views.report_page import render_report
from bunker_exudyn.io.safe_files import write_text_atomic
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK

#: Figures in the order the report shows them; any other PNG of a run directory follows. [-]
FIGURE_ORDER = ("manoeuvre.png", "fig19.png", "fig21.png", "drive_slip_sinkage.png", "sprocket_speeds.png",
                "ground_reaction.png")
#: Attributes stored as JSON text by :meth:`Result.to_hdf5`. [-]
JSON_ATTRIBUTES = ("initial_pose", "solver_settings", "summary", "soil_memory")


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


def write_report(directories: Iterable[str | Path], out: str | Path, title: str | None = None) -> Path:
    """Read every run directory and write the report to ``out``
    (:func:`bunker_exudyn.studies.views.report_page.render_report`; ``title`` defaults to one saying
    what the runs are).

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
        write_text_atomic(path, render_report(records, title, base=path.parent))  # undecodable bytes replaced
    return path


# --------------------------------------------------------------------------------------------
# the suite
# --------------------------------------------------------------------------------------------
def run_validation(out_dir: str | Path, duration_scale: float = 1.0, duration_s: float | None = None,
                   elements: int = DEFAULT_ELEMENTS_PER_TRACK, lead_in_s: float | None = None, settle_s: float | None = None,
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
    bunker_exudyn.studies.analysis.agreement.ReferenceFileError
        A reference file is invalid.
    """
    out = Path(out_dir)
    plan = []
    for name, case in validation.VALIDATION_CASES.items():
        recorded = Path(inputs_dir) / case.recorded_file if inputs_dir and case.recorded_file else None
        options = RunOptions(elements=elements, duration_scale=duration_scale, duration_s=duration_s,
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
        result = Simulation(study, control=RunControl(
            progress=progress_factory(study) if progress_factory else None, max_wall_s=max_wall_s,
            checkpoint_path=out / study.name / "result.h5", checkpoint_every_s=checkpoint_every_s,
            settle_cache=settle_cache, stop=stop)).run()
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

