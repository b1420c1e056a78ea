"""Batch runs: many scenario files, one or more updates, one set of tables.

A scenario that is invalid or that fails inside the run gives a row with its error and does not
stop the others; every run's folder and every table is written atomically.
"""

from __future__ import annotations

import sys
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from qpcoord.coordinator import solve
from qpcoord.errors import QpcoordError, ScenarioError, UnsupportedError
from qpcoord.results import write_tables
from qpcoord.scenario import Scenario, load_scenario

SCENARIO_SUFFIXES = (".yaml", ".yml")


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


@dataclass
class BatchOutcome:
    """Rows of the tables and what went wrong."""

    run_rows: list[dict[str, Any]] = field(default_factory=list)
    robot_rows: list[dict[str, Any]] = field(default_factory=list)
    invalid: int = 0
    failed: int = 0

    @property
    def exit_code(self) -> int:
        """0 all ran, 1 an internal failure, 2 invalid input."""
        return 1 if self.failed else (2 if self.invalid else 0)


def _error_row(scenario: str, update: str, message: str) -> dict[str, Any]:
    return {"scenario": scenario, "update": update, "success": False, "error": message}


def run_batch(
    files: list[Path],
    out_dir: str | Path,
    updates: list[str] | None = None,
    *,
    plot: bool = True,
    animate: bool = False,
    log: Callable[[str], None] = lambda line: print(line, file=sys.stderr),
) -> BatchOutcome:
    """Solve every file with every update (default: each scenario's own) and write the tables."""
    outcome = BatchOutcome()
    scenarios: list[tuple[Path, Scenario]] = []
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
        scenarios.append((f, scenario))
    for f, scenario in scenarios:
        for update in updates or [scenario.method.update]:
            try:
                result = solve(scenario, update)
                result.save(out_dir, plot=plot, animate=animate)
            except UnsupportedError as err:
                log(f"error: {f}: method.update: {err}")
                outcome.invalid += 1
                outcome.run_rows.append(_error_row(scenario.name, update, str(err)))
                continue
            except QpcoordError as err:
                log(f"error: {f}: {err}")
                outcome.failed += 1
                outcome.run_rows.append(_error_row(scenario.name, update, str(err)))
                continue
            except Exception as err:  # one broken run must not lose the batch
                last = traceback.extract_tb(err.__traceback__)[-1]
                where = f"{Path(last.filename).name}:{last.lineno}"
                message = f"internal error: {type(err).__name__}: {err} ({where})"
                log(f"error: {f}: {update}: {message}")
                outcome.failed += 1
                outcome.run_rows.append(_error_row(scenario.name, update, message))
                continue
            row = result.run_row()
            outcome.run_rows.append(row)
            outcome.robot_rows.extend(result.robot_rows())
            log(
                f"{scenario.name} [{update}]: success={row['success']} "
                f"collisions={row['collisions']} min_clearance={row['min_clearance_m']:.3f} m "
                f"makespan={row['makespan_s']:.1f} s wall={row['wall_s']:.2f} s"
            )
    write_tables(out_dir, outcome.run_rows, outcome.robot_rows)
    return outcome
