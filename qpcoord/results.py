"""Results: the ``RunResult`` of one run, its files, and the batch tables.

Files are written atomically: a run's folder is filled under a temporary name and renamed into
place, and tables are written to a temporary file and renamed, so a reader never sees half of
one.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from qpcoord.geometry import Array
from qpcoord.metrics import RobotMetrics, RunMetrics
from qpcoord.scenario.schema import Scenario

if TYPE_CHECKING:
    from matplotlib.figure import Figure

RUN_COLUMNS = (
    "scenario", "update", "success", "collisions", "min_clearance_m", "makespan_s",
    "path_ratio_mean", "path_ratio_max", "jerk_mean", "ee_line_dev_max_m", "cycle_ms_median",
    "cycle_ms_p95", "solver_failures", "wall_s", "error",
)  # fmt: skip
ROBOT_COLUMNS = (
    "scenario", "update", "robot", "model", "priority", "reached", "time_to_goal_s",
    "path_length_m", "path_ratio", "min_clearance_m", "jerk", "ee_line_dev_max_m",
    "tracking_err_max_m", "ee_plan_dev_max_m",
)  # fmt: skip


@dataclass(frozen=True)
class RunResult:
    """Everything one run produced.

    Attributes:
        times_s: (T,) sample times.
        poses: (T, R, 3) base poses ``x, y, theta`` of every robot, in scenario order.
        chord_times_s: (S,) times of the chord snapshots.
        chords: (S, R, M+2, 2) chord snapshots.
        cycle_ms: (T-1,) compute time of the chord updates of each sampling time.
        arm_joints: per manipulator (by robot name), its arm joints at every sample (T, n).
        planned_configurations: per manipulator, the configuration its plan had for every
            sample (T, 3 + n); the executed one where the robot follows its chord itself.
    """

    scenario: Scenario
    update: str
    times_s: Array
    poses: Array
    chord_times_s: Array
    chords: Array
    cycle_ms: Array
    solver_failures: int
    metrics: RunMetrics
    robot_metrics: list[RobotMetrics]
    wall_s: float
    arm_joints: dict[str, Array] = field(default_factory=dict)
    planned_configurations: dict[str, Array] = field(default_factory=dict)

    @property
    def robot_names(self) -> list[str]:
        return [r.name for r in self.scenario.robots]

    def trajectory(self, robot: str) -> Array:
        """(T, 3) poses of one robot."""
        return np.asarray(self.poses[:, self.robot_names.index(robot)])

    def configurations(self, robot: str) -> Array:
        """(T, 3 + n) base poses and arm joints of a manipulator."""
        return np.hstack([self.trajectory(robot), self.arm_joints[robot]])

    def run_row(self) -> dict[str, Any]:
        cyc = self.cycle_ms if self.cycle_ms.size else np.array([np.nan])
        return {
            "scenario": self.scenario.name,
            "update": self.update,
            **asdict(self.metrics),
            "cycle_ms_median": float(np.median(cyc)),
            "cycle_ms_p95": float(np.percentile(cyc, 95)),
            "solver_failures": self.solver_failures,
            "wall_s": self.wall_s,
            "error": "",
        }

    def robot_rows(self) -> list[dict[str, Any]]:
        rows = []
        for spec, rm in zip(self.scenario.robots, self.robot_metrics, strict=True):
            row = asdict(rm)
            row["robot"] = row.pop("name")
            rows.append(
                {"scenario": self.scenario.name, "update": self.update, "model": spec.model,
                 "priority": spec.priority, **row}
            )  # fmt: skip
        return rows

    def plot(self, path: str | Path | None = None) -> Figure:
        """The paper-style figure of the paths; saved to ``path`` when given."""
        from qpcoord.plots import plot_paths

        fig = plot_paths(self)
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig

    def save(self, out_dir: str | Path, *, plot: bool = True, animate: bool = False) -> Path:
        """Write ``<out_dir>/<scenario>/<update>/`` atomically and return that folder."""
        final = Path(out_dir) / self.scenario.name / self.update
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{self.update}-", dir=final.parent))
        try:
            arrays: dict[str, Array] = {
                "time_s": self.times_s,
                "poses": self.poses,
                "chord_time_s": self.chord_times_s,
                "chords": self.chords,
                "cycle_ms": self.cycle_ms,
                "robots": np.array(self.robot_names),
                **{f"arm_joints_{name}": q for name, q in self.arm_joints.items()},
                **{f"planned_{name}": q for name, q in self.planned_configurations.items()},
            }
            np.savez_compressed(tmp / "trajectory.npz", allow_pickle=False, **arrays)
            summary = {
                "run": self.run_row(),
                "robots": self.robot_rows(),
                "scenario": self.scenario.model_dump(),
            }
            (tmp / "summary.json").write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
            if plot:
                import matplotlib.pyplot as plt

                plt.close(self.plot(tmp / "paths.png"))
                if self.arm_joints:
                    from qpcoord.plots_arm import plot_arm_views, plot_plan_vs_executed

                    for robot in self.arm_joints:
                        fig = plot_arm_views(self, robot)
                        fig.savefig(tmp / f"arm_views_{robot}.png", dpi=110)
                        plt.close(fig)
                        fig = plot_plan_vs_executed(self, robot)
                        fig.savefig(tmp / f"plan_vs_executed_{robot}.png", dpi=110)
                        plt.close(fig)
            if animate:
                from qpcoord.plots import animate as make_gif

                make_gif(self, tmp / "motion.gif")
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


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}-", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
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


def write_tables(
    out_dir: str | Path, run_rows: list[dict[str, Any]], robot_rows: list[dict[str, Any]]
) -> None:
    """``runs.csv``, ``runs.md`` and ``robots.csv`` in ``out_dir``, sorted by scenario, update."""
    out = Path(out_dir)

    def key(r: dict[str, Any]) -> tuple[str, str, str]:
        return (str(r["scenario"]), str(r["update"]), str(r.get("robot", "")))

    runs = sorted(run_rows, key=key)
    robots = sorted(robot_rows, key=key)
    _atomic_write(out / "runs.csv", csv_text(runs, RUN_COLUMNS))
    _atomic_write(out / "runs.md", markdown_text(runs, RUN_COLUMNS))
    _atomic_write(out / "robots.csv", csv_text(robots, ROBOT_COLUMNS))
