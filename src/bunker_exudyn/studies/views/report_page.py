"""The HTML page of the report: what a reader sees first, and how values are written.

The page (:func:`render_report`) opens with a title saying what it holds (:func:`report_title`),
then an overview that names each run's study, model profile, terrain and folder beside the
numbers that matter for a study (steady speed and yaw rate, total drive power, cost of transport,
agreement with measurements). Each run then has its key numbers (:data:`KEY_NUMBERS`: values with
units and three significant digits, per-side values labelled right and left), its warnings, the
comparison with measurements, where the drive work went, and its figures with captions. The raw
tables (setup, provenance, solver effort, the whole summary) are folded away in ``<details>``.

The page is self-contained: figures are embedded as ``data:`` URIs, there are no scripts and no
external resources, and every text taken from a result is escaped.
"""
from __future__ import annotations

import base64
import datetime
import html
import math
import numbers
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Protocol

import numpy as np

from bunker_exudyn.studies.runs import validation

SIDES = ("right", "left")
#: Significant digits of every number the page shows. [-]
SIGNIFICANT_DIGITS = 3
#: Smallest share of the losses the page lists by itself (0.05 %). [-]
SMALLEST_SHARE = 5e-4
SETUP_KEYS = ("study", "description", "model_profile", "terrain", "soil", "inputs_source", "duration_s", "settle_s",
              "elements_per_track", "initial_pose", "solver_settings", "belt_pretension_N", "total_mass_kg")
PROVENANCE_KEYS = ("bunker_exudyn_version", "git_commit", "git_dirty", "source_sha256", "exudyn_version", "numpy_version",
                   "python_version", "vehicle_parameters_file", "vehicle_parameters_sha256", "inputs_sha256")
EFFORT_KEYS = ("status", "wall_time_s", "cpu_time_s", "build_time_s", "steps", "newton_iterations",
               "jacobian_evaluations")
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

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

_STYLE = """
body { font-family: sans-serif; margin: 2em; max-width: 1300px; color: #222; line-height: 1.35; }
table { border-collapse: collapse; margin: 0.5em 0 1.2em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #eee; }
td.num { text-align: right; white-space: nowrap; }
tr.good td.verdict { background: #d8f5d0; }
tr.poor td.verdict { background: #f8d8d0; }
img { max-width: 100%; border: 1px solid #ccc; margin: 0.3em 0; }
figure { margin: 1em 0; }
figcaption { color: #444; font-size: 0.9em; max-width: 60em; }
section { border-top: 2px solid #888; margin-top: 2em; }
details { margin: 0.8em 0; }
summary { cursor: pointer; color: #335; }
.note { color: #666; font-size: 0.9em; }
.warning { color: #8a4b00; }
"""


class Record(Protocol):
    """What the page reads of one run directory (:class:`bunker_exudyn.studies.views.report.StudyRecord`)."""

    directory: Path
    attributes: dict
    metrics: dict | None
    figures: tuple[Path, ...]

    @property
    def summary(self) -> dict: ...

    @property
    def name(self) -> str: ...


# --------------------------------------------------------------------------------------------
# values
# --------------------------------------------------------------------------------------------
def _e(value: object) -> str:
    return html.escape(str(value), quote=True)


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def significant(value: float, digits: int = SIGNIFICANT_DIGITS) -> str:
    """``value`` to ``digits`` significant digits in fixed-point notation (``1210``, ``0.385``,
    ``-21.1``), scientific only below 1e-4 or from 1e6 in magnitude; ``-`` for NaN or inf."""
    if not math.isfinite(value):
        return "-"
    if value == 0.0:
        return "0"
    rounded = float(f"{value:.{digits - 1}e}")  # 0.999996 -> 1.00: the exponent after rounding
    if abs(rounded) < 1e-4 or abs(rounded) >= 1e6:
        return f"{value:.{digits - 1}e}"
    decimals = max(0, digits - 1 - math.floor(math.log10(abs(rounded))))
    return f"{rounded:.{decimals}f}"


