"""The safety layer's stress set: generated scenes with deliberately aggressive settings.

Present-pose repulsion and one chord update per sampling time, so that the chords alone collide
(with ``safety: off`` the same scenes have contacts): 200 scenes by default, the four families
in turn, 4-16 mixed catalog robots, seed = index, at most ``LIMIT_S`` of simulated time.
"""

from __future__ import annotations

from qpcoord.scenario.generate import scenario as generated
from qpcoord.scenario.schema import Scenario

STRESS_FAMILIES = ("random", "circle", "crossing", "corridor")
#: Simulated time of a stress scene, at most (s).
LIMIT_S = 20.0

Scene = tuple[str, int, int]


def stress_set(count: int = 200) -> list[Scene]:
    """``count`` scenes ``(family, robots, seed)``: families in turn, 4-16 robots, seed = index."""
    return [(STRESS_FAMILIES[k % 4], 4 + (5 * k) % 13, k) for k in range(count)]


def aggressive(family: str, robots: int, seed: int, *, safety: bool = True) -> Scenario:
    """The generated scene with present-pose repulsion and one chord update per step."""
    s = generated(family, robots, seed)
    method = s.method.model_copy(
        update={"repulsion": "current", "iterations": {"force": 1, "qp": 1}, "safety": safety}
    )
    time = s.time.model_copy(update={"limit": min(s.time.limit, LIMIT_S)})
    return s.model_copy(update={"method": method, "time": time})
