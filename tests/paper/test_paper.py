"""The paper's claims (Sect. 5, figs. 5-9) on problems/paper/ with the force-based reference."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest

from qpcoord import RunResult, load_scenario, solve
from tests.conftest import PAPER


@cache
def run(stem: str, update: str = "force") -> RunResult:
    return solve(load_scenario(PAPER / f"{stem}.yaml"), update)


def metrics(stem: str, robot: str) -> dict[str, float]:
    result = run(stem)
    return {k: v for k, v in vars(result.robot_metrics[result.robot_names.index(robot)]).items()}


@pytest.mark.parametrize("path", sorted(PAPER.glob("fig[5-9]*.yaml")), ids=lambda p: p.stem)
def test_no_collision_and_every_robot_reaches_its_goal(path: Path) -> None:
    result = run(path.stem)
    assert result.metrics.collisions == 0
    assert result.metrics.min_clearance_m > 0.0
    assert result.metrics.success


def test_fig6_top_priority_goes_straight() -> None:
    assert metrics("fig6_priority", "bullwinkle")["path_ratio"] <= 1.01


def test_fig6_priority_shortens_the_total_path_of_fig5() -> None:
    total = {
        s: sum(r.path_length_m for r in run(s).robot_metrics)
        for s in ("fig5_no_priority", "fig6_priority")
    }
    assert total["fig6_priority"] < total["fig5_no_priority"]


def test_fig5_without_priority_bullwinkle_detours_and_fig6_s_top_robot_goes_straight() -> None:
    """Paper Fig. 5 against Fig. 6: Bullwinkle gives way to the others when no one has
    priority, and drives straight through as the highest priority (the Scout's path is the
    same in both, 1.006 of its straight line: it is out of the others' way)."""
    assert metrics("fig5_no_priority", "bullwinkle")["path_ratio"] > 1.05
    assert metrics("fig6_priority", "bullwinkle")["path_ratio"] < 1.01


def test_figs7_to_9_peoplebot_jerk_basic_largest_first_smallest() -> None:
    jerk = {s: metrics(s, "peoplebot")["jerk"] for s in ("fig7_basic", "fig8_first", "fig9_second")}
    assert jerk["fig7_basic"] == max(jerk.values()), jerk
    assert jerk["fig8_first"] == min(jerk.values()), jerk