def per_side(value: object) -> dict | None:
    """A per-side value as {right, left[, total]}: the labelled dict the summary writes, or the
    ``[right, left]`` list of a result written before issue 35; None for anything else."""
    if isinstance(value, dict) and all(side in value for side in SIDES):
        return value
    if isinstance(value, (list, tuple)) and len(value) == 2 and all(_is_number(v) or v is None for v in value):
        return dict(zip(SIDES, value))
    return None


def quantity(value: object, unit: str = "", scale: float = 1.0) -> str:
    """Plain text of a value with its unit: numbers to :data:`SIGNIFICANT_DIGITS` (times
    ``scale``, e.g. 1000 for m -> mm), per-side values as ``total X (right Y, left Z)`` or
    ``right Y, left Z``, yes/no for booleans, ``-`` for a missing number."""
    suffix = f" {unit}" if unit else ""
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if _is_number(value):
        number = float(value) * scale
        return "-" if not math.isfinite(number) else significant(number) + suffix
    sides = per_side(value)
    if sides is not None:
        text = ", ".join(f"{side} {quantity(sides[side], unit, scale)}" for side in SIDES)
        return f"total {quantity(sides['total'], unit, scale)} ({text})" if "total" in sides else text
    if isinstance(value, dict):
        return ", ".join(f"{k} = {quantity(v)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(quantity(v) for v in value) + "]"
    return str(value)


def lookup(summary: dict, path: tuple[str, ...]) -> object:
    """The summary's value at the key path, None where any key is missing."""
    value: object = summary
    for key in path:
        if not isinstance(value, dict) or key not in value:
            return None
        value = value[key]
    return value


# --------------------------------------------------------------------------------------------
# key numbers
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class KeyNumber:
    """One key number of a run: where it is in ``summary.json`` and how it is shown.

    Parameters
    ----------
    label : str
    path : tuple of str
        Key path into the summary. [-]
    unit : str
        Display unit (after ``scale``). [-]
    scale : float
        Display value / stored value (1000 for m -> mm, 100 for a fraction -> %). [-]
    reference : tuple of str, optional
        Key path of a value shown beside it in parentheses, e.g. the no-slip prediction. [-]
    reference_label : str
    """

    label: str
    path: tuple[str, ...]
    unit: str = ""
    scale: float = 1.0
    reference: tuple[str, ...] | None = None
    reference_label: str = ""

    def text(self, summary: dict) -> str | None:
        """The shown text, or None when the run has no such number."""
        value = lookup(summary, self.path)
        if value is None:
            return None
        text = quantity(value, self.unit, self.scale)
        if self.reference is not None and (ref := lookup(summary, self.reference)) is not None:
            text += f" ({self.reference_label} {quantity(ref, self.unit, self.scale)})"
        return text


_ENERGY = "energy_steady_window"
_LOCOMOTION = "locomotion"
#: The key numbers of a run, in the order shown; a run shows those its summary holds. [-]
KEY_NUMBERS = (
    KeyNumber("steady forward speed", ("steady_forward_speed_m_per_s",), "m/s",
              reference=("no_slip_forward_speed_m_per_s",), reference_label="no slip"),
    KeyNumber("steady yaw rate", ("steady_yaw_rate_rad_per_s",), "rad/s",
              reference=("no_slip_yaw_rate_rad_per_s",), reference_label="no slip"),
    KeyNumber("track slip, steady", (_LOCOMOTION, "slip"), "%", 100.0),
    KeyNumber("drive power, steady mean", (_ENERGY, "mean_drive_power_W"), "W"),
    KeyNumber("drive power, steady peak", (_ENERGY, "peak_drive_power_W"), "W"),
    KeyNumber("cost of transport", (_ENERGY, "cost_of_transport")),
    KeyNumber("energy per metre", (_ENERGY, "energy_per_metre_J_per_m"), "J/m"),
    KeyNumber("drive torque, steady mean", (_ENERGY, "mean_drive_torque_N_m"), "N m"),
    KeyNumber("lateral drift (left positive)", (_LOCOMOTION, "lateral_drift_m"), "m"),
    KeyNumber("heading change", (_LOCOMOTION, "heading_change_deg"), "deg"),
    KeyNumber("chassis height change", (_LOCOMOTION, "chassis_height_change_m"), "mm", 1000.0),
    KeyNumber("deepest grouser-tip sinkage", (_LOCOMOTION, "deepest_grouser_tip_sinkage_m"), "mm", 1000.0),
    KeyNumber("rut depth", (_LOCOMOTION, "rut_depth_m"), "mm", 1000.0),
    KeyNumber("peak nose-up pitch", ("peak_nose_up_pitch_deg",), "deg"),
    KeyNumber("final pitch", ("final_pitch_deg",), "deg"),
    KeyNumber("ends on top of the step", ("ends_on_top",)),
    KeyNumber("max penetration along the surface normal", ("max_contact_penetration_m",), "mm", 1000.0),
    KeyNumber("ground reaction / weight, steady", ("mean_ground_reaction_over_weight",)),
    KeyNumber("energy balance residual", (_ENERGY, "balance_residual_fraction"), "% of the drive work", 100.0),
)


