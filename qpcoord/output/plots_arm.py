"""The three views of paper Fig. 10 for a mobile manipulator: front-lateral, front, from above.

Each view shows the arm (its control points joined in kinematic order) at a few instants, the
executed end-effector trace, the base trace, the end effector's start-goal line (dashed), and
the other robots as the vertical cylinders the arm avoids.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from qpcoord.chords.arm_forces import control_point_paths
from qpcoord.geometry import Array, closest_on_segments
from qpcoord.robots.catalog import get_model
from qpcoord.robots.manipulator import END_EFFECTOR, manipulator_for

if TYPE_CHECKING:
    from mpl_toolkits.mplot3d import Axes3D

    from qpcoord.results.run import RunResult

#: Instants at which the arm is drawn.
ARMS_SHOWN = 9


def _cylinder_3d(ax: Axes3D, x: float, y: float, r: float, h: float, colour: object) -> None:
    t = np.linspace(0.0, 2.0 * np.pi, 40)
    cx, cy = x + r * np.cos(t), y + r * np.sin(t)
    for z in (0.0, h):
        ax.plot(cx, cy, np.full_like(t, z), color=colour, lw=0.8)
    for k in range(0, 40, 5):
        ax.plot([cx[k], cx[k]], [cy[k], cy[k]], [0.0, h], color=colour, lw=0.5)


def _arm_views(result: RunResult, robot: str) -> tuple[Array, Array, list[int]]:
    spec = result.scenario.robots[result.robot_names.index(robot)]
    arm = manipulator_for(get_model(spec.model))
    points = control_point_paths(arm, result.configurations(robot))
    T = points.shape[0]
    shown = np.unique(np.linspace(0, T - 1, min(ARMS_SHOWN, T)).round().astype(int))
    ee = arm.index(END_EFFECTOR)
    return points, points[:, ee], [int(k) for k in shown]


def base_offset_m(result: RunResult, robot: str) -> float:
    """Largest distance of the base from its straight start-goal segment."""
    i = result.robot_names.index(robot)
    spec = result.scenario.robots[i]
    a, b = np.asarray(spec.start.base[:2]), np.asarray(spec.goal.base[:2])
    path = result.poses[:, i, :2]
    closest = closest_on_segments(path, a[None], b[None])[:, 0]
    return float(np.linalg.norm(path - closest, axis=1).max())


def plot_arm_views(result: RunResult, robot: str) -> Figure:
    """Fig. 10's three views of ``robot``'s motion in ``result``."""
    points, ee, shown = _arm_views(result, robot)
    i = result.robot_names.index(robot)
    others = [j for j in range(len(result.robot_names)) if j != i]
    fig = plt.figure(figsize=(16.0, 5.5))
    grid = fig.add_gridspec(1, 3, width_ratios=(1.5, 0.8, 1.3))
    ax3 = fig.add_subplot(grid[0], projection="3d")
    front = fig.add_subplot(grid[1])
    top = fig.add_subplot(grid[2])
    base_radius = result.scenario.robots[i].robot_model().radius_m
    shades = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, len(shown)))
    for k, colour in zip(shown, shades, strict=True):
        p = points[k]
        ax3.plot(p[:, 0], p[:, 1], p[:, 2], "-o", ms=2.5, lw=1.5, color=colour)
        front.plot(p[:, 1], p[:, 2], "-o", ms=2.5, lw=1.2, color=colour)
        top.plot(p[:, 0], p[:, 1], "-o", ms=2.5, lw=1.2, color=colour)
        top.add_patch(Circle(tuple(p[0, :2]), base_radius, fill=False, lw=0.6, color=colour))
    base = points[:, 0]
    line = np.stack([ee[0], ee[-1]])
    for ax_, (a, b) in ((front, (1, 2)), (top, (0, 1))):
        ax_.plot(ee[:, a], ee[:, b], color="crimson", lw=1.8, label="end effector")
        ax_.plot(base[:, a], base[:, b], color="0.25", lw=1.2, label="base")
        ax_.plot(line[:, a], line[:, b], "--", color="k", lw=0.8, label="start-goal line")
        ax_.set_aspect("equal")
    ax3.plot(ee[:, 0], ee[:, 1], ee[:, 2], color="crimson", lw=1.8)
    ax3.plot(base[:, 0], base[:, 1], base[:, 2], color="0.25", lw=1.2)
    ax3.plot(line[:, 0], line[:, 1], line[:, 2], "--", color="k", lw=0.8)
    for j in others:
        spec = result.scenario.robots[j]
        model = spec.robot_model()
        # Drawn where it comes closest to the manipulator's base.
        gap = np.linalg.norm(result.poses[:, j, :2] - result.poses[:, i, :2], axis=1)
        x, y = (float(v) for v in result.poses[int(np.argmin(gap)), j, :2])
        _cylinder_3d(ax3, x, y, model.radius_m, model.height_m, "tab:blue")
        front.add_patch(Rectangle((y - model.radius_m, 0.0), 2 * model.radius_m, model.height_m,
                                  color="tab:blue", alpha=0.35, label=spec.name))  # fmt: skip
        top.add_patch(Circle((x, y), model.radius_m, color="tab:blue", alpha=0.35))
    ax3.view_init(elev=22.0, azim=-60.0)
    ax3.set_title("(a) front-lateral view", fontsize=9)
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.set_box_aspect((3.0, 1.4, 1.0), zoom=1.25)
    front.set_title("(b) front view (looking along x)", fontsize=9)
    front.set_xlabel("y (m)")
    front.set_ylabel("z (m)")
    front.legend(fontsize=7, loc="lower left")
    top.set_title("(c) view from over the floor", fontsize=9)
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    m = result.metrics
    fig.suptitle(
        f"{result.scenario.name} · {result.update} · {robot}: end-effector deviation from its "
        f"line {m.ee_line_dev_max_m:.2g} m, largest base offset from its line "
        f"{base_offset_m(result, robot):.2f} m, collisions {m.collisions}",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def plot_plan_vs_executed(result: RunResult, robot: str) -> Figure:
    """Paper Fig. 11: where the plan puts the base and the end effector, and where they go.

    From above: the planned base path (dashed) and the executed one (solid) with the base's
    heading at a few instants, and the same for the end effector; beside it, the distances
    between plan and execution over time.
    """
    spec = result.scenario.robots[result.robot_names.index(robot)]
    model = get_model(spec.model)
    arm = manipulator_for(model)
    executed = result.configurations(robot)
    planned = result.planned_configurations.get(robot, executed)
    ee = arm.index(END_EFFECTOR)
    ee_exec = control_point_paths(arm, executed)[:, ee]
    ee_plan = control_point_paths(arm, planned)[:, ee]
    fig, (top, gaps) = plt.subplots(1, 2, figsize=(13.0, 4.8), width_ratios=(1.6, 1.0))
    for j, other in enumerate(result.scenario.robots):
        if other.name != robot:
            x, y = result.poses[-1, j, :2]
            top.add_patch(Circle((float(x), float(y)), other.robot_model().radius_m,
                                 color="tab:blue", alpha=0.35))  # fmt: skip
    top.plot(planned[:, 0], planned[:, 1], "--", color="0.4", lw=1.2, label="base, planned")
    top.plot(executed[:, 0], executed[:, 1], color="0.1", lw=1.6, label="base, executed")
    top.plot(
        ee_plan[:, 0], ee_plan[:, 1], "--", color="salmon", lw=1.2, label="end effector, planned"
    )
    top.plot(ee_exec[:, 0], ee_exec[:, 1], color="crimson", lw=1.6, label="end effector, executed")
    T = executed.shape[0]
    for k in np.unique(np.linspace(0, T - 1, min(ARMS_SHOWN, T)).round().astype(int)):
        for q, colour in ((planned[k], "0.5"), (executed[k], "0.1")):
            top.add_patch(Circle((q[0], q[1]), model.radius_m, fill=False, lw=0.6, color=colour))
            dx, dy = model.radius_m * np.cos(q[2]), model.radius_m * np.sin(q[2])
            top.arrow(q[0], q[1], dx, dy, width=0.01, head_width=0.06,
                      length_includes_head=True, color=colour)  # fmt: skip
    top.set_aspect("equal")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    top.legend(fontsize=7, loc="best")
    top.set_title("from above: plan (dashed) and execution (solid)", fontsize=9)
    t = result.times_s
    gaps.plot(t, np.linalg.norm(executed[:, :2] - planned[:, :2], axis=1), color="0.1",
              label="base")  # fmt: skip
    gaps.plot(t, np.linalg.norm(ee_exec - ee_plan, axis=1), color="crimson", label="end effector")
    gaps.set_xlabel("t (s)")
    gaps.set_ylabel("executed - planned (m)")
    gaps.legend(fontsize=8)
    gaps.set_title("distance from the plan", fontsize=9)
    rm = result.robot_metrics[result.robot_names.index(robot)]
    fig.suptitle(
        f"{result.scenario.name} · {result.update} · {robot} ({result.scenario.method.application}"
        f" application, {model.drive.value} base): base tracking error "
        f"{rm.tracking_err_max_m:.3f} m, end effector off its plan {rm.ee_plan_dev_max_m:.3f} m,"
        f" goal reached {rm.reached}",
        fontsize=10,
    )
    fig.tight_layout()
    return fig
