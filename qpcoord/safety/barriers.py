r"""Braking-aware barrier rows in discrete time (after Wang, Ames and Egerstedt, T-RO 2017).

Every robot is a point ``P`` (its base centre, or a unicycle's look-ahead point) with a disc of
radius ``rho`` that covers its footprint over the sampling time. The safety QP chooses ``u``, the
velocity of ``P`` over the next step: ``P' = P + u dt``, and ``P`` moves on that straight segment
(the metrics assume the same; a unicycle's curved motion is inside ``rho``, see
:mod:`qpcoord.safety.bodies`).

**Gap over the step.** For a pair with ``d = |P_i - P_j|``, unit normal ``n = (P_i - P_j)/d`` and
gap ``g = d - rho_i - rho_j``, the distance is convex along the relative segment, so for
``t`` in ``[0, dt]``

.. math::

    |P_i - P_j + (u_i - u_j) t| \ge d + n^T (u_i - u_j) t = d - c\,t,
    \qquad c = -n^T (u_i - u_j)

(``c`` the closing speed): the gap never drops below ``g - c dt`` during the step.

**Braking barrier.** The zeroing barrier of Wang et al. is
:math:`h = \sqrt{2 a (d - D)} + \Delta p^T \Delta v / |\Delta p| \ge 0`: the closing speed is one
the pair can still brake to zero with deceleration ``a`` before contact. Its exact discrete-time
form for a command held over ``dt`` is: after moving ``dt`` at closing speed ``c`` the pair can
still stop in the gap left,

.. math::

    c^2 \le 2 a (g - c\,dt) \iff c \le c_{max}(g) = -a\,dt + \sqrt{a^2 dt^2 + 2 a g},

a row linear in the inputs: :math:`n^T (u_i - u_j) \ge -c_{max}(g)` (with drift,
:func:`closing_speed_bound`). It implies
``g - c dt >= c^2 / 2a >= 0``: no contact during the step, in continuous time. It is invariant
under braking: if ``c <= c_max(g)`` and the pair then brakes, ``c' = c - a dt`` and
``g' >= g - c dt`` give ``c'^2 + 2 a dt c' = c^2 - a^2 dt^2 <= 2 a (g - c dt) <= 2 a g'``, so
``c' <= c_max(g')``: the QP stays feasible when it matters, the point of a braking-aware barrier
(a barrier on distance alone becomes infeasible exactly when it is needed). With ``g <= 0`` (a
pair already inside its margins) the row asks for ``c <= 0``: no closer.

``a`` is what the pair can always achieve along ``n``: ``a_i + a_j`` for two robots (each brakes),
``a_i`` against a static obstacle or a wall. The same row holds against the closest point of a
static disc or convex polygon (the distance to a convex set is convex, so the bound above
holds with ``n`` the outward normal at the closest point) and against each wall (a half-plane,
exactly linear).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from qpcoord.geometry import Array
from qpcoord.world.polygon_clearance import polygon_clearance

if TYPE_CHECKING:
    from qpcoord.world.static import StaticWorld


def closing_speed_limit(gap_m: Array | float, brake_mps2: Array | float, dt_s: float) -> Array:
    """:math:`c_{max}(g)`, the largest closing speed over the next step (m/s); 0 for ``g <= 0``."""
    g = np.maximum(np.asarray(gap_m, float), 0.0)
    a = np.asarray(brake_mps2, float)
    return np.asarray(-a * dt_s + np.sqrt((a * dt_s) ** 2 + 2.0 * a * g))


def closing_speed_bound(
    gap_m: Array | float,
    drift_m: Array | float,
    brake_mps2: Array | float,
    dt_s: float,
    jump_mps: Array | float = 0.0,
) -> Array:
    """The row's bound on the closing speed when the points may drift ``drift_m`` off their
    segments over the step (a unicycle's arc, see :mod:`qpcoord.safety.bodies`):
    ``c_max(g - delta)`` while ``g >= delta``; below, ``(g - delta) / dt`` -- part the pair just
    enough that the gap at the next sample stays >= 0 -- and ``-delta / dt`` once ``g < 0``
    (the gap never shrinks). The gap at every sample then stays >= 0 whenever the row holds,
    and so does the gap of the true footprints in between (they lie inside the discs).

    ``jump_mps``: how much the closing speed can grow between the end of this step and the
    start of the next without any input (a unicycle's look-ahead velocity turns with its
    heading, ``P' = R(w dt) u``, by up to ``|u| w dt``); the bound keeps that much in reserve,
    so the next step starts where braking still keeps the row."""
    g = np.asarray(gap_m, float)
    delta = np.asarray(drift_m, float)
    braking = closing_speed_limit(g - delta, brake_mps2, dt_s)
    inside = np.where(g < 0.0, -delta, g - delta) / dt_s
    return np.asarray(np.where(g >= delta, braking, inside) - np.asarray(jump_mps, float))


def reach_gap_m(speed_mps: Array | float, brake_mps2: Array | float, dt_s: float) -> Array:
    """The gap beyond which a row can never bind: ``c_max(g) >= V`` for the top closing speed
    ``V`` iff ``g >= V^2 / 2a + V dt``."""
    v = np.asarray(speed_mps, float)
    return np.asarray(v**2 / (2.0 * np.asarray(brake_mps2, float)) + v * dt_s)


def disc_normals(points: Array, centres: Array) -> tuple[Array, Array]:
    """Distance (N, K) and unit normals (N, K, 2) from disc centres to points."""
    rel = points[:, None, :] - centres[None, :, :]
    dist = np.linalg.norm(rel, axis=-1)
    n = rel / np.maximum(dist, 1e-12)[..., None]
    return dist, n


def polygon_normals(points: Array, world: StaticWorld) -> tuple[Array, Array]:
    """Signed distance (N, P) to each of the world's polygons and the unit normals (N, P, 2)
    pointing away from them (``+y`` on a boundary), in one compiled pass
    (:func:`~qpcoord.world.polygon_clearance.polygon_clearance`)."""
    vertices, offsets = world.polygon_stack
    return polygon_clearance(np.ascontiguousarray(points, float), vertices, offsets, 0.0)


def wall_rows(points: Array, bounds: Array) -> tuple[Array, Array]:
    """Gap of each point to the four walls (N, 4), inward normals (4, 2): xmin, ymin, xmax, ymax."""
    xmin, ymin, xmax, ymax = (float(b) for b in bounds)
    gaps = np.stack(
        [points[:, 0] - xmin, points[:, 1] - ymin, xmax - points[:, 0], ymax - points[:, 1]], axis=1
    )
    normals = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    return gaps, normals
