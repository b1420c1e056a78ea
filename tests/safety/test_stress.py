"""Stress: generated scenes with deliberately aggressive settings never see a contact.

Present-pose repulsion and one chord update per sampling time make the chords alone collide
(checked: with ``safety: off`` the same scenes have contacts). Contacts are counted by the
metrics code from the executed trajectories, in continuous time. 200 scenes (the four families,
4-16 mixed catalog robots, fixed seeds) run with ``-m slow``; a representative slice of each
family runs by default.
"""

from __future__ import annotations

import pytest

from qpcoord import solve
from qpcoord.results.run import RunResult
from qpcoord.scenario.generate import scenario as generated
from qpcoord.scenario.schema import Scenario

FAMILIES = ("random", "circle", "crossing", "corridor")
#: The default slice: every family once, small enough for the default suite.
DEFAULT = (("random", 6, 0), ("circle", 6, 1), ("crossing", 6, 2), ("corridor", 4, 3))
LIMIT_S = 20.0


def stress_set(count: int = 200) -> list[tuple[str, int, int]]:
    """``count`` scenes: families in turn, 4-16 robots, seed = index."""
    return [(FAMILIES[k % 4], 4 + (5 * k) % 13, k) for k in range(count)]


def aggressive(family: str, robots: int, seed: int, *, safety: bool = True) -> Scenario:
    s = generated(family, robots, seed)
    method = s.method.model_copy(
        update={"repulsion": "current", "iterations": {"force": 1, "qp": 1}, "safety": safety}
    )
    time = s.time.model_copy(update={"limit": min(s.time.limit, LIMIT_S)})
    return s.model_copy(update={"method": method, "time": time})


def contacts(result: RunResult) -> str:
    m = result.metrics
    return f"{result.scenario.name} {result.update}: {m.collisions} contacts, {m.min_clearance_m}"


@pytest.mark.parametrize(("family", "robots", "seed"), DEFAULT)
@pytest.mark.parametrize("update", ["force", "qp"])
def test_no_contact_on_aggressive_scenes(family: str, robots: int, seed: int, update: str) -> None:
    result = solve(aggressive(family, robots, seed), update)
    assert result.metrics.collisions == 0 and result.metrics.min_clearance_m >= 0.0, contacts(
        result
    )


def test_without_the_safety_layer_the_same_scenes_collide() -> None:
    found = sum(
        solve(aggressive(*scene, safety=False), update).metrics.collisions
        for scene in DEFAULT
        for update in ("force", "qp")
    )
    assert found > 0


@pytest.mark.slow
@pytest.mark.parametrize(("family", "robots", "seed"), stress_set())
def test_no_contact_on_the_stress_set(family: str, robots: int, seed: int) -> None:
    for update in ("force", "qp"):
        result = solve(aggressive(family, robots, seed), update)
        assert result.metrics.collisions == 0, contacts(result)
