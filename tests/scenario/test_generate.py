"""Generated scenario families validate and are deterministic for a seed."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from qpcoord.cli import EXIT_INVALID, main
from qpcoord.robots.catalog import CATALOG
from qpcoord.scenario import load_scenario, parse_scenario
from qpcoord.scenario.generate import FAMILIES, GAP_M, POST_RADII_M, generate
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


def posts_of(data: dict[str, Any]) -> np.ndarray:
    """``(x, y, radius)`` of every post (circle obstacle) of a generated mapping."""
    circles = [o["circle"] for o in data["world"].get("obstacles", []) if "circle" in o]
    return np.array([[*c["center"], c["radius"]] for c in circles]).reshape(-1, 3)


@pytest.mark.parametrize(("family", "model"), [("random", None), ("crossing", "xavier")])
def test_posts_keep_their_distances_and_leave_the_robots_as_they_are(
    family: str, model: str | None
) -> None:
    bare = generate(family, 12, 5, model=model)
    posted = generate(family, 12, 5, model=model, posts=6)
    assert posted["robots"] == bare["robots"] and posted["name"] == f"{bare['name']}-p6"
    posts = posts_of(posted)
    assert posts.shape == (6, 3)
    assert ((posts[:, 2] >= POST_RADII_M[0]) & (posts[:, 2] <= POST_RADII_M[1])).all()
    robot = max(CATALOG[r["model"]].radius_m for r in posted["robots"])
    places = np.array([r[k][:2] for r in posted["robots"] for k in ("start", "goal")])
    to_robots = np.linalg.norm(places[:, None] - posts[None, :, :2], axis=2) - posts[:, 2] - robot
    assert to_robots.min() >= GAP_M - 1e-9  # clear of every start and goal footprint
    centres, radii = posts[:, :2], posts[:, 2]
    between = np.linalg.norm(centres[:, None] - centres[None], axis=2) - radii[:, None] - radii
    np.fill_diagonal(between, np.inf)
    assert between.min() >= 2 * robot + GAP_M - 1e-9  # the largest robot passes between two
    # Inside the box of starts and goals, where the robots travel.
    assert (np.abs(centres) <= np.abs(places).max(axis=0) + 1e-3).all()
    scenario = parse_scenario(posted, source="posts")  # valid
    assert len(scenario.world.obstacles) == 6
    assert generate(family, 12, 5, model=model, posts=6) == posted  # deterministic


def test_fewer_posts_are_the_first_of_more() -> None:
    np.testing.assert_array_equal(
        posts_of(generate("random", 8, 2, posts=3)), posts_of(generate("random", 8, 2, posts=5))[:3]
    )


def test_posts_without_room_are_an_input_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["generate", "circle", "--robots", "8", "--posts", "40", "--out", str(tmp_path)]
    assert main(args) == EXIT_INVALID
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: circle --robots 8: no room for post") and "\n" not in err
    assert not list(tmp_path.iterdir())  # nothing written
    with pytest.raises(SystemExit) as exc:
        main([*args[:-4], "--posts", "-1", "--out", str(tmp_path)])
    assert exc.value.code == 2
