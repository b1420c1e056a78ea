"""Files of a run and of a batch: the run folder, the tables; every one written atomically.

A run's folder is filled under a temporary name and renamed into place, and tables are written
to a temporary file and renamed, so a reader never sees half of one. The temporary names are
made like any other file and folder, so what lands has the permissions the user's umask gives
(``tempfile``'s would be private to the user: 0600 and 0700).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import uuid
from pathlib import Path
from typing import Any

import numpy as np

from qpcoord.geometry import Array
from qpcoord.results.run import ROBOT_COLUMNS, RUN_COLUMNS, RunResult, run_key


def run_arrays(result: RunResult) -> dict[str, Array]:
    """What ``trajectory.npz`` holds: samples, chord snapshots, times, the layer's events."""
    arrays: dict[str, Array] = {
        "time_s": result.times_s,
        "poses": result.poses,
        "chord_time_s": result.chord_times_s,
        "chords": result.chords,
        "cycle_ms": result.cycle_ms,
        "safety_ms": result.safety_ms,
        "robots": np.array(result.robot_names),
        **{f"arm_joints_{name}": q for name, q in result.arm_joints.items()},
        **{f"planned_{name}": q for name, q in result.planned_configurations.items()},
    }
    if result.safety_events is not None:
        arrays["safety_events"] = result.safety_events
    return arrays


def run_summary(result: RunResult) -> dict[str, Any]:
    """What ``summary.json`` holds: the run's key, its table rows and its scenario."""
    summary = {
        "key": run_key(result.scenario, result.update),
        "run": result.run_row(),
        "robots": result.robot_rows(),
        "scenario": result.scenario.model_dump(),
    }
    return dict(_jsonable(summary))


def save_run(
    result: RunResult,
    out_dir: str | Path,
    *,
    plot: bool = True,
    animate: bool = False,
    html: bool = False,
) -> Path:
    """Write ``<out_dir>/<scenario>/<update>/`` atomically and return that folder (``html``:
    with ``view.html``, the run's page of :mod:`qpcoord.output.viewer`)."""
    final = Path(out_dir) / result.scenario.name / result.update
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temporary(final.parent, result.update)
    tmp.mkdir()
    try:
        arrays = run_arrays(result)
        np.savez_compressed(tmp / "trajectory.npz", allow_pickle=False, **arrays)
        summary = run_summary(result)
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if html:
            from qpcoord.output.viewer import view_html

            (tmp / "view.html").write_text(view_html(summary, arrays), encoding="utf-8")
        if plot:
            import matplotlib.pyplot as plt

            plt.close(result.plot(tmp / "paths.png"))
            if result.arm_joints:
                from qpcoord.output.plots_arm import plot_arm_views, plot_plan_vs_executed

                for robot in result.arm_joints:
                    fig = plot_arm_views(result, robot)
                    fig.savefig(tmp / f"arm_views_{robot}.png", dpi=110)
                    plt.close(fig)
                    fig = plot_plan_vs_executed(result, robot)
                    fig.savefig(tmp / f"plan_vs_executed_{robot}.png", dpi=110)
                    plt.close(fig)
        if animate:
            from qpcoord.output.plots_paths import animate as make_gif

            make_gif(result, tmp / "motion.gif")
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    return value


def format_cell(value: Any) -> str:
    """Table cell text: fixed decimals for floats, empty for NaN."""
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, float | np.floating):
        value = float(value)
        if math.isnan(value):
            return ""
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        if abs(value) >= 1e4:
            return f"{value:.4g}"
        if 0.0 < abs(value) < 1e-3:
            return f"{value:.2e}"
        return f"{value:.4f}".rstrip("0").rstrip(".") or "0"
    return str(value)


def _temporary(parent: Path, name: str) -> Path:
    """A hidden name in ``parent`` that no other writer uses (processes and threads alike)."""
    return parent / f".{name}-{uuid.uuid4().hex}"


def write_view(run_dir: str | Path, out: str | Path | None = None) -> Path:
    """Write the page of the run in ``run_dir`` (:mod:`qpcoord.output.viewer`) to ``out``
    (default ``run_dir/view.html``), atomically; return its path."""
    from qpcoord.output.viewer import read_run, view_html

    summary, arrays = read_run(run_dir)
    path = Path(out) if out is not None else Path(run_dir) / "view.html"
    _atomic_write(path, view_html(summary, arrays))
    return path


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temporary(path.parent, path.name)
    try:
        with tmp.open("x", encoding="utf-8", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def csv_text(rows: list[dict[str, Any]], columns: tuple[str, ...]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([format_cell(row.get(c, "")) for c in columns])
    return buf.getvalue()


def markdown_text(rows: list[dict[str, Any]], columns: tuple[str, ...]) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "|".join("---" for _ in columns) + "|"]
    for row in rows:
        lines.append("| " + " | ".join(format_cell(row.get(c, "")) for c in columns) + " |")
    return "\n".join(lines) + "\n"


def _key(row: dict[str, Any]) -> tuple[str, str]:
    return (str(row["scenario"]), str(row["update"]))


def read_table(path: Path) -> list[dict[str, Any]]:
    """The rows of a table written by :func:`write_tables`, as text; none if it is missing."""
    if not path.is_file():
        return []
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def write_tables(
    out_dir: str | Path, run_rows: list[dict[str, Any]], robot_rows: list[dict[str, Any]]
) -> None:
    """``runs.csv``, ``runs.md`` and ``robots.csv`` in ``out_dir``, sorted by scenario, update.

    Rows already in ``out_dir`` for other (scenario, update) pairs are kept, so a later run
    into the same folder -- even one of a file that turns out invalid -- loses no earlier row.
    """
    out = Path(out_dir)
    mine = {_key(r) for r in run_rows}
    run_rows = [r for r in read_table(out / "runs.csv") if _key(r) not in mine] + run_rows
    robot_rows = [r for r in read_table(out / "robots.csv") if _key(r) not in mine] + robot_rows

    def key(r: dict[str, Any]) -> tuple[str, str, str]:
        return (str(r["scenario"]), str(r["update"]), str(r.get("robot", "")))

    runs = sorted(run_rows, key=key)
    robots = sorted(robot_rows, key=key)
    _atomic_write(out / "runs.csv", csv_text(runs, RUN_COLUMNS))
    _atomic_write(out / "runs.md", markdown_text(runs, RUN_COLUMNS))
    _atomic_write(out / "robots.csv", csv_text(robots, ROBOT_COLUMNS))
