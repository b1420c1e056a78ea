r"""Shortcuts: a chord gives up a detour that nothing needs any more.

Repulsion bends a chord around the robots in its way, and with time-indexed repulsion around
where they *will* be; the elastic force then pulls it straight -- but only locally. Once the
other robot has gone, or has settled on the far side, the chord can stay wrapped around the
place where it was (its way poses balanced between elastic pull and the other's repulsion), and
the robot drives the whole loop. In a 4-robot circle swap, one robot drove 16.5 m for a 6 m swap
this way. Elastic bands (Quinlan and Khatib 1993) remove such slack by replacing a stretch of
the band by a shorter free one; this is that rule on the guidance graph.

**Rule.** Every ``every_s`` (robots in turn), a robot that has not settled compares the rest of
its chord with the guidance path from where it stands (the shortest path among the static
obstacles and the robots that have settled, :mod:`qpcoord.planning.guidance`). If the chord is
longer by more than ``slack`` times the path plus ``min_gain_m``, and the path is *clear*, the
chord is laid anew along it (:meth:`~qpcoord.agents.protocol.Agent.shortcut`; counted in
``shortcuts``).

**Detours around the parked.** A robot whose chord passes closer than the guidance margin
(footprint to footprint) to a robot that has settled beside a static obstacle -- closer to it
than the robot's width plus the guidance margin, so that side is closed: the rest of an aisle
beside a robot parked in it -- is rerouted at its check, among the static obstacles and the
settled robots, without waiting to be stuck (:mod:`qpcoord.run.deadlocks`): parked robots do
not move, and the shortest way that passes them is the way to take. Where that way does not
exist the chord is kept. Counted with the shortcuts, and backed off like them. In open space,
and along the world's walls, a chord passes a parked robot as before: repulsion bends it.

A shortcut that was wrong -- the chord bends into a detour again because something did need
it -- must not repeat every second: after its ``k``-th shortcut a robot waits ``every_s 2^k``
before the next check (exponential backoff).

**Clear** means clear in time: the robot runs the path at its top speed, every robot it must
avoid (higher or equal priority) and has not settled runs the rest of its own chord at its
present speed (a robot that stands still stays where it is), and at every ``probe_s`` along the
way their footprints keep ``clearance_m`` apart. A detour around a robot that still stands in the
way is kept; one around a robot that has left is given up.

Off with ``deadlock_window: 0``, like the deadlock rule (the paper's raw method).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from qpcoord.agents.protocol import Agent
from qpcoord.geometry import Array, points_at_arc_lengths, polyline_length
from qpcoord.planning.guidance import GUIDANCE_MARGIN_M
from qpcoord.run.deadlocks import obstacle_gaps, parked_across
from qpcoord.world.static import StaticWorld


@dataclass(frozen=True)
class ShortcutSettings:
    """When a chord's detour is given up (module docstring)."""

    every_s: float = 1.0
    slack: float = 0.15
    min_gain_m: float = 0.5
    clearance_m: float = 0.3
    probe_s: float = 0.2


def timed(path: Array, speed_mps: float, times_s: Array) -> Array:
    """Where a robot running ``path`` at ``speed_mps`` is at ``times_s`` (held at its end)."""
    return points_at_arc_lengths(path, speed_mps * times_s)


@dataclass
class ShortcutMonitor:
    """Checks the robots' chords in turn and shortens those whose detour nothing needs."""

    robots: int
    dt_s: float
    settings: ShortcutSettings = field(default_factory=ShortcutSettings)
    #: The static world, for robots parked beside its obstacles (none: that rule is off).
    world: StaticWorld | None = None
    taken: Array = field(init=False)

    def __post_init__(self) -> None:
        self.taken = np.zeros(self.robots, int)
        self._every = max(1, round(self.settings.every_s / self.dt_s))
        self._not_before = np.zeros(self.robots, int)

    def check(self, step: int, agents: Sequence[Agent]) -> None:
        """After a sampling time: the robots whose turn it is try a shortcut."""
        due = [i for i in range(len(agents))
               if (step + i) % self._every == 0 and step >= self._not_before[i]]  # fmt: skip
        if not due:
            return
        settled = np.array([a.settled(self.dt_s) for a in agents])
        positions = np.array([a.state.position for a in agents])
        radii = np.array([a.model.radius_m for a in agents])
        s = self.settings
        parked = np.flatnonzero(settled)
        parked_gaps = (
            obstacle_gaps(self.world, positions, radii, parked) if self.world is not None
            else np.full(parked.size, np.inf)
        )  # fmt: skip
        for i in due:
            if settled[i]:
                continue
            across = parked_across(agents[i], positions, radii, i, parked, parked_gaps,
                                   GUIDANCE_MARGIN_M)  # fmt: skip
            if across.size:
                if agents[i].reroute(positions[settled], radii[settled], fallback=False):
                    self.taken[i] += 1
                self._not_before[i] = step + self._every * 2 ** int(self.taken[i])
                continue
            accept = partial(self.clear, i=i, agents=agents, settled=settled)
            if agents[i].shortcut(accept, s.slack, s.min_gain_m, positions[settled],
                                  radii[settled]):  # fmt: skip
                self._not_before[i] = step + self._every * 2 ** int(self.taken[i])
                self.taken[i] += 1

    def clear(self, path: Array, i: int, agents: Sequence[Agent], settled: Array) -> bool:
        """Whether robot ``i`` can run ``path`` at top speed keeping ``clearance_m`` from every
        moving robot it must avoid, each running the rest of its chord at its present speed
        (the settled ones are obstacles of the path already)."""
        me = agents[i]
        duration = polyline_length(path) / me.model.v_max_mps
        times = np.arange(0.0, duration + self.settings.probe_s, self.settings.probe_s)
        mine = timed(path, me.model.v_max_mps, times)
        for j, other in enumerate(agents):
            if j == i or settled[j] or other.priority > me.priority:
                continue
            here = other.state.position
            speed = float(np.hypot(*other.state.vel_mps))
            rest = np.vstack([here, other.base_chord[other.chord.pursued :]])
            theirs = timed(rest, speed, times)
            gap = np.linalg.norm(mine - theirs, axis=1) - me.model.radius_m - other.model.radius_m
            if gap.min() < self.settings.clearance_m:
                return False
        return True
