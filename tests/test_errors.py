"""qpcoord's errors survive a trip to a worker process and back (pickled whole)."""

from __future__ import annotations

import pickle

from qpcoord.errors import ScenarioError


def test_a_scenario_error_is_pickled_with_its_parts() -> None:
    error = pickle.loads(pickle.dumps(ScenarioError("world.yaml", "robots[1].start", "overlaps")))
    assert (error.source, error.field, error.reason) == (
        "world.yaml",
        "robots[1].start",
        "overlaps",
    )
    assert str(error) == "world.yaml: robots[1].start: overlaps"
