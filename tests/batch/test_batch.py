"""Batch runs at scale: backends agree, a killed batch resumes exactly, failures are rows."""

from __future__ import annotations

import csv
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from qpcoord.batch.batch import TIMING_COLUMNS, BatchOutcome, collect_files, run_batch
from qpcoord.batch.executors import DaskExecutor, LocalPool
from qpcoord.run import simulate
from qpcoord.scenario.generate import write
from tests.conftest import PAPER


def _table(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return [
            {k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in csv.DictReader(f)
        ]


def _tables(out: Path) -> tuple[list[dict[str, str]], list[dict[str, str]]]:
    return _table(out / "runs.csv"), _table(out / "robots.csv")


@pytest.fixture(scope="module")
def small_set(tmp_path_factory: pytest.TempPathFactory) -> Path:
    src = tmp_path_factory.mktemp("scenarios")
    for name in ("fig7_basic.yaml", "fig8_first.yaml", "fig9_second.yaml"):
        shutil.copy(PAPER / name, src / name)
    return src


def _run(src: Path, out: Path, **kwargs: Any) -> None:
    outcome = run_batch(
        collect_files([src]), out, ["force", "qp"], plot=False, log=lambda _: None, **kwargs
    )
    assert outcome.exit_code == 0


def _run_force(src: Path, out: Path) -> BatchOutcome:
    return run_batch(
        collect_files([src]), out, ["force"], plot=False, executor=LocalPool(2), log=lambda _: None
    )


def test_dask_local_cluster_pool_and_one_worker_give_the_same_tables(
    small_set: Path, tmp_path: Path
) -> None:
    _run(small_set, tmp_path / "one", executor=LocalPool(1))
    _run(small_set, tmp_path / "pool", executor=LocalPool(2))
    dask = DaskExecutor(local_workers=2)
    try:
        _run(small_set, tmp_path / "dask", executor=dask)
    finally:
        dask.close()
    reference = _tables(tmp_path / "one")
    assert len(reference[0]) == 6 and len(reference[1]) == 12
    assert _tables(tmp_path / "pool") == reference
    assert _tables(tmp_path / "dask") == reference


def test_sigkill_halfway_then_resume_gives_the_uninterrupted_tables(tmp_path: Path) -> None:
    src = tmp_path / "in"
    for seed in range(6):
        write("random", 2, seed, src, model="xavier")
    full = tmp_path / "full"
    assert (
        subprocess.run(
            [
                sys.executable,
                "-m",
                "qpcoord.cli",
                "batch",
                str(src),
                "--out",
                str(full),
                "--workers",
                "1",
            ],
            capture_output=True,
        ).returncode
        == 0
    )

    out = tmp_path / "killed"
    cmd = [
        sys.executable,
        "-m",
        "qpcoord.cli",
        "batch",
        str(src),
        "--out",
        str(out),
        "--workers",
        "1",
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    deadline = time.monotonic() + 120
    while len(list(out.glob("*/force/summary.json"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(list(out.glob("*/force/summary.json")))
    assert 3 <= done < 6, done
    assert not (out / "runs.csv").exists()  # tables are written once, at the end

    resumed = subprocess.run([*cmd, "--resume"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert f"resume: {done} run(s) complete" in resumed.stderr
    assert _tables(out) == _tables(full)
    assert not list(out.glob("*/.*"))  # no temporary leftovers of the killed run


def _patch_solve(monkeypatch: pytest.MonkeyPatch, before: Callable[[str], float | None]) -> None:
    """Make the batch's ``solve`` call ``before(scenario name)`` first; it may return a timeout.

    Forked pool workers inherit the patched module.
    """
    original = simulate.solve

    def patched(scenario, update=None, *, timeout_s=None, **kwargs):  # type: ignore[no-untyped-def]
        timeout_s = before(scenario.name) or timeout_s
        return original(scenario, update, timeout_s=timeout_s, **kwargs)

    monkeypatch.setattr("qpcoord.batch.batch.solve", patched)


def test_a_raising_run_and_a_timed_out_run_are_error_rows(
    small_set: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def flaky(name: str) -> float | None:
        if name == "fig8-first":
            raise RuntimeError("boom")
        return 1e-9 if name == "fig9-second" else None

    _patch_solve(monkeypatch, flaky)
    outcome = _run_force(small_set, tmp_path)
    assert outcome.exit_code == 1 and outcome.failed == 2
    rows = {r["scenario"]: r for r in _table(tmp_path / "runs.csv")}
    assert rows["fig7-basic"]["success"] == "yes" and rows["fig7-basic"]["error"] == ""
    assert "RuntimeError: boom" in rows["fig8-first"]["error"]
    assert "timed out" in rows["fig9-second"]["error"]


def test_a_worker_that_dies_loses_only_its_own_run(
    small_set: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def dying(name: str) -> None:
        if name == "fig8-first":
            os._exit(3)

    _patch_solve(monkeypatch, dying)
    outcome = _run_force(small_set, tmp_path)
    rows = {r["scenario"]: r for r in _table(tmp_path / "runs.csv")}
    assert outcome.failed == 1
    assert "worker process died" in rows["fig8-first"]["error"]
    assert rows["fig7-basic"]["success"] == "yes" and rows["fig9-second"]["success"] == "yes"


def test_cli_timeout_gives_an_error_row(small_set: Path, tmp_path: Path) -> None:
    target = str(small_set / "fig8_first.yaml")
    cmd = [sys.executable, "-m", "qpcoord.cli", "batch", target, "--out", str(tmp_path)]
    proc = subprocess.run([*cmd, "--timeout", "0.001"], capture_output=True, text=True)
    assert proc.returncode == 1
    assert "timed out after 0.001 s" in _table(tmp_path / "runs.csv")[0]["error"]


def test_cli_submits_to_an_existing_dask_scheduler(small_set: Path, tmp_path: Path) -> None:
    from distributed import LocalCluster

    from qpcoord.cli import main

    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None) as cluster:
        target = str(small_set / "fig7_basic.yaml")
        code = main(
            ["batch", target, "--out", str(tmp_path), "--scheduler", cluster.scheduler_address]
        )
    assert code == 0
    (row,) = _table(tmp_path / "runs.csv")
    assert row["scenario"] == "fig7-basic" and row["success"] == "yes"
