"""The command line: solve and batch write their files; errors are rows, not lost batches."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from qpcoord.cli import main
from qpcoord.results.run import ROBOT_COLUMNS, RUN_COLUMNS
from tests.conftest import PAPER, scenario_dict


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


def test_batch_writes_tables_and_run_folders(tmp_path: Path) -> None:
    src = tmp_path / "in"
    src.mkdir()
    for name in ("fig7_basic.yaml", "fig8_first.yaml"):
        shutil.copy(PAPER / name, src / name)
    out = tmp_path / "out"
    assert main(["batch", str(src), "--out", str(out)]) == 0
    runs = _rows(out / "runs.csv")
    assert [r["scenario"] for r in runs] == ["fig7-basic", "fig8-first"]
    assert tuple(runs[0]) == RUN_COLUMNS and runs[0]["success"] == "yes"
    robots = _rows(out / "robots.csv")
    assert tuple(robots[0]) == ROBOT_COLUMNS and len(robots) == 4
    assert (out / "runs.md").read_text().startswith("| scenario | update |")
    folder = out / "fig7-basic" / "force"
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["run"]["collisions"] == 0
    data = np.load(folder / "trajectory.npz")
    assert data["poses"].shape[1:] == (2, 3) and data["chords"].shape[1:] == (2, 22, 2)
    assert (folder / "paths.png").stat().st_size > 10_000
    assert not [p for p in out.rglob(".*")]  # no temporary leftovers


def test_what_lands_has_the_permissions_of_the_umask(tmp_path: Path) -> None:
    """Tables and run folders are written under temporary names and renamed into place; they
    must not keep the private modes a temporary file gets (0600, 0700)."""
    import os
    import stat

    out = tmp_path / "out"
    before = os.umask(0o022)
    try:
        assert main(["solve", str(PAPER / "fig7_basic.yaml"), "--out", str(out)]) == 0
    finally:
        os.umask(before)
    modes = {p.relative_to(out).as_posix(): stat.S_IMODE(p.stat().st_mode) for p in out.rglob("*")}
    assert modes["runs.csv"] == modes["runs.md"] == modes["robots.csv"] == 0o644
    assert modes["fig7-basic/force"] == 0o755
    assert modes["fig7-basic/force/summary.json"] == 0o644
    assert not [p for p in out.rglob(".*")]  # no temporary leftovers


def test_an_invalid_file_gives_an_error_row_and_the_rest_complete(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = tmp_path / "in"
    src.mkdir()
    shutil.copy(PAPER / "fig7_basic.yaml", src / "good.yaml")
    bad = scenario_dict(name="bad")
    bad["robots"][0]["model"] = "r2d2"
    (src / "bad.yaml").write_text(yaml.safe_dump(bad))
    out = tmp_path / "out"
    assert main(["batch", str(src), "--out", str(out)]) == 2
    runs = {r["scenario"]: r for r in _rows(out / "runs.csv")}
    assert runs["fig7-basic"]["success"] == "yes"
    bad_row = runs[str(src / "bad.yaml")]
    assert bad_row["success"] == "no" and "unknown model" in bad_row["error"]
    assert "robots[0].model" in capsys.readouterr().err


def test_solve_with_plot_and_animation(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert (
        main(["solve", str(PAPER / "fig7_basic.yaml"), "--out", str(out), "--plot", "--animate"])
        == 0
    )
    folder = out / "fig7-basic" / "force"
    assert (folder / "paths.png").exists() and (folder / "motion.gif").stat().st_size > 10_000


def test_solve_without_plot_writes_no_figure(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["solve", str(PAPER / "fig9_second.yaml"), "--out", str(out)]) == 0
    assert not (out / "fig9-second" / "force" / "paths.png").exists()


def test_missing_path_is_invalid_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["batch", str(tmp_path / "nowhere"), "--out", str(tmp_path / "o")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_unknown_update_is_rejected_by_the_parser(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["batch", str(PAPER), "--out", str(tmp_path), "--update", "magic"])
    assert exc.value.code == 2


def test_batch_with_both_updates_side_by_side(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert (
        main(
            ["batch", str(PAPER / "fig6_priority.yaml"), "--out", str(out), "--update", "force,qp"]
        )
        == 0
    )
    runs = _rows(out / "runs.csv")
    assert [(r["scenario"], r["update"]) for r in runs] == [
        ("fig6-priority", "force"),
        ("fig6-priority", "qp"),
    ]
    assert all(r["success"] == "yes" and r["solver_failures"] == "0" for r in runs)
    assert (out / "fig6-priority" / "qp" / "paths.png").exists()
