"""Robots arrive: generated scenes that no benchmark or results file holds, default settings.

Every family (circle swaps, crossings, corridors, random), all Xaviers or mixed catalog robots
(differential and skid-steer bases among them), 8 and 16 robots, seeds 1 to 4 (the benchmarks'
family scenes are seed 0's; ``benchmarks/repulsion_range.py`` chose the QP's range on seeds 1
and 2, so seeds 3 and 4 are scenes no setting was chosen on), solved with each update's
defaults (predicted repulsion, guidance, deadlock resolution, the safety layer): every robot
reaches its goal, and no two robots and no robot and obstacle touch (the metrics code, in
continuous time). One crossing runs by default; the rest with ``-m slow``. The same with round
posts added (``posts=``), seed 1, qp.
"""

from __future__ import annotations

import itertools

import pytest

from qpcoord import solve
from qpcoord.scenario.generate import scenario as generated

FAMILIES = ("circle", "crossing", "corridor", "random")
MODELS = ("xavier", None)  # None: the generator's mix of catalog robots


def arrive(
    family: str, robots: int, seed: int, model: str | None, update: str, posts: int = 0
) -> None:
    result = solve(generated(family, robots, seed, model=model, posts=posts), update)
    m = result.metrics
    missing = [r.name for r in result.robot_metrics if not r.reached]
    where = f"{result.scenario.name} ({model or 'mixed'}) {update}"
    assert m.collisions == 0 and m.min_clearance_m >= 0.0, f"{where}: {m.collisions} contacts"
    assert m.success and not missing, f"{where}: {', '.join(missing)} did not arrive"


#: The case the default suite runs; the others are slow.
DEFAULT = ("crossing", 8, 1, "xavier")
QP_CASES = [
    pytest.param(*case, marks=() if case == DEFAULT else pytest.mark.slow)
    for case in itertools.product(FAMILIES, (8, 16), (1, 2, 3, 4), MODELS)
]


@pytest.mark.parametrize(("family", "robots", "seed", "model"), QP_CASES)
def test_every_robot_arrives_without_contact_with_the_qp_update(
    family: str, robots: int, seed: int, model: str | None
) -> None:
    arrive(family, robots, seed, model, "qp")


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("family", FAMILIES)
def test_every_robot_arrives_without_contact_with_the_force_update(
    family: str, model: str | None
) -> None:
    arrive(family, 8, 1, model, "force")


#: Posts per family and number of robots, each count placeable on seeds 1 to 4 (a circle's middle
#: holds few; a corridor has room for one or two, so it is left out).
POSTS = {"circle": {8: 2, 16: 4}, "crossing": {8: 4, 16: 8}, "random": {8: 4, 16: 8}}


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("robots", [8, 16])
@pytest.mark.parametrize("family", sorted(POSTS))
def test_every_robot_arrives_without_contact_among_posts_with_the_qp_update(
    family: str, robots: int, model: str | None
) -> None:
    """The families with round posts where the robots travel (``posts=``): guidance round them."""
    arrive(family, robots, 1, model, "qp", posts=POSTS[family][robots])
