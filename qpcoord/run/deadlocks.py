"""Deadlocks: a robot that stops making progress toward its goal, and the rule that frees it.

**Detection.** A robot that has not settled is *stuck* when its distance to the goal has not
dropped ``progress_m`` below its best so far for ``window_s``. Chords are local: robots of one
level swapping places can balance each other's repulsion, a robot can face a crowd parked
across its way, and the safety layer holds robots that would otherwise collide.

**Resolution** (a detour on the guidance graph). The stuck robot's chord is laid anew along the
shortest path from where it stands to its goal among the static obstacles *and* the robots that
block it -- every robot within ``2 d_r`` of its footprint (where the repulsion of the two
meets), taken as a disc where it stands
(:meth:`~qpcoord.agents.protocol.Agent.reroute`). The visibility graph picks one side of each
blocker deterministically, which breaks the symmetry that kept the robots balanced. A tracked
base keeps its pass radius more from the blockers where a path does (it follows its plan
within about that). The path is the new chord even where it is straight (a stuck chord can be
bunched in a pocket of Eq. 3 that has a free way out), and the ranges toward what does not move
become the clearances the path keeps (:mod:`qpcoord.agents.fields`), so that Eq. 3 does not push
the new chord back into the pocket. Its window then starts over; a resolution *counts*
(``deadlocks_resolved``) when the robot gains ``progress_m`` within the next window.

**Parked across its way.** A robot at home (settled, or pushed off its goal by less than its
radius) beside a static obstacle, closer to it than the stuck robot's width plus the guidance
margin, that the stuck robot's chord passes within ``d_r`` of is a blocker too, however far
ahead: a robot parked in an aisle the chord runs through leaves a gap the chord squeezes into
and the robot cannot pass, and the robot stands where it is, out of ``2 d_r`` of it, its plan
unable to reach the gap (a warehouse's last Scout, metres short of a Xavier parked in the aisle
its chord takes: it stood there for a minute).

**Parked blockers are remembered.** A robot settled at its goal that has blocked a robot once
stays among that robot's blockers at every later reroute, for as long as it stays settled, even
when the robot has backed away out of ``2 d_r`` of it. Without that memory a robot in a gap
between two parked robots barely wider than itself is rerouted around them, backs out, and from
there is rerouted straight into the same gap, the two robots no longer within reach: it
shuttles between the gap and the way around until the time limit (a skid-steered Bullwinkle in
the mixed 16-robot corridor of seed 1). A parked robot stays remembered while it is *home*:
settled, or pushed off its goal by less than its own radius -- a robot pressed by the one it
blocks gives way a little and comes back, and forgotten while pushed it let the reroute send
the blocked robot straight back into the same gap (the mixed 16-robot corridor of seed 3: a
Bullwinkle shuttled there for 18 s). A robot that moves on is dropped from the memory.

**Revised priorities.** A stuck robot whose priority was set by the ordering rule
(``priority: auto``) also swaps priorities with the highest-priority automatically ranked robot
that blocks it and outranks it (:mod:`qpcoord.planning.priorities`; ``priority_swaps``), unless
the two have swapped before: each pair swaps at most once in a run, so the revised order
settles after finitely many swaps. Without that rule two robots that block each other trade
the right of way back and forth, each window giving it to the one that has just lost it, and
neither gets through (navground's 32-agent cross: 433 swaps in 90 s, 4 of 32 robots home).

**A swap is for a mutual block.** At a robot's first detection in a row, a blocker that is
*moving on* -- not settled, and ``progress_m`` closer to its own goal within the last window --
is not swapped with: it is passing, and the reroute alone gets the stuck robot round it. Only
a robot still stuck a window later (its second detection without progress in between) swaps
with any blocker. Before, a robot pushed off its goal by a passing higher robot was stuck a
window later, took that robot's right of way while it was still passing, and pushed it back
the way it had come: on navground's 8-agent corridor of seed 3 a robot was swept back 1.7 m
that way and arrived at 24.0 s, at 15.9 s with the rule (``benchmarks/navground_seeds.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from qpcoord.agents.protocol import Agent
from qpcoord.geometry import Array, Index, closest_on_segments
from qpcoord.planning.guidance import GUIDANCE_MARGIN_M
from qpcoord.world.obstacles import ObstacleField
from qpcoord.world.static import StaticWorld


def obstacle_gaps(world: StaticWorld, positions: Array, radii: Array, others: Index) -> Array:
    """How far the robots ``others`` (K,) stand from the nearest static obstacle (a circle or a
    polygon, not the world's walls), footprint to footprint: (K,), ``inf`` with none. A robot
    parked less than a robot's width from one closes the passage on that side to it."""
    if others.size == 0 or not (world.polygons or world.circle_radii_m.size):
        return np.full(others.size, np.inf)
    field = ObstacleField(disc_centres=world.circle_centres, disc_radii_m=world.circle_radii_m,
                          polygons=world.polygons, polygon_stack=world.polygon_stack)  # fmt: skip
    clearance, _ = field.clearance(positions[others], 0.0)
    return np.asarray(clearance.min(axis=1) - radii[others])


def parked_across(agent: Agent, positions: Array, radii: Array, i: int, parked: Index,
                  parked_gaps: Array, within_m: float) -> Index:  # fmt: skip
    """The robots of ``parked`` (their :func:`obstacle_gaps`, ``parked_gaps``) that leave
    robot ``i`` no room beside an obstacle -- less than its width plus the guidance margin --
    and that its chord, from where it stands, passes within ``within_m`` of."""
    narrow = parked[parked_gaps < 2.0 * radii[i] + GUIDANCE_MARGIN_M]
    return narrow[chord_gaps(agent, positions, radii, i, narrow) < within_m]


def chord_gaps(agent: Agent, positions: Array, radii: Array, i: int, others: Index) -> Array:
    """How close robot ``i``'s chord, from where it stands, passes the robots ``others`` (K,)
    standing where they are, footprint to footprint: (K,)."""
    path = np.vstack([positions[i], agent.base_chord[agent.chord.pursued :]])
    if others.size == 0 or path.shape[0] < 2:
        return np.full(others.size, np.inf)
    closest = closest_on_segments(positions[others], path[:-1], path[1:])  # (K, P-1, 2)
    reach = np.linalg.norm(closest - positions[others][:, None], axis=2).min(axis=1)
    return np.asarray(reach - radii[others] - radii[i])


@dataclass(frozen=True)
class DeadlockSettings:
    """``window_s`` without ``progress_m`` of progress makes a robot stuck."""

    window_s: float = 3.0
    progress_m: float = 0.1


@dataclass
class DeadlockMonitor:
    """Watches every robot's progress and reroutes the stuck ones."""

    robots: int
    d_r_m: float
    settings: DeadlockSettings = field(default_factory=DeadlockSettings)
    #: Per robot, whether its priority is automatic (and may be revised); none by default.
    ranked: Sequence[bool] = ()
    #: The static world, for robots parked beside its obstacles (none: that rule is off).
    world: StaticWorld | None = None
    resolved: Array = field(init=False)
    detected: Array = field(init=False)
    swaps: int = field(init=False, default=0)
    #: The pairs of robots that have swapped priorities (each pair swaps once).
    swapped: set[frozenset[int]] = field(init=False, default_factory=set)

    def __post_init__(self) -> None:
        self.ranked = list(self.ranked) or [False] * self.robots
        self.resolved = np.zeros(self.robots, int)
        self.detected = np.zeros(self.robots, int)
        self._best = np.full(self.robots, np.inf)
        self._since = np.zeros(self.robots)
        self._pending = np.zeros(self.robots, bool)
        #: Per robot, when it last came ``progress_m`` closer to its goal, and how many times in
        #: a row it has been found stuck since.
        self._progress_at = np.full(self.robots, -np.inf)
        self._strikes = np.zeros(self.robots, int)
        #: Per robot, the settled robots that have blocked it (kept while they stay settled).
        self._parked_blockers: list[set[int]] = [set() for _ in range(self.robots)]

    def check(self, t_s: float, agents: Sequence[Agent], dt_s: float) -> None:
        """After a sampling time: update progress, count resolutions, reroute the stuck."""
        s = self.settings
        positions = np.array([a.state.position for a in agents])
        radii = np.array([a.model.radius_m for a in agents])
        settled = [a.settled(dt_s) for a in agents]
        to_goal = [float(np.linalg.norm(positions[i] - a.goal)) for i, a in enumerate(agents)]
        # Pushed off its goal by less than its radius: home, for the memory of parked blockers.
        pushed = np.array(to_goal) <= radii
        for i, a in enumerate(agents):
            distance = to_goal[i]
            if distance < self._best[i] - s.progress_m or settled[i]:
                if not settled[i]:
                    self._progress_at[i] = t_s
                self._strikes[i] = 0
                self._best[i], self._since[i] = min(distance, self._best[i]), t_s
                if self._pending[i]:
                    self.resolved[i] += 1
                    self._pending[i] = False
                continue
            if t_s - self._since[i] < s.window_s:
                continue
            gaps = np.linalg.norm(positions - positions[i], axis=1) - radii - radii[i]
            near = {j for j in range(len(agents)) if j != i and gaps[j] < 2 * self.d_r_m}
            home = {j for j in range(len(agents)) if j != i and (settled[j] or pushed[j])}
            near |= self._parked_ahead(a, positions, radii, i, home)
            self._parked_blockers[i] = (self._parked_blockers[i] | near) & home
            blockers = sorted(near | self._parked_blockers[i])
            self.detected[i] += 1
            self._strikes[i] += 1
            candidates = blockers
            if self._strikes[i] == 1:  # a swap is for a mutual block (module docstring)
                moving_on = t_s - self._progress_at < s.window_s
                candidates = [j for j in blockers if settled[j] or not moving_on[j]]
            self._swap_priority(i, candidates, agents)
            # A resolution is pending whenever the chord was laid anew, along a route or straight.
            before = a.chord
            a.reroute(positions[blockers], radii[blockers])
            self._pending[i] = a.chord is not before
            self._best[i], self._since[i] = distance, t_s

    def _parked_ahead(
        self, agent: Agent, positions: Array, radii: Array, i: int, home: set[int]
    ) -> set[int]:
        """The robots at home beside a static obstacle, leaving robot ``i`` no room to pass on
        that side, that its chord, from where it stands, passes within ``d_r`` of (footprint to
        footprint): parked across its way, however far ahead."""
        if self.world is None:
            return set()
        parked = np.array(sorted(home), np.intp)
        gaps = obstacle_gaps(self.world, positions, radii, parked)
        return {int(j) for j in parked_across(agent, positions, radii, i, parked, gaps,
                                              self.d_r_m)}  # fmt: skip

    def _swap_priority(self, i: int, blockers: list[int], agents: Sequence[Agent]) -> None:
        """Swap priorities with the highest automatically ranked blocker that outranks ``i``
        and has not swapped with it before."""
        if not self.ranked[i]:
            return
        above = [
            j
            for j in blockers
            if self.ranked[j]
            and agents[j].priority < agents[i].priority
            and frozenset((i, j)) not in self.swapped
        ]
        if not above:
            return
        j = min(above, key=lambda k: (agents[k].priority, k))
        agents[i].priority, agents[j].priority = agents[j].priority, agents[i].priority
        self.swapped.add(frozenset((i, j)))
        self.swaps += 1
