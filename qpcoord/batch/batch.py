"""Batch runs: many scenario files, one or more updates, one set of tables.

Every (scenario, update) is one task. A worker loads nothing but the task, solves it, writes the
run's folder atomically (``summary.json`` holds the run's table rows) and returns the rows. The
tables are then built from those rows in a fixed order, so that they are the same whatever the
backend, the worker count or the order in which tasks finished -- but for the columns that
measure wall-clock time (``cycle_ms_*``, ``wall_s``). A task that is invalid, raises, times out or
kills its worker becomes a row with its error; the others complete. With ``resume`` a task whose
folder is complete is not run again: its rows are read back from its ``summary.json``.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from qpcoord.batch.executors import DaskExecutor, Executor, LocalPool
from qpcoord.errors import QpcoordError, RunTimeout, ScenarioError, UnsupportedError
from qpcoord.output.files import save_run, write_tables
from qpcoord.results.run import RUN_COLUMNS, run_key
from qpcoord.run.simulate import solve
from qpcoord.scenario import Scenario, load_scenario

SCENARIO_SUFFIXES = (".yaml", ".yml")
#: Wall-clock columns: measurements that differ between otherwise identical runs.
TIMING_COLUMNS = ("cycle_ms_median", "cycle_ms_p95", "wall_s")


def collect_files(paths: Iterable[str | Path]) -> list[Path]:
    """Scenario files named directly, or found recursively under named folders, in sorted order."""
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            files.extend(
                sorted(f for f in p.rglob("*") if f.suffix in SCENARIO_SUFFIXES and f.is_file())
            )
        elif p.exists():
            files.append(p)
        else:
            raise ScenarioError(str(p), "", "no such file or directory")
    return files


@dataclass(frozen=True)
class Task:
    """One run of a batch."""

    source: str
    scenario: Scenario
    update: str
    out_dir: str
    plot: bool = True
    animate: bool = False
    timeout_s: float | None = None
    #: Also write the run's page (``view.html``, :mod:`qpcoord.output.viewer`).
    html: bool = False
    #: Show the run's own progress on the terminal (simulated time, robots home, elapsed).
    progress: bool = False

    @property
    def folder(self) -> Path:
        return Path(self.out_dir) / self.scenario.name / self.update


@dataclass(frozen=True)
class TaskOutcome:
    """What a task produced: its rows, or its error (``kind`` is ``invalid`` or ``failed``)."""

    task: Task
    run_row: dict[str, Any]
    robot_rows: list[dict[str, Any]]
    kind: str = "ok"

    @property
    def error(self) -> str:
        return str(self.run_row.get("error", ""))


def _error_row(scenario: str, update: str, message: str) -> dict[str, Any]:
    return {"scenario": scenario, "update": update, "success": False, "error": message}


def run_progress(task: Task) -> Callable[[float, int, int], None]:
    """A line on the terminal, rewritten as the run goes: its simulated time of the limit,
    robots home, time elapsed."""
    start, limit = time.perf_counter(), task.scenario.time.limit
    what = f"{task.scenario.name} [{task.update}]"

    def show(t_s: float, home: int, robots: int) -> None:
        elapsed = time.perf_counter() - start
        sys.stderr.write(f"\r{what}: t = {t_s:.0f} of {limit:.0f} s, {home}/{robots} home, "
                         f"{elapsed:.0f} s ")  # fmt: skip
        sys.stderr.flush()

    return show


def run_task(task: Task) -> TaskOutcome:
    """Solve one task and write its folder; errors become an error outcome, never an exception."""
    name = task.scenario.name
    try:
        progress = run_progress(task) if task.progress else None
        result = solve(task.scenario, task.update, timeout_s=task.timeout_s, progress=progress)
        if progress is not None:
            sys.stderr.write("\n")
        save_run(result, task.out_dir, plot=task.plot, animate=task.animate, html=task.html)
    except UnsupportedError as err:
        return TaskOutcome(task, _error_row(name, task.update, str(err)), [], "invalid")
    except RunTimeout as err:
        return TaskOutcome(task, _error_row(name, task.update, str(err)), [], "failed")
    except QpcoordError as err:
        return TaskOutcome(task, _error_row(name, task.update, str(err)), [], "failed")
    except Exception as err:  # one broken run must not lose the batch
        last = traceback.extract_tb(err.__traceback__)[-1]
        where = f"{Path(last.filename).name}:{last.lineno}"
        message = f"internal error: {type(err).__name__}: {err} ({where})"
        return TaskOutcome(task, _error_row(name, task.update, message), [], "failed")
    return TaskOutcome(task, result.run_row(), result.robot_rows())


def _crashed(task: Task, why: str) -> TaskOutcome:
    return TaskOutcome(
        task, _error_row(task.scenario.name, task.update, f"internal error: {why}"), [], "failed"
    )


def _from_json(value: Any) -> Any:
    return math.nan if value is None else value


def completed(task: Task) -> tuple[TaskOutcome | None, str]:
    """The outcome stored in a task's complete folder and ``""``, or ``None`` and why it must
    run again (``""`` when it never ran)."""
    summary = task.folder / "summary.json"
    if not summary.is_file():
        return None, ""
    try:
        data = json.loads(summary.read_text())
        run_row = {k: _from_json(data["run"].get(k)) for k in RUN_COLUMNS}
        run_row["error"] = ""
        robot_rows = [{k: _from_json(v) for k, v in row.items()} for row in data["robots"]]
        stored_key = data.get("key")
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None, "its summary.json is unreadable"
    if stored_key != run_key(task.scenario, task.update):
        return None, "the scenario, the update or qpcoord changed since it ran"
    return TaskOutcome(task, run_row, robot_rows), ""


def _remove_leftovers(out_dir: Path) -> None:
    """Temporary run folders of an interrupted batch (``<scenario>/.<update>-*``)."""
    if out_dir.is_dir():
        for tmp in out_dir.glob("*/.*-*"):
            if tmp.is_dir():
                shutil.rmtree(tmp, ignore_errors=True)


@dataclass
class BatchOutcome:
    """Rows of the tables and what went wrong."""

    run_rows: list[dict[str, Any]] = field(default_factory=list)
    robot_rows: list[dict[str, Any]] = field(default_factory=list)
    invalid: int = 0
    failed: int = 0
    resumed: int = 0

    @property
    def exit_code(self) -> int:
        """0 all ran, 1 an internal failure, 2 invalid input."""
        return 1 if self.failed else (2 if self.invalid else 0)

    def add(self, outcome: TaskOutcome) -> None:
        self.run_rows.append(outcome.run_row)
        self.robot_rows.extend(outcome.robot_rows)
        if outcome.kind == "invalid":
            self.invalid += 1
        elif outcome.kind == "failed":
            self.failed += 1


class Progress:
    """A bar on a terminal (runs done of all, failed, elapsed, estimated time left), one line per
    finished run otherwise."""

    def __init__(self, total: int, log: Callable[[str], None], tty: bool) -> None:
        self.total, self.done, self.failed, self.log, self.tty = total, 0, 0, log, tty
        self.start = time.perf_counter()

    def bar(self, width: int = 30) -> str:
        elapsed = time.perf_counter() - self.start
        filled = width * self.done // max(self.total, 1)
        left = elapsed / self.done * (self.total - self.done) if self.done else float("nan")
        eta = f"{left:.0f} s" if math.isfinite(left) else "?"
        return (
            f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} done, "
            f"{self.failed} failed, {elapsed:.0f} s, about {eta} left"
        )

    def __call__(self, outcome: TaskOutcome) -> None:
        self.done += 1
        self.failed += bool(outcome.error)
        row = outcome.run_row
        what = f"{row['scenario']} [{row['update']}]"
        if outcome.error:
            line = f"{what}: error: {outcome.error}"
        else:
            line = (
                f"{what}: success={row['success']} collisions={row['collisions']} "
                f"min_clearance={row['min_clearance_m']:.3f} m makespan={row['makespan_s']:.1f} s "
                f"wall={row['wall_s']:.2f} s"
            )
        if self.tty:
            sys.stderr.write(f"\r{self.bar()} ")
            if outcome.error:
                sys.stderr.write("\n" + line + "\n")
            if self.done == self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()
        else:
            self.log(f"[{self.done}/{self.total}] {line}")


def make_executor(workers: int | None, scheduler: str | None, dask_local: int | None) -> Executor:
    if scheduler is not None:
        return DaskExecutor(scheduler=scheduler)
    if dask_local is not None:
        return DaskExecutor(local_workers=dask_local)
    return LocalPool(workers or os.cpu_count() or 1)


def run_batch(
    files: list[Path],
    out_dir: str | Path,
    updates: list[str] | None = None,
    *,
    plot: bool = True,
    animate: bool = False,
    html: bool = False,
    executor: Executor | None = None,
    timeout_s: float | None = None,
    resume: bool = False,
    log: Callable[[str], None] = lambda line: print(line, file=sys.stderr),
    tty: bool | None = None,
    each_run: bool = False,
) -> BatchOutcome:
    """Solve every file with every update (default: each scenario's own) and write the tables.
    ``each_run``: on a terminal, show every run's own progress as it goes (``qpcoord solve``)."""
    terminal = sys.stderr.isatty() if tty is None else tty
    out = Path(out_dir)
    outcome = BatchOutcome()
    tasks: list[Task] = []
    names: dict[str, Path] = {}
    for f in files:
        try:
            scenario = load_scenario(f)
            if scenario.name in names:
                raise ScenarioError(
                    str(f),
                    "name",
                    f"scenario name {scenario.name!r} is also used by {names[scenario.name]}",
                )
        except ScenarioError as err:
            log(f"error: {err}")
            outcome.invalid += 1
            outcome.run_rows.append(_error_row(str(f), ",".join(updates or []), str(err)))
            continue
        names[scenario.name] = f
        for update in updates or [scenario.method.update]:
            tasks.append(Task(str(f), scenario, update, str(out), plot, animate, timeout_s,
                              html=html, progress=each_run and terminal))  # fmt: skip

    _remove_leftovers(out)
    to_run: list[Task] = []
    for task in tasks:
        stored, why = completed(task) if resume else (None, "")
        if stored is not None:
            outcome.add(stored)
            outcome.resumed += 1
        else:
            if why:
                log(f"resume: {task.scenario.name} [{task.update}] runs again: {why}")
            to_run.append(task)
    if resume and outcome.resumed:
        log(f"resume: {outcome.resumed} run(s) complete in {out}, {len(to_run)} to run")

    if to_run:
        own = executor is None
        executor = executor or make_executor(1 if len(to_run) == 1 else None, None, None)
        progress = Progress(len(to_run), log, terminal)
        reported: set[tuple[str, str]] = set()
        try:
            for result in executor.run(run_task, to_run, _crashed):
                outcome.add(result)
                progress(result)
                reported.add((result.task.scenario.name, result.task.update))
        except BaseException:
            # Interrupted: keep every run that completed, leave only complete run folders.
            _remove_leftovers(out)
            for task in to_run:
                stored, _ = completed(task)
                if stored is not None and (task.scenario.name, task.update) not in reported:
                    outcome.add(stored)
            write_tables(out, outcome.run_rows, outcome.robot_rows)
            raise
        finally:
            if own:
                executor.close()
    write_tables(out, outcome.run_rows, outcome.robot_rows)
    return outcome
