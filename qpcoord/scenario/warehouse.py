"""The ``warehouse`` family: racks in columns and rows, narrow aisles, traffic from both ends.

``C x R`` racks of ``RACK_LENGTH_M x RACK_DEPTH_M`` (long side along x) stand in ``C`` columns
and ``R`` rows. Picking aisles of width ``aisle`` run along x between the rows and along the
outer rows' faces (the world's walls close them); cross aisles of the same width run along y
between the columns. A staging area at each end of the block (along x) holds the robots: half
start at the left end, half at the right, on a grid of slots one footprint plus ``GAP_M`` apart
and at least ``GAP_M`` from the racks' ends.

Every robot crosses to the far half of the warehouse. Its goal is, by a seeded draw, either a
*picking* goal -- on the centre line of an aisle segment (an aisle between two cross aisles),
in the middle half of a rack's length, at most one per segment so that a robot parked there
closes no segment another robot's goal lies in -- or a *crossing* goal, a free slot of the far
staging area. Headings face along x, the way the robot travels.

Everything is drawn from the seed; the scenario is validated before it is returned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpcoord.robots.catalog import CATALOG

#: A rack's length along x and depth along y (m).
RACK_LENGTH_M = 4.0
RACK_DEPTH_M = 0.8
#: Rack height (m): above every catalog arm's reach.
RACK_HEIGHT_M = 2.0
#: Models a mixed warehouse fleet cycles through (bases only: an arm has nothing to pick here).
WAREHOUSE_MODELS = ("xavier", "scout2", "xavier", "peoplebot")
#: Share of the robots given a picking goal inside an aisle (the rest cross).
PICKING_SHARE = 0.5


@dataclass(frozen=True)
class Layout:
    """The block of racks: ``columns x rows`` racks with aisles of ``aisle_m`` between them."""

    columns: int
    rows: int
    aisle_m: float

    @property
    def width_m(self) -> float:
        """The block's extent along x, rack end to rack end."""
        return self.columns * RACK_LENGTH_M + (self.columns - 1) * self.aisle_m

    @property
    def height_m(self) -> float:
        """The block's extent along y, wall to wall: every row has an aisle on both faces."""
        return self.rows * RACK_DEPTH_M + (self.rows + 1) * self.aisle_m

    def column_x(self, c: int) -> float:
        """Centre x of column ``c``."""
        return -0.5 * self.width_m + c * (RACK_LENGTH_M + self.aisle_m) + 0.5 * RACK_LENGTH_M

    def aisle_y(self, a: int) -> float:
        """Centre-line y of picking aisle ``a`` (0 at the bottom wall, ``rows`` at the top)."""
        return -0.5 * self.height_m + a * (RACK_DEPTH_M + self.aisle_m) + 0.5 * self.aisle_m

    def racks(self) -> list[list[list[float]]]:
        """Every rack's rectangle, counter-clockwise, rounded as the file holds it."""
        out = []
        for c in range(self.columns):
            x0 = self.column_x(c) - 0.5 * RACK_LENGTH_M
            for r in range(self.rows):
                y0 = self.aisle_y(r) + 0.5 * self.aisle_m
                x1, y1 = x0 + RACK_LENGTH_M, y0 + RACK_DEPTH_M
                out.append(
                    [
                        [round(x, 3), round(y, 3)]
                        for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
                    ]
                )
        return out


def parse_racks(text: str) -> tuple[int, int]:
    """``"3x4"`` -> ``(3, 4)``: columns by rows, each at least 1."""
    parts = text.lower().replace("×", "x").split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise ValueError(f"racks must be COLUMNSxROWS, like 3x4, got {text!r}")
    columns, rows = (int(p) for p in parts)
    if columns < 1 or rows < 1:
        raise ValueError(f"racks must be at least 1x1, got {text!r}")
    return columns, rows


def warehouse(
    robots: int,
    seed: int,
    *,
    racks: tuple[int, int],
    aisle_m: float,
    models: list[str],
    gap_m: float,
) -> tuple[np.ndarray, np.ndarray, list[list[list[float]]], list[float]]:
    """Starts (N, 2), goals (N, 2), the racks' polygons and the world's bounds of one member
    (see the module docstring); ``ValueError`` where the aisles are too narrow for the fleet or
    the staging areas too small for it."""
    layout = Layout(*racks, aisle_m)
    widest = max(CATALOG[m].radius_m for m in models)
    if aisle_m < 2.0 * widest + gap_m / 4:
        raise ValueError(
            f"aisle {aisle_m} m is too narrow for a robot of radius {widest} m "
            f"(at least {2.0 * widest + gap_m / 4:.2f} m)"
        )
    rng = np.random.default_rng(seed)
    pitch = 2.0 * widest + gap_m
    left = (robots + 1) // 2
    picking = rng.random(robots) < PICKING_SHARE
    # Slots per staging area: enough for the robots that start there and those that cross to it.
    rows = max(1, int((layout.height_m - 2.0 * (widest + gap_m / 2)) // pitch) + 1)
    needed = 2 * left
    columns = int(np.ceil(needed / rows))
    staging = gap_m + widest + (columns - 1) * pitch + widest + gap_m / 2
    half_x = 0.5 * layout.width_m + staging
    ys = (np.arange(rows) - (rows - 1) / 2) * pitch
    slot_x = 0.5 * layout.width_m + gap_m + widest + np.arange(columns) * pitch
    slots = np.array([[x, y] for x in slot_x for y in ys])  # nearest the racks first
    starts = np.zeros((robots, 2))
    goals = np.zeros((robots, 2))
    side = np.where(np.arange(robots) < left, -1.0, 1.0)  # left starters first
    order = {s: rng.permutation(len(slots)) for s in (-1.0, 1.0)}
    taken = {s: 0 for s in (-1.0, 1.0)}
    for i in range(robots):
        s = side[i]
        starts[i] = slots[order[s][taken[s]]] * (s, 1.0)
        taken[s] += 1
    segments = {
        -s: [
            (c, a)
            for c in range(layout.columns)
            if -s * layout.column_x(c) >= -1e-9
            for a in range(layout.rows + 1)
        ]
        for s in (-1.0, 1.0)
    }
    for s in segments:
        rng.shuffle(segments[s])
    for i in range(robots):
        far = -side[i]
        if picking[i] and segments[far]:
            c, a = segments[far].pop()
            x = layout.column_x(c) + rng.uniform(-0.25, 0.25) * RACK_LENGTH_M
            goals[i] = (x, layout.aisle_y(a))
            # A segment in the middle column is on both sides' far half: one goal in it.
            for s in segments:
                if (c, a) in segments[s]:
                    segments[s].remove((c, a))
        else:
            goals[i] = slots[order[far][taken[far]]] * (far, 1.0)
            taken[far] += 1
    bounds = [-half_x, -0.5 * layout.height_m, half_x, 0.5 * layout.height_m]
    return np.round(starts, 3), np.round(goals, 3), layout.racks(), [round(b, 3) for b in bounds]
