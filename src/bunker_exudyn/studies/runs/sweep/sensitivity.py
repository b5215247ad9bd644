"""Tables and the sensitivity ranking of a finished sweep (Spearman rank correlation), and their plots.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bunker_exudyn.studies.runs.sweep.ledger import write_atomic
from bunker_exudyn.studies.runs.sweep.spec import STUDY_OPTIONS, SweepSpec
from bunker_exudyn.io.safe_files import save_figure


def sweep_table(spec: SweepSpec, finished: Mapping[int, Mapping[str, Any]]) -> Any:
    """One row per point: point, status, wall time, varied values, metric columns, result file.

    Unfinished points have status ``not finished`` and empty metrics.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd
    rows = []
    for index, values in enumerate(spec.points):
        record = finished.get(index, {})
        row = {"point": index, "status": record.get("status", "not finished"),
               "wall_time_s": record.get("wall_time_s"), **values}
        row.update({k: (math.nan if v is None else v) for k, v in (record.get("metrics") or {}).items()})
        row["result"] = record.get("result")
        rows.append(row)
    table = pd.DataFrame(rows)
    columns = ["point", "status", "wall_time_s"] + [v.path for v in spec.variables]
    fixed = [m.column for m in spec.metrics]
    extra = sorted(c for c in table.columns if c not in columns + fixed + ["result"])  # dict-valued metrics
    for column in fixed:
        if column not in table.columns and not any(c.startswith(column + ".") for c in extra):
            table[column] = math.nan
    metric_columns = [c for c in fixed if c in table.columns] + extra
    return table[columns + metric_columns + ["result"]]


def metric_columns(spec: SweepSpec, table: Any) -> list[str]:
    """The metric columns of a :func:`sweep_table`. [-]"""
    fixed = ["point", "status", "wall_time_s", "result"] + [v.path for v in spec.variables]
    return [c for c in table.columns if c not in fixed]


def write_tables(table: Any, out: Path) -> list[Path]:
    """Write a :func:`sweep_table` as ``sweep.csv`` and ``sweep.jsonl`` (atomically); returns their paths."""
    paths = [out / "sweep.csv", out / "sweep.jsonl"]
    write_atomic(paths[0], table.to_csv(index=False))
    write_atomic(paths[1], table.to_json(orient="records", lines=True).rstrip("\n") + "\n")
    return paths


def sensitivity_table(table: Any, parameters: Sequence[str], metrics: Sequence[str]) -> Any:
    """Spearman rank correlation of every metric with every numeric varied quantity.

    Over the completed points with a finite metric value; rho is NaN with fewer than 3 such
    points or a constant column. ``rank`` orders the quantities by |rho| within each metric
    (1 = most influential).

    Returns
    -------
    pandas.DataFrame
        Columns metric, parameter, spearman_rho [-], p_value [-], n [-], rank [-].
    """
    import pandas as pd
    from scipy.stats import spearmanr
    done = table[table["status"] == "completed"]
    rows = []
    for metric in metrics:
        for parameter in parameters:
            x = pd.to_numeric(done[parameter], errors="coerce")
            y = pd.to_numeric(done[metric], errors="coerce")
            ok = np.isfinite(x.to_numpy(dtype=float)) & np.isfinite(y.to_numpy(dtype=float))
            rho = p_value = math.nan
            if ok.sum() >= 3 and x[ok].nunique() > 1 and y[ok].nunique() > 1:
                rho, p_value = (float(v) for v in spearmanr(x[ok], y[ok]))
            rows.append({"metric": metric, "parameter": parameter, "spearman_rho": rho, "p_value": p_value,
                         "n": int(ok.sum())})
    result = pd.DataFrame(rows, columns=["metric", "parameter", "spearman_rho", "p_value", "n"])
    result["rank"] = result.groupby("metric")["spearman_rho"].transform(
        lambda r: r.abs().rank(ascending=False, method="min"))
    return result


def write_report(spec: SweepSpec, table: Any, out: Path) -> list[Path]:
    """Plots of each metric against each varied quantity, and the sensitivity ranking (PNG + CSV)."""
    metrics = metric_columns(spec, table)
    numeric = [v.path for v in spec.variables if v.target != "option" or STUDY_OPTIONS[v.path].kind in ("int", "float")]
    sens = sensitivity_table(table, numeric, metrics)
    paths = [out / "sensitivity.csv", out / "metrics_vs_parameters.png", out / "sensitivity.png"]
    write_atomic(paths[0], sens.to_csv(index=False))
    _plot_scatter(table, [v.path for v in spec.variables], metrics, paths[1])
    _plot_sensitivity(sens, paths[2])
    return paths


def _save_figure(fig: Any, path: Path) -> None:
    save_figure(fig, path, dpi=110)


def _plot_scatter(table: Any, parameters: Sequence[str], metrics: Sequence[str], path: Path) -> None:
    """Grid of panels: one row per metric, one column per varied quantity; completed points only."""
    import pandas as pd
    from matplotlib.figure import Figure
    done = table[table["status"] == "completed"]
    rows, cols = max(len(metrics), 1), len(parameters)
    fig = Figure(figsize=(3.2 * cols + 0.6, 2.4 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    for i, metric in enumerate(metrics or ["(no metric)"]):
        for j, parameter in enumerate(parameters):
            ax = axes[i, j]
            y = pd.to_numeric(done[metric], errors="coerce") if metric in done.columns else pd.Series(dtype=float)
            if y.notna().any():
                ax.plot(done[parameter].astype(str) if done[parameter].dtype == object else done[parameter], y, "o", ms=4)
            else:
                ax.text(0.5, 0.5, "no value", transform=ax.transAxes, ha="center", va="center", color="0.5")
            ax.set_xlabel(parameter if i == rows - 1 else "", fontsize=8)
            ax.set_ylabel(metric if j == 0 else "", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
    fig.suptitle(f"metrics against varied quantities ({len(done)} completed points)", fontsize=10)
    _save_figure(fig, path)


def _plot_sensitivity(sens: Any, path: Path) -> None:
    """One bar panel per metric: Spearman rho of each quantity, largest |rho| on top."""
    from matplotlib.figure import Figure
    metrics = list(dict.fromkeys(sens["metric"]))
    fig = Figure(figsize=(7.0, 0.4 + 1.6 * max(len(metrics), 1)), layout="constrained")
    axes = fig.subplots(max(len(metrics), 1), 1, squeeze=False)[:, 0]
    for ax, metric in zip(axes, metrics):
        part = sens[sens["metric"] == metric].sort_values("spearman_rho", key=lambda r: r.abs().fillna(-1))
        ax.barh(part["parameter"], part["spearman_rho"].fillna(0.0), color=["C0" if v >= 0 else "C3" for v in
                                                                               part["spearman_rho"].fillna(0.0)])
        for k, (rho, n) in enumerate(zip(part["spearman_rho"], part["n"])):
            if not np.isfinite(rho):
                ax.text(0.02, k, f"n/a (n = {n})", va="center", fontsize=7, color="0.4")
        ax.set_xlim(-1.0, 1.0)
        ax.axvline(0.0, color="k", lw=0.5)
        ax.set_title(metric, fontsize=9)
        ax.tick_params(labelsize=7)
    axes[-1].set_xlabel("Spearman rank correlation rho [-]")
    _save_figure(fig, path)
