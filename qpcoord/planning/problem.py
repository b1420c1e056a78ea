"""What a level's NLP is given: settings, references, and obstacles as time-indexed slots."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpcoord.geometry import Array, points_at_arc_lengths, resample

#: A far-away position for unused obstacle slots (m).
FAR_M = 1e3


@dataclass(frozen=True)
class PlannerSettings:
    """Knobs of the base planner (see the module docstring)."""

    knots: int = 40
    margin_m: float = 0.05
    obstacle_slots: int = 8
    polygon_spacing_m: float = 0.2
    nominal_speed_fraction: float = 0.8
    w_ref: float = 1.0
    w_goal: float = 10.0
    w_dv: float = 1.0
    w_dw: float = 0.1
    w_heading: float = 5.0
    max_iter: int = 200
    #: Levels with more bases than this are planned one base at a time (see planning.levels).
    max_coupled: int = 4
    #: Penalty per unit of slack (m^2) on a soft obstacle clearance (a base planned alone).
    w_slack: float = 1e3


def reference_path(path: Array, speed_mps: float, step_s: float, knots: int) -> Array:
    """Points (N+1, 2) along ``path`` at ``speed * h * k`` of arc length, held at its end."""
    s: Array = speed_mps * step_s * np.arange(knots + 1, dtype=float)
    return points_at_arc_lengths(path, s)


def polygon_samples(vertices: Array, spacing_m: float) -> Array:
    """Points along a polygon's boundary, at most ``spacing_m`` apart: (P, 2)."""
    closed = np.vstack([vertices, vertices[:1]])
    length = float(np.sum(np.linalg.norm(np.diff(closed, axis=0), axis=1)))
    n = max(int(np.ceil(length / spacing_m)) + 1, 4)
    return resample(closed, n)[:-1]


@dataclass(frozen=True)
class Obstacles:
    """Obstacle slots for one solve: trajectories (K, N+1, 2) and radii (K,)."""

    paths: Array
    radii_m: Array

    @classmethod
    def empty(cls, knots: int) -> Obstacles:
        return cls(np.zeros((0, knots + 1, 2)), np.zeros(0))

    def nearest(self, refs: Array, slots: int, reach_m: float = np.inf) -> tuple[Obstacles, int]:
        """The ``slots`` obstacles that come closest to the references (R, N+1, 2), padded, and
        how many of those left out come within ``reach_m`` of a reference (beyond their radius):
        obstacles the plan could have had to avoid, dropped."""
        knots = refs.shape[1] - 1
        dropped = 0
        if self.radii_m.shape[0] > slots:
            gap = np.linalg.norm(self.paths[:, None] - refs[None], axis=-1).min(axis=(1, 2))
            order = np.argsort(gap - self.radii_m)
            keep, rest = order[:slots], order[slots:]
            dropped = int(np.count_nonzero(gap[rest] - self.radii_m[rest] < reach_m))
            paths, radii = self.paths[keep], self.radii_m[keep]
        else:
            paths, radii = self.paths, self.radii_m
        pad = slots - radii.shape[0]
        far = np.full((pad, knots + 1, 2), FAR_M) + np.arange(pad)[:, None, None] * 10.0
        kept = Obstacles(np.concatenate([paths, far]), np.concatenate([radii, np.zeros(pad)]))
        return kept, dropped
