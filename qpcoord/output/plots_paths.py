"""Paper-style figures (Figs. 5-9): start and goal poses, chords at a few instants, footprints
along the paths, and a legend naming each robot with its model and priority.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrow, Polygon, Rectangle

if TYPE_CHECKING:
    from qpcoord.results.run import RunResult

#: How many chord snapshots and footprints a figure shows per robot.
CHORDS_SHOWN = 4
FOOTPRINTS_SHOWN = 8
#: Up to this many robots a legend in a corner names them; more are named at their starts.
LEGEND_ROBOTS = 6
#: Path line styles, with the colours: a distinct pair for every robot up to 20 x 4.
STYLES = ("-", "--", "-.", ":")
#: The figure's width (in), and the bounds of its height: the world's aspect ratio between.
FIGURE_WIDTH_IN = 7.5
FIGURE_HEIGHT_IN = (3.5, 9.0)


def _colours(n: int) -> list[tuple[float, float, float, float]]:
    """Ten distinct colours up to ten robots (the paper's figures), twenty beyond."""
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(i % cmap.N) for i in range(n)]


def _style(i: int, n: int) -> str:
    """Robot ``i``'s path style: solid until the colours repeat, then the next style."""
    return STYLES[(i // (10 if n <= 10 else 20)) % len(STYLES)]


def _figure_size(result: RunResult) -> tuple[float, float]:
    """The figure's size from the world's aspect ratio: no half-blank figures."""
    xmin, ymin, xmax, ymax = result.scenario.world.bounds
    height = FIGURE_WIDTH_IN * (ymax - ymin) / max(xmax - xmin, 1e-9) + 1.0
    return FIGURE_WIDTH_IN, float(np.clip(height, *FIGURE_HEIGHT_IN))


def _draw_world(ax: Axes, result: RunResult) -> None:
    world = result.scenario.world
    xmin, ymin, xmax, ymax = world.bounds
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, lw=1.5, color="0.3"))
    for o in world.obstacles:
        if o.circle is not None:
            cx, cy = o.circle.center
            ax.add_patch(Circle((cx, cy), o.circle.radius, color="0.55", alpha=0.8))
        elif o.polygon is not None:
            ax.add_patch(Polygon(np.asarray(o.polygon), closed=True, color="0.55", alpha=0.8))
    ax.set_xlim(xmin - 0.2, xmax + 0.2)
    ax.set_ylim(ymin - 0.2, ymax + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _pose_arrow(ax: Axes, pose: np.ndarray, radius: float, colour: object, filled: bool) -> None:
    x, y, th = pose
    ax.add_patch(
        Circle((x, y), radius, fill=filled, alpha=0.35 if filled else 1.0, color=colour, lw=1.5)
    )
    ax.add_patch(
        FancyArrow(x, y, radius * np.cos(th), radius * np.sin(th), width=0.02, head_width=0.08,
                   length_includes_head=True, color=colour)
    )  # fmt: skip


def plot_paths(result: RunResult) -> Figure:
    fig, ax = plt.subplots(figsize=_figure_size(result))
    _draw_world(ax, result)
    n = len(result.robot_names)
    colours = _colours(n)
    n_snap = result.chords.shape[0]
    shown = np.unique(np.linspace(0, n_snap - 1, min(CHORDS_SHOWN, n_snap)).round().astype(int))
    T = result.times_s.shape[0]
    marks = np.unique(np.linspace(0, T - 1, min(FOOTPRINTS_SHOWN, T)).round().astype(int))
    for i, spec in enumerate(result.scenario.robots):
        c = colours[i]
        radius = spec.robot_model().radius_m
        for rank, s in enumerate(shown):
            chord = result.chords[s, i]
            ax.plot(chord[:, 0], chord[:, 1], ls="--", lw=0.8, marker=".", ms=3, color=c,
                    alpha=0.35 + 0.5 * rank / max(len(shown) - 1, 1))  # fmt: skip
        path = result.poses[:, i, :2]
        label = f"{spec.name} ({spec.model}, priority {spec.rank})"
        ax.plot(path[:, 0], path[:, 1], lw=2.0, color=c, ls=_style(i, n), label=label)
        if n > LEGEND_ROBOTS:
            x, y = spec.start.base[:2]
            ax.annotate(spec.name, (x, y), xytext=(x, y + 1.15 * radius), textcoords="data",
                        ha="center", va="bottom", fontsize=6, color=c)  # fmt: skip
        for k in marks:
            ax.add_patch(Circle(tuple(path[k]), radius, fill=False, lw=0.6, color=c, alpha=0.6))
        _pose_arrow(ax, np.asarray(spec.start.base), radius, c, filled=False)
        _pose_arrow(ax, np.asarray(spec.goal.base), radius, c, filled=True)
    m = result.metrics
    ax.set_title(
        f"{result.scenario.name} · {result.update} · {result.scenario.method.modification}\n"
        f"success {m.success}, collisions {m.collisions}, min clearance {m.min_clearance_m:.2f} m, "
        f"makespan {m.makespan_s:.1f} s",
        fontsize=9,
    )
    if n <= LEGEND_ROBOTS:
        ax.legend(loc="upper left", fontsize=8, framealpha=0.85)
    ax.text(0.99, 0.01, "dashed: elastic chords at a few instants; hollow: start, filled: goal",
            transform=ax.transAxes, ha="right", va="bottom", fontsize=7, color="0.3")  # fmt: skip
    fig.tight_layout()
    return fig


def animate(result: RunResult, path: object, fps: int = 10, max_frames: int = 150) -> None:
    """Write ``motion.gif``: robots and their chords over time."""
    fig, ax = plt.subplots(figsize=(6.0, 5.6))
    _draw_world(ax, result)
    colours = _colours(len(result.robot_names))
    radii = [s.robot_model().radius_m for s in result.scenario.robots]
    discs = [Circle((0.0, 0.0), r, color=c, alpha=0.5) for r, c in zip(radii, colours, strict=True)]
    for disc in discs:
        ax.add_patch(disc)
    chords = [ax.plot([], [], ls="--", marker=".", ms=3, lw=0.8, color=c)[0] for c in colours]
    trails = [ax.plot([], [], lw=1.5, color=c)[0] for c in colours]
    title = ax.set_title("")
    T = result.times_s.shape[0]
    frames = np.unique(np.linspace(0, T - 1, min(max_frames, T)).round().astype(int))

    def draw(k: int) -> list[Artist]:
        s = int(np.searchsorted(result.chord_times_s, result.times_s[k], side="right") - 1)
        for i in range(len(discs)):
            x, y = result.poses[k, i, :2]
            discs[i].set_center((float(x), float(y)))
            chords[i].set_data(result.chords[s, i, :, 0], result.chords[s, i, :, 1])
            trails[i].set_data(result.poses[: k + 1, i, 0], result.poses[: k + 1, i, 1])
        title.set_text(f"{result.scenario.name} · {result.update} · t = {result.times_s[k]:.1f} s")
        return [*discs, *chords, *trails, title]

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
    plt.close(fig)
