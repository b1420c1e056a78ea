"""Scenario families for benchmarks and sweeps, deterministic for a seed, valid by construction.

* ``circle``: robots evenly spaced on a circle swap to the antipodal point (small seeded jitter).
* ``crossing``: two streams cross at right angles, one along +x, one along +y.
* ``corridor``: head-on swap in a corridor between two polygon walls.
* ``random``: random starts and goals in a box, each set at least a footprint apart.

``posts=K`` adds ``K`` round posts (radius 0.2-0.5 m) where the robots travel -- the box that
holds every start and goal -- drawn from the seed but apart from the robots' draws (a scene with
posts has the same robots as the one without). Every post keeps ``GAP_M`` from every start and
goal footprint, and every gap between two posts, or a post and a wall, lets the largest robot
through with ``GAP_M`` to spare; posts that find no such place are an error, not a scene
without a way through (a corridor has room for one or two). Fewer posts are the first of more.

* ``warehouse``: racks in columns and rows with narrow aisles, robots crossing from both ends
  to aisles and staging slots on the far side (:mod:`qpcoord.scenario.warehouse`; ``racks``
  and ``aisle`` shape it).

Models cycle through the catalog unless ``model`` names one (``xavier`` gives holonomic
scenarios, as ORCA needs; a warehouse cycles through the bases only). Priorities are 1..N by
index, all 1 with ``same_priority``, or ``auto`` (the ordering rule) with ``auto_priority``. Every
scenario is validated before it is returned; the circle radius, stream spacing and box size grow
with N so that starts never overlap.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml
from shapely.geometry import Point, Polygon

from qpcoord.robots.catalog import CATALOG
from qpcoord.scenario import Scenario, parse_scenario
from qpcoord.scenario.schema import PAPER_D_R_M
from qpcoord.scenario.warehouse import RACK_HEIGHT_M, WAREHOUSE_MODELS, parse_racks, warehouse

FAMILIES = ("circle", "crossing", "corridor", "random", "warehouse")
#: Models a mixed family cycles through.
MIXED_MODELS = ("xavier", "scout2", "peoplebot", "bullwinkle")
#: Free space kept between two footprints at start and at goal (m): the paper's repulsion range
#: d_r, so that no robot starts or ends inside another's range, even at the paper's setting.
GAP_M = PAPER_D_R_M
#: Free space between the outermost robots and the world's walls (m).
MARGIN_M = 1.5
#: Radii of generated posts (m).
POST_RADII_M = (0.2, 0.5)
#: A warehouse's racks (columns x rows) and aisle width (m) unless asked otherwise.
DEFAULT_RACKS = "3x4"
DEFAULT_AISLE_M = 1.6
#: Random draws per post before the generator gives up on placing it.
POST_ATTEMPTS = 2000


def _models(n: int, model: str | None) -> list[str]:
    return [model] * n if model else [MIXED_MODELS[i % len(MIXED_MODELS)] for i in range(n)]


def _pitch(models: list[str]) -> float:
    return 2.0 * max(CATALOG[m].radius_m for m in models) + GAP_M


def _circle(n: int, rng: np.random.Generator, models: list[str]) -> tuple[np.ndarray, np.ndarray]:
    radius = max(3.0, n * _pitch(models) / (2.0 * np.pi))
    # Jitter at most a tenth of the spacing, so that neighbours never overlap however many.
    jitter = min(0.02, 0.1 * 2.0 * np.pi / n)
    angles = 2.0 * np.pi * np.arange(n) / n + rng.uniform(-jitter, jitter, n)
    r = radius + rng.uniform(-0.05, 0.05, n)
    starts = np.stack([r * np.cos(angles), r * np.sin(angles)], axis=1)
    return starts, -starts


def _crossing(n: int, rng: np.random.Generator, models: list[str]) -> tuple[np.ndarray, np.ndarray]:
    pitch = _pitch(models)
    a, b = (n + 1) // 2, n // 2
    half = max(3.0, 0.5 * max(a, b) * pitch + 2.0)
    lanes_a = (np.arange(a) - (a - 1) / 2) * pitch
    lanes_b = (np.arange(b) - (b - 1) / 2) * pitch
    jitter = rng.uniform(-0.05, 0.05, n)
    starts = np.concatenate(
        [np.stack([np.full(a, -half), lanes_a], 1), np.stack([lanes_b, np.full(b, -half)], 1)]
    )
    goals = np.concatenate(
        [np.stack([np.full(a, half), lanes_a], 1), np.stack([lanes_b, np.full(b, half)], 1)]
    )
    starts[:, 0] += jitter
    return starts, goals


def _corridor(n: int, rng: np.random.Generator, models: list[str]) -> tuple[np.ndarray, np.ndarray]:
    pitch = _pitch(models)
    a = (n + 1) // 2
    rows = max(1, min(2, a))
    columns = int(np.ceil(a / rows))
    lane_y = (np.arange(rows) - (rows - 1) / 2) * pitch
    xs = 3.0 + np.arange(columns) * pitch
    left = np.array([[-x, y] for x in xs for y in lane_y])[:a]
    right = np.array([[x, y] for x in xs for y in lane_y])[: n - a]
    left[:, 1] += rng.uniform(-0.03, 0.03, left.shape[0])
    starts = np.concatenate([left, right])
    # Each robot swaps to the mirror of its start: head-on with the robot that starts there.
    return starts, np.stack([-starts[:, 0], starts[:, 1]], axis=1)


def _random(n: int, rng: np.random.Generator, models: list[str]) -> tuple[np.ndarray, np.ndarray]:
    pitch = _pitch(models)
    half = max(3.0, 0.5 * np.sqrt(n) * pitch * 2.0)

    def sample() -> np.ndarray:
        points: list[np.ndarray] = []
        while len(points) < n:
            p = rng.uniform(-half, half, 2)
            if all(np.linalg.norm(p - q) >= pitch for q in points):
                points.append(p)
        return np.array(points)

    return sample(), sample()


LAYOUTS = {"circle": _circle, "crossing": _crossing, "corridor": _corridor, "random": _random}


def _posts(
    count: int, seed: int, points: np.ndarray, models: list[str], walls: list[Polygon]
) -> list[tuple[float, float, float]]:
    """``count`` posts ``(x, y, radius)`` among ``points`` (starts and goals), see the module
    docstring; ``ValueError`` if one finds no place."""
    rng = np.random.default_rng([seed, 1])  # a stream of its own: the robots stay as they are
    robot = max(CATALOG[m].radius_m for m in models)
    passage = _pitch(models)  # the largest footprint with GAP_M to spare
    low, high = points.min(axis=0), points.max(axis=0)
    posts: list[tuple[float, float, float]] = []
    for k in range(count):
        for _ in range(POST_ATTEMPTS):
            # Rounded as the file will hold it, before the distances are checked.
            centre = np.round(rng.uniform(low, high), 3)
            radius = round(float(rng.uniform(*POST_RADII_M)), 3)
            clear = np.linalg.norm(points - centre, axis=1) - radius - robot >= GAP_M
            apart = all(np.hypot(*(centre - (x, y))) - radius - r >= passage for x, y, r in posts)
            off_walls = all(w.distance(Point(centre)) - radius >= passage for w in walls)
            if clear.all() and apart and off_walls:
                posts.append((float(centre[0]), float(centre[1]), radius))
                break
        else:
            raise ValueError(
                f"no room for post {k + 1} of {count}: each keeps {GAP_M} m from every start and "
                f"goal and leaves {passage:.2f} m to the next post or wall"
            )
    return posts


def generate(
    family: str,
    robots: int,
    seed: int,
    *,
    model: str | None = None,
    same_priority: bool = False,
    auto_priority: bool = False,
    posts: int = 0,
    racks: str | None = None,
    aisle: float | None = None,
) -> dict[str, Any]:
    """The scenario mapping of one family member (validated), with ``posts`` posts; ``racks``
    (``COLUMNSxROWS``, default ``DEFAULT_RACKS``) and ``aisle`` (m, default
    ``DEFAULT_AISLE_M``) shape a warehouse and nothing else."""
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r} (known: {', '.join(FAMILIES)})")
    if robots < 1:
        raise ValueError(f"need at least one robot, got {robots}")
    if posts < 0:
        raise ValueError(f"the number of posts must be >= 0, got {posts}")
    if model is not None and model not in CATALOG:
        raise ValueError(f"unknown model {model!r} (known: {', '.join(sorted(CATALOG))})")
    if same_priority and auto_priority:
        raise ValueError("same_priority and auto_priority exclude each other")
    if family != "warehouse" and (racks is not None or aisle is not None):
        raise ValueError("racks and aisle shape a warehouse only")
    rng = np.random.default_rng(seed)
    name, description = f"{family}-n{robots}-s{seed}", f"generated: {family}, {robots} robots"
    if family == "warehouse":
        models = [model] * robots if model else _cycle(WAREHOUSE_MODELS, robots)
        columns, rows = parse_racks(racks or DEFAULT_RACKS)
        aisle = DEFAULT_AISLE_M if aisle is None else aisle
        starts, goals, shelves, bounds = warehouse(
            robots, seed, racks=(columns, rows), aisle_m=aisle, models=models, gap_m=GAP_M
        )
        world: dict[str, Any] = {
            "bounds": bounds,
            "obstacles": [{"polygon": p, "height": RACK_HEIGHT_M} for p in shelves],
        }
        name = f"warehouse-{columns}x{rows}-a{round(aisle * 100)}-n{robots}-s{seed}"
        description = (
            f"generated: warehouse, {columns}x{rows} racks, aisles {aisle:g} m, {robots} robots"
        )
    else:
        models = _models(robots, model)
        starts, goals = LAYOUTS[family](robots, rng, models)
        extent = float(np.abs(np.concatenate([starts, goals])).max()) + MARGIN_M
        world = {"bounds": [-extent, -extent, extent, extent]}
        if family == "corridor":
            world["obstacles"] = _corridor_walls(starts, models, extent)
    headings = np.arctan2(goals[:, 1] - starts[:, 1], goals[:, 0] - starts[:, 0])
    if family == "warehouse":  # along the aisles, the way the robot travels
        headings = np.where(goals[:, 0] >= starts[:, 0], 0.0, np.pi)
    longest = float(np.linalg.norm(goals - starts, axis=1).max())
    slowest = min(CATALOG[m].v_max_mps for m in models)
    entries = []
    for i in range(robots):
        th = round(float(headings[i]), 4)
        priority: int | str = "auto" if auto_priority else 1 if same_priority else i + 1
        entries.append(
            {
                "name": f"r{i:03d}",
                "model": models[i],
                "priority": priority,
                "start": [round(float(starts[i, 0]), 3), round(float(starts[i, 1]), 3), th],
                "goal": [round(float(goals[i, 0]), 3), round(float(goals[i, 1]), 3), th],
            }
        )
    if posts:
        walls = [Polygon(o["polygon"]) for o in world.get("obstacles", [])]
        placed = _posts(posts, seed, np.concatenate([starts, goals]), models, walls)
        world.setdefault("obstacles", []).extend(
            {"circle": {"center": [x, y], "radius": r}} for x, y, r in placed
        )
        name, description = f"{name}-p{posts}", f"{description}, {posts} posts"
    data = {
        "name": name,
        "description": f"{description}, seed {seed}",
        "time": {"dt": 0.1, "limit": round(3.0 * longest / slowest + 30.0, 1)},
        "world": world,
        "robots": entries,
    }
    parse_scenario(data, source=f"<generated {data['name']}>")
    return data


def _cycle(models: tuple[str, ...], n: int) -> list[str]:
    return [models[i % len(models)] for i in range(n)]


def _corridor_walls(starts: np.ndarray, models: list[str], extent: float) -> list[dict[str, Any]]:
    """The corridor's two walls, 1.2 m beyond the widest robot of the outer lanes."""
    widest = CATALOG[max(models, key=lambda m: CATALOG[m].radius_m)].radius_m
    width = float(np.abs(starts[:, 1]).max()) + widest + 1.2
    inner, outer = extent - 2.0, -extent + 2.0
    return [
        {"polygon": [[outer, width], [inner, width], [inner, width + 0.5], [outer, width + 0.5]]},
        {
            "polygon": [
                [outer, -width - 0.5], [inner, -width - 0.5], [inner, -width], [outer, -width],
            ]
        },
    ]  # fmt: skip


def write(family: str, robots: int, seed: int, out_dir: str | Path, **kwargs: Any) -> Path:
    """Write one generated scenario file and return its path."""
    data = generate(family, robots, seed, **kwargs)
    path = Path(out_dir) / f"{data['name']}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    options = (
        (f" --model {kwargs['model']}" if kwargs.get("model") else "")
        + (" --same-priority" if kwargs.get("same_priority") else "")
        + (" --auto-priority" if kwargs.get("auto_priority") else "")
        + (f" --posts {kwargs['posts']}" if kwargs.get("posts") else "")
        + (f" --racks {kwargs['racks']}" if kwargs.get("racks") else "")
        + (f" --aisle {kwargs['aisle']:g}" if kwargs.get("aisle") else "")
    )
    header = f"# qpcoord generate {family} --robots {robots} --seed {seed}{options}\n"
    body = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)
    path.write_text(header + body)
    return path


def scenario(family: str, robots: int, seed: int, **kwargs: Any) -> Scenario:
    """A generated scenario as a validated model."""
    data = generate(family, robots, seed, **kwargs)
    return parse_scenario(data, source=f"<generated {data['name']}>")
