"""Generated scenario families validate and are deterministic for a seed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from qpcoord.cli import main
from qpcoord.robots.catalog import CATALOG
from qpcoord.scenario import load_scenario
from qpcoord.scenario.generate import FAMILIES, generate
from qpcoord.scenario.generate import scenario as generated


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("robots", [1, 2, 5, 16])
def test_every_family_validates(family: str, robots: int, tmp_path: Path) -> None:
    assert (
        main(["generate", family, "--robots", str(robots), "--seed", "3", "--out", str(tmp_path)])
        == 0
    )
    (path,) = tmp_path.glob("*.yaml")
    scenario = load_scenario(path)  # validation: inside bounds, no overlapping starts or goals
    assert len(scenario.robots) == robots
    assert [r.priority for r in scenario.robots] == list(range(1, robots + 1))


@pytest.mark.parametrize("family", FAMILIES)
def test_generation_is_deterministic_for_a_seed(family: str) -> None:
    assert generate(family, 6, 11) == generate(family, 6, 11)


@pytest.mark.parametrize("family", ["circle", "random"])
def test_another_seed_places_the_robots_elsewhere(family: str) -> None:
    """The seed moves robots, not only the name (crossing and corridor are regular layouts)."""

    def places(seed: int) -> list[list[float]]:
        return [r["start"] + r["goal"] for r in generate(family, 6, seed)["robots"]]

    assert places(11) != places(12)


def test_families_have_their_shape() -> None:
    circle = generate("circle", 8, 0)
    starts = np.array([r["start"][:2] for r in circle["robots"]])
    goals = np.array([r["goal"][:2] for r in circle["robots"]])
    np.testing.assert_allclose(goals, -starts, atol=1e-3)  # antipodal
    crossing = generate("crossing", 6, 0)
    moves = np.array([np.subtract(r["goal"][:2], r["start"][:2]) for r in crossing["robots"]])
    assert (np.abs(moves[:3, 1]) < 1e-9).all() and (np.abs(moves[3:, 0]) < 0.2).all()  # +x and +y
    corridor = generate("corridor", 4, 0)
    assert len(corridor["world"]["obstacles"]) == 2


def test_options_one_model_and_same_priority(tmp_path: Path) -> None:
    data = generate("random", 5, 1, model="xavier", same_priority=True)
    assert {r["model"] for r in data["robots"]} == {"xavier"} and {
        r["priority"] for r in data["robots"]
    } == {1}
    mixed = generate("random", 4, 1)
    assert {r["model"] for r in mixed["robots"]} == set(CATALOG)


def test_unknown_family_is_an_input_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["generate", "spiral", "--robots", "3", "--seed", "0", "--out", str(tmp_path)])
    assert exc.value.code == 2


@pytest.mark.parametrize("family", ["circle", "random", "crossing"])
def test_large_families_are_valid(family: str) -> None:
    """Hundreds of robots: starts and goals still clear of each other (validated on build)."""
    s = generated(family, 256, 0, model="xavier")
    assert len(s.robots) == 256
