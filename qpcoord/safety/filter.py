r"""The safety layer: one sparse QP over all robots, every sampling time.

The chords and plans give every robot a nominal command, that is a nominal velocity ``û_i`` of
its point (:mod:`qpcoord.safety.bodies`). The layer changes them as little as it can:

.. math::

    \min_u \sum_i w_i \lVert u_i - \hat u_i \rVert^2
    \quad\text{s.t.}\quad G_i u_i \le h_i,\qquad
    n^T (u_i - u_j) \ge -c_{max}(g_{ij}),\qquad n^T u_i \ge -c_{max}(g_{ik})

with the braking barriers of :mod:`qpcoord.safety.barriers` for every pair of robots within
reach and for every robot against every static disc, polygon and wall within reach. A row is
"within reach" when it could bind this step: the gap is below ``V^2/2a + V dt`` for the top
closing speed ``V`` (times ``reach_factor``, so the pattern changes seldom).

* **Minimal intervention.** Robots linked by rows form components; a component whose nominal
  commands satisfy every row keeps them exactly, so the layer changes nothing where it is not
  needed (the paper's figures keep their numbers wherever it stays inactive).
* **Priorities.** Everyone respects everyone here: a robot that ignores a lower one in its chord
  still must not hit it. Who yields follows priority: ``w_i = ratio^k`` with ``k`` the number of
  priority levels below robot ``i`` (capped), so the lower robot carries a pair's barrier unless
  it cannot. The levels are counted over the whole scene, so above the lowest ``cap`` levels
  robots weigh the same and share a pair's correction (docs/limitations.md).
* **Infeasible means brake.** A QP without solution (or whose solution misses a row) is solved
  again with slack on the barrier rows and every robot of the component aiming to brake as hard
  as it always can; if even that fails, they brake. Counted per robot in ``infeasible``.
* **Shield.** Whatever the rows and the fallback chose, every command then passes the shield
  (:mod:`qpcoord.safety.shield`): a robot whose stopping trajectory after the step would come
  within ``shield_margin_m`` of another's, or of an obstacle, brakes instead (the lower robot of
  a pair first). That makes contact impossible in continuous time however the QP fares; the
  rows keep the shield from having to act. Counted per robot in ``braking``.
* **Solver.** OSQP, set up for a pattern and then only updated while the pattern (robots, input
  rows, barrier rows by robot and obstacle) is the same as the previous step's; status always
  checked. It solves to ``1e-5`` with every row tightened by a backoff above that tolerance, so
  the solution keeps the true rows (checked to ``1e-6``) without solving to high accuracy.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from qpcoord.geometry import Array
from qpcoord.motion.command import Command
from qpcoord.safety.barriers import (
    closing_speed_bound,
    disc_normals,
    polygon_normals,
    reach_gap_m,
    wall_rows,
)
from qpcoord.safety.bodies import SafetyBody
from qpcoord.safety.shield import Certificates, shield
from qpcoord.world.static import StaticWorld

#: A row counts as met within this (m/s).
ROW_TOLERANCE = 1e-6
#: The rows OSQP is given are tighter than the true ones by this (m/s): above its tolerance.
ROW_BACKOFF = 5e-5
#: A command counts as changed when its velocity moved by more than this (m/s).
CHANGED_TOLERANCE = 1e-6
#: Weight of the barrier slacks in the braking fallback, relative to the largest robot weight.
SLACK_WEIGHT = 1e4
#: OSQP: tolerances below the rows' backoff, and infeasibility certificates only when they are
#: certain (with the defaults, OSQP declares well-posed safety QPs "primal infeasible").
OSQP_SETTINGS: dict[str, Any] = {
    "eps_abs": 1e-5, "eps_rel": 1e-5, "eps_prim_inf": 1e-10, "eps_dual_inf": 1e-10,
    "max_iter": 20000, "polishing": False, "verbose": False,
}  # fmt: skip


@dataclass(frozen=True)
class SafetySettings:
    """Knobs of the safety layer.

    Attributes:
        margin_m: added to every pair's and obstacle's safety distance (absorbs solver
            tolerance and rounding; the metrics count contact at clearance < 0).
        lookahead_m: a unicycle's look-ahead distance ``l``.
        weight_ratio: how much more a robot one priority level higher weighs.
        max_weight_levels: levels beyond which weights stop growing (conditioning).
        reach_factor: rows are kept this many times beyond where they could bind.
        brake_share: the share of a robot's braking capacity one row may count on; the rest
            is left for the other rows it is in (a robot between two converging neighbours
            cannot brake along both normals at once).
        shield: whether the shield certifies every command (off only to show what it adds).
        shield_margin_m: the clearance the shield keeps between stopping trajectories (covers
            the plant's integration error; contact is clearance < 0).
    """

    margin_m: float = 0.01
    lookahead_m: float = 0.15
    weight_ratio: float = 10.0
    max_weight_levels: int = 2
    reach_factor: float = 1.5
    brake_share: float = 0.5
    shield: bool = True
    shield_margin_m: float = 1e-3


@dataclass(frozen=True)
class Rows:
    """Barrier rows ``a^T u >= lo``: robots ``i``, ``j`` (-1 for an obstacle), normals, bounds,
    and a ``key`` that names the row (robot and robot or obstacle) from one step to the next."""

    i: NDArray[Any]
    j: NDArray[Any]
    normals: Array
    lower: Array
    key: NDArray[Any]

    @classmethod
    def empty(cls) -> Rows:
        none = np.zeros(0, int)
        return cls(none, none, np.zeros((0, 2)), np.zeros(0), none)

    def values(self, u: Array) -> Array:
        """``a^T u`` of every row for velocities ``u`` (R, 2)."""
        ui = u[self.i]
        uj = np.where((self.j >= 0)[:, None], u[np.maximum(self.j, 0)], 0.0)
        return np.asarray(np.einsum("kd,kd->k", self.normals, ui - uj))


@dataclass
class SafetyStats:
    """Per robot: sampling times whose command the layer changed, those whose QP was
    infeasible, those the shield made it brake, and those it steered it out of a margin."""

    active: Array
    infeasible: Array
    braking: Array
    recoveries: Array
    steps: int = 0
    filter_ms: list[float] = field(default_factory=list)
    qp_ms: list[float] = field(default_factory=list)
    setups: int = 0
    updates: int = 0


def barrier_rows(bodies: Sequence[SafetyBody], world: StaticWorld, dt_s: float,
                 settings: SafetySettings) -> Rows:  # fmt: skip
    """Every row that could bind this step, pairs first, then obstacles and walls."""
    P = np.array([b.point_m for b in bodies])
    rho = np.array([b.radius_m + b.keep_out_m(dt_s) for b in bodies]) + settings.margin_m
    brake = settings.brake_share * np.array([b.brake_mps2 for b in bodies])
    vmax = np.array([b.speed_max_mps for b in bodies])
    drift = np.array([b.drift_m for b in bodies])
    jump = np.array([b.jump_mps for b in bodies])
    f = settings.reach_factor
    parts: list[tuple[NDArray[Any], NDArray[Any], Array, Array, NDArray[Any]]] = []
    # A row's key: i * width + j for a pair, i * width + R + k for obstacle k (walls last).
    R = len(bodies)
    width = R + world.circle_radii_m.size + len(world.polygons) + 4
    if len(bodies) > 1:
        radius = f * float(reach_gap_m(2 * vmax.max(), 2 * brake.min(), dt_s)) + 2 * rho.max()
        pairs = cKDTree(P).query_pairs(radius, output_type="ndarray")
        if pairs.size:
            i, j = pairs[:, 0], pairs[:, 1]
            rel = P[i] - P[j]
            d = np.linalg.norm(rel, axis=1)
            gap = d - rho[i] - rho[j]
            a = brake[i] + brake[j]
            keep = gap < f * reach_gap_m(vmax[i] + vmax[j] + jump[i] + jump[j], a, dt_s) + (
                drift[i] + drift[j]
            )
            n = rel / np.maximum(d, 1e-12)[:, None]
            lo = -closing_speed_bound(gap, drift[i] + drift[j], a, dt_s, jump[i] + jump[j])
            parts.append((i[keep], j[keep], n[keep], lo[keep], (i * width + j)[keep]))
    reach = f * reach_gap_m(vmax + jump, brake, dt_s) + drift
    robots = np.arange(len(bodies))

    def obstacle(k: int, gap: Array, n: Array) -> None:
        keep = gap < reach
        lo = -closing_speed_bound(gap, drift, brake, dt_s, jump)
        i = robots[keep]
        parts.append((i, np.full(i.size, -1), n[keep], lo[keep], i * width + R + k))

    if world.circle_radii_m.size:
        dist, normals = disc_normals(P, world.circle_centres)
        for k, radius_k in enumerate(world.circle_radii_m):
            obstacle(k, dist[:, k] - radius_k - rho, normals[:, k])
    first = world.circle_radii_m.size
    if world.polygons:
        d, n = polygon_normals(P, world)
        for k in range(len(world.polygons)):
            obstacle(first + k, d[:, k] - rho, n[:, k])
    first += len(world.polygons)
    gaps, wall_n = wall_rows(P, world.bounds)
    for k in range(4):
        obstacle(first + k, gaps[:, k] - rho, np.broadcast_to(wall_n[k], P.shape))
    if not parts:
        return Rows.empty()
    return Rows(*(np.concatenate(x) for x in zip(*parts, strict=True)))


def weights(bodies: Sequence[SafetyBody], settings: SafetySettings) -> Array:
    """``ratio^k``, ``k`` the number of priority levels below the robot (capped)."""
    levels = sorted({b.priority for b in bodies})
    below = np.array([len(levels) - 1 - levels.index(b.priority) for b in bodies])
    return np.asarray(settings.weight_ratio ** np.minimum(below, settings.max_weight_levels))


def components(n: int, rows: Rows) -> Array:
    """Component label of every robot, robots linked by pair rows (union-find)."""
    parent = np.arange(n)

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = int(parent[k])
        return k

    for i, j in zip(rows.i, rows.j, strict=True):
        if j >= 0:
            a, b = root(int(i)), root(int(j))
            if a != b:
                parent[max(a, b)] = min(a, b)
    return np.array([root(k) for k in range(n)])


class SafetyFilter:
    """Turns nominal commands into safe ones; one per run (it keeps its solver)."""

    def __init__(
        self,
        world: StaticWorld,
        robots: int,
        settings: SafetySettings | None = None,
        *,
        reuse_solver: bool = True,
    ) -> None:
        """``reuse_solver=False`` sets OSQP up for every QP (for the benchmark: same result)."""
        self.world = world
        self.settings = settings or SafetySettings()
        self.reuse_solver = reuse_solver
        self.stats = SafetyStats(
            np.zeros(robots, int), np.zeros(robots, int), np.zeros(robots, int),
            np.zeros(robots, int),
        )  # fmt: skip
        self._certificates: Certificates | None = None
        self._solver: osqp.OSQP | None = None
        self._key: tuple[Any, ...] | None = None

    def filter(
        self, bodies: Sequence[SafetyBody], commands: Sequence[Command], dt_s: float
    ) -> list[Command]:
        """The safe command of every robot (the nominal one wherever it is safe)."""
        start = time.perf_counter()
        try:
            return self._filter(bodies, commands, dt_s)
        finally:
            self.stats.filter_ms.append((time.perf_counter() - start) * 1e3)

    def _filter(
        self, bodies: Sequence[SafetyBody], commands: Sequence[Command], dt_s: float
    ) -> list[Command]:
        self.stats.steps += 1
        out, changed = self._barriers(bodies, commands, dt_s)
        if self.settings.shield:
            shielded = shield(bodies, out, self.world, dt_s, self.settings.shield_margin_m,
                              self._certificates)  # fmt: skip
            out = shielded.commands
            self._certificates = shielded.certificates
            self.stats.braking += shielded.braking
            self.stats.recoveries += shielded.recovering
            changed |= shielded.braking | shielded.recovering
        self.stats.active += changed
        return out

    def _barriers(
        self, bodies: Sequence[SafetyBody], commands: Sequence[Command], dt_s: float
    ) -> tuple[list[Command], NDArray[np.bool_]]:
        """The commands that keep every barrier row, and which of them differ from nominal."""
        nominal = np.array([b.nominal_mps for b in bodies])
        changed: NDArray[np.bool_] = np.zeros(len(bodies), bool)
        rows = barrier_rows(bodies, self.world, dt_s, self.settings)
        violated = rows.values(nominal) < rows.lower - ROW_TOLERANCE
        if not violated.any():
            return list(commands), changed
        label = components(len(bodies), rows)
        conflict = np.isin(label, label[rows.i[violated]])
        chosen = np.flatnonzero(conflict)
        start = time.perf_counter()
        u, feasible = self._solve(bodies, rows, chosen, nominal, dt_s, braking=False)
        if not feasible:
            self.stats.infeasible[chosen] += 1
            u, feasible = self._solve(bodies, rows, chosen, nominal, dt_s, braking=True)
            if not feasible:
                u = nominal.copy()
                for k in chosen:
                    u[k] = bodies[int(k)].braking(dt_s)
        self.stats.qp_ms.append((time.perf_counter() - start) * 1e3)
        out = list(commands)
        for k in chosen:
            if np.linalg.norm(u[k] - nominal[k]) > CHANGED_TOLERANCE:
                out[k] = bodies[int(k)].realise(u[k])
                changed[k] = True
        return out, changed

    def _solve(self, bodies: Sequence[SafetyBody], rows: Rows, chosen: NDArray[Any], nominal: Array,
               dt_s: float, *, braking: bool) -> tuple[Array, bool]:  # fmt: skip
        """The QP over the ``chosen`` robots (the others held at nominal); with ``braking``,
        every chosen robot aims to brake and the barrier rows get slack."""
        index = np.full(len(bodies), -1)
        index[chosen] = np.arange(chosen.size)
        mine = np.isin(rows.i, chosen)
        r_i, r_j, r_n, r_key = rows.i[mine], rows.j[mine], rows.normals[mine], rows.key[mine]
        lower = rows.lower[mine]
        # A neighbour outside the QP (none: components are closed) would enter as a constant.
        target = (
            np.array([bodies[int(k)].braking(dt_s) for k in chosen]) if braking else nominal[chosen]
        )
        w = weights(bodies, self.settings)[chosen]
        n, m = 2 * chosen.size, int(mine.sum())
        slack = m if braking else 0
        # One matrix from explicit triplets, zeros included, so that one key is one pattern:
        # input rows block by block, barrier rows n^T u_i - n^T u_j (+ s) >= lower, slacks >= 0.
        G = [bodies[int(k)].bounds[0] for k in chosen]
        h = np.concatenate([bodies[int(k)].bounds[1] for k in chosen])
        sizes = np.array([g.shape[0] for g in G])
        n_in = int(sizes.sum())
        owner = np.repeat(np.arange(chosen.size), sizes)
        G_all = np.concatenate(G)
        data = [G_all.ravel()]
        rr = [np.repeat(np.arange(n_in), 2)]
        cc = [(2 * owner[:, None] + np.arange(2)).ravel()]
        has_j = r_j >= 0
        data += [r_n.ravel(), -r_n[has_j].ravel()]
        rr += [n_in + np.repeat(np.arange(m), 2), n_in + np.repeat(np.flatnonzero(has_j), 2)]
        cc += [
            (2 * index[r_i][:, None] + np.arange(2)).ravel(),
            (2 * index[r_j[has_j]][:, None] + np.arange(2)).ravel(),
        ]
        if slack:
            data += [np.ones(m), np.ones(slack)]
            rr += [n_in + np.arange(m), n_in + m + np.arange(slack)]
            cc += [n + np.arange(m), n + np.arange(slack)]
        shape = (n_in + m + slack, n + slack)
        A = sp.coo_matrix(
            (np.concatenate(data), (np.concatenate(rr), np.concatenate(cc))), shape=shape
        ).tocsc()
        # OSQP meets rows to its tolerance: it is given them tightened by the backoff, so that
        # its solution meets the true rows (checked below) without solving to high accuracy.
        lo = np.concatenate([np.full(n_in, -np.inf), lower + ROW_BACKOFF, np.zeros(slack)])
        up = np.concatenate([h - ROW_BACKOFF, np.full(m + slack, np.inf)])
        diag = np.concatenate([np.repeat(w, 2), np.full(slack, SLACK_WEIGHT * w.max())])
        size = diag.size
        P = sp.csc_matrix((diag, np.arange(size), np.arange(size + 1)), shape=(size, size))
        q = np.concatenate([-np.repeat(w, 2) * target.ravel(), np.zeros(slack)])
        key = (chosen.tobytes(), sizes.tobytes(), r_key.tobytes(), slack)
        if self.reuse_solver and self._solver is not None and key == self._key:
            self._solver.update(q=q, l=lo, u=up, Px=P.data, Ax=A.data)
            self.stats.updates += 1
        else:
            self._solver = osqp.OSQP(algebra="builtin")
            self._solver.setup(P=P, q=q, A=A, l=lo, u=up, **OSQP_SETTINGS)
            self._key = key
            self.stats.setups += 1
        result = self._solver.solve(raise_error=False)
        if result.info.status_val != osqp.SolverStatus.OSQP_SOLVED or result.x is None:
            self._key = None  # a failed solver's state is no warm start
            return nominal, False
        x = np.asarray(result.x)
        out = nominal.copy()
        out[chosen] = x[:n].reshape(-1, 2)
        if not braking:
            met = Rows(r_i, r_j, r_n, lower, r_key).values(out) >= lower - ROW_TOLERANCE
            inside = np.einsum("kd,kd->k", G_all, out[chosen][owner]) <= h + ROW_TOLERANCE
            if not (met.all() and inside.all()):
                return nominal, False
        return out, True
