"""A single run shows its own progress on a terminal: simulated time of the limit, robots home,
time elapsed, one rewritten line."""

from __future__ import annotations

from pathlib import Path

import pytest

from qpcoord.batch.batch import run_batch
from tests.conftest import PAPER


@pytest.mark.parametrize("terminal", [True, False])
def test_qpcoord_solve_shows_a_run_s_progress_on_a_terminal_only(
    terminal: bool, tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    run_batch([PAPER / "fig7_basic.yaml"], tmp_path, ["force"], plot=False, tty=terminal,
              each_run=True)  # fmt: skip
    lines = capfd.readouterr().err.replace("\r", "\n").splitlines()
    shown = [line for line in lines if line.startswith("fig7-basic [force]: t = ")]
    if not terminal:
        assert not shown
        return
    assert [line.split(" of ")[1].split(",")[0] for line in shown[:1]] == ["60 s"]
    seconds = [int(line.split("t = ")[1].split(" of")[0]) for line in shown]
    assert seconds == sorted(seconds) and seconds[0] == 1 and len(seconds) >= 10
    assert shown[-1].split(", ")[1] == "2/2 home"
