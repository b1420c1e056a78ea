"""What a user must never lose or be left with: earlier rows, stale resumes, live workers."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from qpcoord import load_scenario
from qpcoord.cli import main
from qpcoord.scenario.generate import write
from tests.conftest import PAPER

CLI = [sys.executable, "-m", "qpcoord.cli"]


def rows(path: Path) -> dict[tuple[str, str], dict[str, str]]:
    with path.open() as f:
        return {(r["scenario"], r["update"]): r for r in csv.DictReader(f)}


def scenes(folder: Path, count: int, robots: int = 2) -> Path:
    for seed in range(count):
        write("random", robots, seed, folder, model="xavier")
    return folder


def test_a_bad_file_keeps_the_earlier_rows(tmp_path: Path) -> None:
    out = tmp_path / "R"
    assert (
        main(["solve", str(PAPER / "fig7_basic.yaml"), "--update", "force", "--out", str(out)]) == 0
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nworld: {bounds: [0, 0, 1, 1]}\nrobots: []\n")
    assert main(["solve", str(bad), "--out", str(out)]) == 2
    table = rows(out / "runs.csv")
    assert table[("fig7-basic", "force")]["success"] == "yes"
    assert any(str(bad) in key[0] for key in table)  # and the error row, beside it
    robots = len(load_scenario(PAPER / "fig7_basic.yaml").robots)
    with (out / "robots.csv").open() as f:
        assert sum(r["scenario"] == "fig7-basic" for r in csv.DictReader(f)) == robots


def test_resume_reruns_what_changed_and_what_is_corrupt(tmp_path: Path) -> None:
    src, out = scenes(tmp_path / "in", 3), tmp_path / "out"
    cmd = [*CLI, "batch", str(src), "--out", str(out), "--workers", "1", "--update", "force"]
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    files = sorted(src.glob("*.yaml"))
    changed = files[0].read_text().replace("limit: ", "limit: 1")  # a longer limit
    assert changed != files[0].read_text()
    files[0].write_text(changed)
    summaries = sorted(out.glob("*/force/summary.json"))
    summaries[1].write_text("{ not json")
    resumed = subprocess.run([*cmd, "--resume"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert "resume: 1 run(s) complete" in resumed.stderr
    assert "changed since it ran" in resumed.stderr and "unreadable" in resumed.stderr
    key = json.loads(summaries[1].read_text())["key"]  # rewritten, with its key
    assert len(key) == 64


def _batch_workers(out: Path, count: int = 6) -> tuple[subprocess.Popen[bytes], list[int]]:
    src = scenes(out.parent / "in", count, robots=4)
    # Ctrl-C reaches the batch as it would from a terminal, even when these tests run with
    # SIGINT ignored (a background job of a non-interactive shell), which children inherit.
    proc = subprocess.Popen(
        [*CLI, "batch", str(src), "--out", str(out), "--workers", "2"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    deadline = time.monotonic() + 60
    workers: list[int] = []
    while len(workers) < 2 and time.monotonic() < deadline:
        try:
            workers = [c.pid for c in psutil.Process(proc.pid).children(recursive=True)]
        except psutil.NoSuchProcess:
            break
        time.sleep(0.05)
    assert len(workers) >= 2, "the batch never started its workers"
    return proc, workers


def _alive(pids: list[int]) -> list[int]:
    alive = []
    for pid in pids:
        try:
            if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                alive.append(pid)
        except psutil.NoSuchProcess:
            pass
    return alive


def test_no_worker_outlives_a_killed_batch(tmp_path: Path) -> None:
    proc, workers = _batch_workers(tmp_path / "out")
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    while _alive(workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(workers), "workers still running 10 s after their batch was killed"


def test_a_terminated_worker_ends_at_once_though_the_batch_catches_sigterm() -> None:
    """The batch's SIGTERM handler raises ``KeyboardInterrupt``; a forked worker that kept it
    would catch it as a task's error and run on, and the batch would wait for it."""
    from qpcoord.batch.executors import LocalPool
    from qpcoord.cli import _interrupt

    previous = signal.signal(signal.SIGTERM, _interrupt)
    pool = LocalPool._pool(1)
    try:
        pool.submit(time.sleep, 60)
        deadline = time.monotonic() + 30
        while not pool._processes and time.monotonic() < deadline:
            time.sleep(0.01)
        (worker,) = pool._processes.values()
        time.sleep(0.2)  # inside the task
        worker.terminate()
        # The pool's own thread reaps its workers too: a join here can return while that thread
        # has collected the exit but not yet recorded it, so wait for the exit code itself.
        deadline = time.monotonic() + 3
        while worker.exitcode is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert worker.exitcode == -signal.SIGTERM
    finally:
        signal.signal(signal.SIGTERM, previous)
        for process in pool._processes.values():
            process.kill()
        pool.shutdown(wait=False, cancel_futures=True)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_and_ctrl_c_stop_a_batch_cleanly(tmp_path: Path, sig: signal.Signals) -> None:
    out = tmp_path / "out"
    proc, workers = _batch_workers(out, count=12)
    deadline = time.monotonic() + 60
    while not list(out.glob("*/force/summary.json")) and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(sig)
    assert proc.wait(timeout=30) == 130
    assert not _alive(workers)
    assert not list(out.glob("*/.*"))  # only complete run folders
    done = {p.parent.parent.name for p in out.glob("*/force/summary.json")}
    assert done and {k[0] for k in rows(out / "runs.csv")} == done  # their rows are kept


def test_the_progress_bar_counts_done_failed_and_time_left() -> None:
    from qpcoord.batch.batch import Progress, Task, TaskOutcome, _error_row
    from qpcoord.scenario import parse_scenario
    from tests.conftest import scenario_dict

    task = Task("x.yaml", parse_scenario(scenario_dict()), "force", "out")
    progress = Progress(4, log=lambda _: None, tty=False)
    assert "0/4 done, 0 failed" in progress.bar() and "? left" in progress.bar()
    progress(TaskOutcome(task, _error_row("tiny", "force", "boom"), [], "failed"))
    bar = progress.bar()
    assert "1/4 done, 1 failed" in bar and "s left" in bar and bar.startswith("[#######.")