def agreement_text(metrics: dict | None) -> str | None:
    """``3 of 4 signals in good agreement (TIC < 0.3); worst vx 0.45`` from ``metrics.json``, or
    None without a comparison."""
    if not metrics:
        return None
    compared = [row for row in metrics.get("signals", []) if row.get("tic") is not None]
    if not compared:
        return "no signal compared"
    good = sum(row["tic"] < validation.GOOD_AGREEMENT_TIC for row in compared)
    worst = max(compared, key=lambda row: row["tic"])
    return (f"{good} of {len(compared)} signals in good agreement (TIC < {validation.GOOD_AGREEMENT_TIC:g}); "
            f"worst {worst.get('signal', '?')} TIC {significant(float(worst['tic']), 2)}")


def _total_drive_power(summary: dict) -> object:
    sides = per_side(lookup(summary, (_ENERGY, "mean_drive_power_W")))
    if sides is None:
        return None
    return sides.get("total", sum(v for v in (sides["right"], sides["left"]) if v is not None))


# --------------------------------------------------------------------------------------------
# page parts
# --------------------------------------------------------------------------------------------
def report_title(records: list[Record]) -> str:
    """A title saying what the page holds: the paper's validation studies, runs compared with
    measurements, or simulation runs, with the studies' names."""
    names = list(dict.fromkeys(rec.name for rec in records))
    count = f"{len(records)} run{'s' if len(records) != 1 else ''}"
    if names and all(name in validation.VALIDATION_CASES for name in names):
        kind = "validation report (the paper's studies, Sec. 3)"
    elif any(rec.metrics for rec in records):
        kind = "simulations compared with measurements"
    else:
        kind = "simulation report"
    return f"BUNKER PRO {kind}: {count} ({', '.join(names)})"


def _folder(rec: Record, base: Path | None) -> str:
    if base is not None:
        try:
            return str(rec.directory.resolve().relative_to(base.resolve()))
        except ValueError:
            pass
    return str(rec.directory)


def _terrain(rec: Record) -> str:
    terrain = str(rec.attributes.get("terrain", "-"))
    memory = rec.attributes.get("soil_memory")
    if isinstance(memory, dict) and memory.get("active"):
        terrain += " (soil memory)"
    return terrain


#: Overview columns after the run's names: (heading, function of the record). [-]
OVERVIEW_NUMBERS = (
    ("steady V [m/s]", lambda rec: quantity(rec.summary.get("steady_forward_speed_m_per_s"))),
    ("steady yaw rate [rad/s]", lambda rec: quantity(rec.summary.get("steady_yaw_rate_rad_per_s"))),
    ("drive power, both [W]", lambda rec: quantity(_total_drive_power(rec.summary))),
    ("cost of transport [-]", lambda rec: quantity(lookup(rec.summary, (_ENERGY, "cost_of_transport")))),
    ("slip right, left [%]", lambda rec: quantity(lookup(rec.summary, (_LOCOMOTION, "slip")), scale=100.0)),
    ("agreement with measurements", lambda rec: agreement_text(rec.metrics) or "not compared"),
)


