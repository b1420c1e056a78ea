"""Stress: generated scenes with deliberately aggressive settings never see a contact.

The scenes are :mod:`qpcoord.scenario.stress`'s; the crowded ones have contacts with
``safety: off`` (checked here, scene by scene). Contacts are counted by the metrics code from
the executed trajectories, in continuous time. All 200 run with ``-m slow`` (and in
``benchmarks/stress.py``, which writes ``results/bench/stress.md``); a representative slice of
each family runs by default.
"""

from __future__ import annotations

import pytest

from qpcoord import solve
from qpcoord.results.run import RunResult
from qpcoord.scenario.stress import aggressive, stress_set

#: The default slice: every family once, small enough for the default suite.
DEFAULT = (("random", 6, 0), ("circle", 6, 1), ("crossing", 6, 2), ("corridor", 4, 3))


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


#: Stress scenes whose chords alone collide with either update (the crowded ones: the random
#: family's rarely do; the 13-robot corridor of seed 7 does too, in the slow set's time).
COLLIDING = (("circle", 6, 1), ("circle", 10, 9))


@pytest.mark.parametrize(("family", "robots", "seed"), COLLIDING)
@pytest.mark.parametrize("update", ["force", "qp"])
def test_scenes_that_collide_without_the_safety_layer_do_not_with_it(
    family: str, robots: int, seed: int, update: str
) -> None:
    raw = solve(aggressive(family, robots, seed, safety=False), update)
    assert raw.metrics.collisions > 0, contacts(raw)
    safe = solve(aggressive(family, robots, seed), update)
    assert safe.metrics.collisions == 0 and safe.metrics.min_clearance_m >= 0.0, contacts(safe)


@pytest.mark.slow
@pytest.mark.parametrize(("family", "robots", "seed"), stress_set())
def test_no_contact_on_the_stress_set(family: str, robots: int, seed: int) -> None:
    for update in ("force", "qp"):
        result = solve(aggressive(family, robots, seed), update)
        assert result.metrics.collisions == 0, contacts(result)