def overview(records: list[Record], base: Path | None = None) -> str:
    """The overview table: each run's study, profile, terrain, status and folder, then the
    numbers of :data:`OVERVIEW_NUMBERS`."""
    head = ["run", "study", "model profile", "terrain", "status", "simulated [s]"] + [h for h, _ in OVERVIEW_NUMBERS] + [
        "folder"]
    rows = []
    for i, rec in enumerate(records):
        status = rec.attributes.get("status", rec.summary.get("status", "-"))
        cells = [f'<td><a href="#run-{i}">{i + 1}</a></td>', f"<td>{_e(rec.name)}</td>",
                 f"<td>{_e(rec.attributes.get('model_profile', '-'))}</td>", f"<td>{_e(_terrain(rec))}</td>",
                 f"<td>{_e(status)}</td>", f'<td class="num">{_e(quantity(rec.summary.get("simulated_s")))}</td>']
        cells += [f'<td class="num">{_e(fn(rec))}</td>' for _, fn in OVERVIEW_NUMBERS]
        cells.append(f"<td>{_e(_folder(rec, base))}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    header = "".join(f"<th>{_e(h)}</th>" for h in head)
    return f'<table id="overview"><tr>{header}</tr>{"".join(rows)}</table>'


def key_numbers_table(rec: Record) -> str:
    """The run's key numbers (those of :data:`KEY_NUMBERS` its summary holds)."""
    rows = [(k.label, text) for k in KEY_NUMBERS if (text := k.text(rec.summary)) is not None]
    if (agreement := agreement_text(rec.metrics)) is not None:
        rows.insert(0, ("agreement with measurements", agreement))
    if not rows:
        return '<p class="note">no key numbers (the run ended before its steady window)</p>'
    body = "".join(f'<tr><th>{_e(label)}</th><td class="num">{_e(text)}</td></tr>' for label, text in rows)
    return f'<table class="key-numbers">{body}</table>'


def dissipation_table(summary: dict) -> str:
    """Each mechanism's share of the steady window's losses, largest first (shares below
    :data:`SMALLEST_SHARE` in magnitude left out, and said so)."""
    share = lookup(summary, (_ENERGY, "dissipation_share"))
    if not isinstance(share, dict):
        return ""
    items = sorted(((k, v) for k, v in share.items() if _is_number(v) and abs(v) >= SMALLEST_SHARE),
                   key=lambda kv: -abs(kv[1]))
    if not items:
        return ""
    header = "".join(f"<th>{_e(k.replace('_', ' '))}</th>" for k, _ in items)
    cells = "".join(f'<td class="num">{_e(quantity(v, "%", 100.0))}</td>' for _, v in items)
    small = [k.replace("_", " ") for k, v in share.items() if _is_number(v) and abs(v) < SMALLEST_SHARE]
    note = (f'<p class="note">each below {100.0 * SMALLEST_SHARE:g} %: {_e(", ".join(small))}</p>'
            if small else "")
    return ("<h3>Where the drive work goes (steady window)</h3>"
            f"<table><tr>{header}</tr><tr>{cells}</tr></table>{note}")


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
        window = (f"{quantity(row.get('t_start_s'))} - {quantity(row.get('t_end_s'))}"
                  if row.get("t_start_s") is not None else "-")
        rows.append(f'<tr class="{cls}"><td>{_e(row.get("signal", ""))}</td><td>{_e(row.get("unit", ""))}</td>'
                    + "".join(f'<td class="num">{_e(quantity(row.get(k)))}</td>'
                              for k in ("tic", "paper_tic", "rmse", "max_abs_error", "correlation", "n_samples"))
                    + f'<td>{_e(window)}</td><td class="verdict">{_e(verdict)}</td></tr>')
    header = "".join(f"<th>{_e(h)}</th>" for h in head)
    source = (f'<p class="note">reference {_e(metrics.get("reference_file", ""))} '
              f'(sha256 {_e(metrics.get("reference_sha256", ""))}); {_e(metrics.get("criterion", ""))}; '
              f"RMSE and errors in the reference's unit</p>")
    return f"{source}<table><tr>{header}</tr>{''.join(rows)}</table>"


def _key_value_table(items: Iterable[tuple[str, object]]) -> str:
    rows = "".join(f"<tr><th>{_e(k)}</th><td>{_e(_raw(v))}</td></tr>" for k, v in items)
    return f"<table>{rows}</table>"


def _raw(value: object) -> str:
    """A raw attribute for the folded tables: numbers to 6 significant digits (enough to tell
    runs apart), dicts as ``k = v``, per-side values labelled."""
    if _is_number(value) and not isinstance(value, numbers.Integral):
        return f"{float(value):.6g}"
    if isinstance(value, dict):
        return ", ".join(f"{k} = {_raw(v)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_raw(v) for v in value) + "]"
    return quantity(value)


def figure(path: Path) -> str:
    """A PNG as an embedded ``<figure>`` with its caption (:data:`FIGURE_CAPTIONS`)."""
    data = path.read_bytes()
    if not data.startswith(_PNG_SIGNATURE):
        return f'<p class="note">{_e(path.name)}: not a PNG file, left out</p>'
    uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
    caption = FIGURE_CAPTIONS.get(path.stem, "")
    text = f"{caption} ({path.name})" if caption else path.name
    return f'<figure><img alt="{_e(path.name)}" src="{uri}"><figcaption>{_e(text)}</figcaption></figure>'


def study_section(index: int, rec: Record, base: Path | None = None) -> str:
    """One run: key numbers, warnings, comparison, losses and figures; the raw tables folded."""
    a = rec.attributes
    warnings = rec.summary.get("warnings")
    parts = [f'<section id="run-{index}"><h2>{index + 1}. {_e(rec.name)}</h2>',
             f"<p>{_e(a.get('description', ''))}</p>",
             f'<p class="note">model profile {_e(a.get("model_profile", "-"))}; terrain {_e(_terrain(rec))}; '
             f'{_e(quantity(a.get("elements_per_track")))} elements per track; folder {_e(_folder(rec, base))}</p>',
             "<h3>Key numbers</h3>", key_numbers_table(rec)]
    if isinstance(warnings, list) and warnings:
        parts.append("<ul>" + "".join(f'<li class="warning">{_e(w)}</li>' for w in warnings) + "</ul>")
    if rec.metrics:
        parts += ["<h3>Comparison with measurements</h3>", metrics_table(rec.metrics)]
    parts.append(dissipation_table(rec.summary))
    parts.append("<h3>Figures</h3>")
    parts += [figure(p) for p in rec.figures] or ['<p class="note">no figures</p>']
    parts += ["<details><summary>Setup, provenance, solver effort and the whole summary</summary>",
              "<h4>Setup</h4>", _key_value_table((k, a[k]) for k in SETUP_KEYS if k in a),
              "<h4>Provenance</h4>", _key_value_table((k, a[k]) for k in PROVENANCE_KEYS if k in a),
              "<h4>Wall time and solver effort</h4>", _key_value_table((k, a[k]) for k in EFFORT_KEYS if k in a),
              "<h4>summary.json</h4>", _key_value_table(rec.summary.items()), "</details>"]
    if not rec.metrics:
        parts.append('<p class="note">not compared with measurements (bunker-exudyn run STUDY --reference REF.csv)</p>')
    parts.append("</section>")
    return "\n".join(p for p in parts if p)


def render_report(records: list[Record], title: str | None = None, base: Path | None = None) -> str:
    """The HTML text of the report (self-contained). ``title`` defaults to :func:`report_title`;
    folders are shown relative to ``base`` (the report's folder) where they lie under it."""
    title = title or report_title(records)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    body = [f"<h1>{_e(title)}</h1>",
            f'<p class="note">generated {_e(stamp)}; paper: Febbraro et al., Comput. Electron. Agric. 230 (2025) '
            f"109921; TIC = Theil's inequality coefficient, eq. (6), TIC &lt; 0.3 = good agreement; steady values "
            f"are means over each run's steady window; per-side values are right, left</p>",
            "<h2>Overview</h2>", overview(records, base)]
    body += [study_section(i, rec, base) for i, rec in enumerate(records)]
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_e(title)}</title><style>{_STYLE}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
