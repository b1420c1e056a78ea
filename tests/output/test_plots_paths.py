"""The paths figure scales: many robots are each told apart and named where they start, the
legend covers nothing, and the figure takes the world's shape."""

from __future__ import annotations

import numpy as np

from qpcoord import solve
from qpcoord.output.plots_paths import _colours, _style, plot_paths
from qpcoord.scenario.generate import scenario as generated


def test_eighteen_robots_are_each_drawn_apart_and_named_at_their_starts() -> None:
    s = generated("crossing", 18, 0)
    s = s.model_copy(update={"time": s.time.model_copy(update={"limit": 1.0})})
    result = solve(s, "qp")
    fig = plot_paths(result)
    ax = fig.axes[0]
    assert ax.get_legend() is None  # nothing covers the world
    names = {t.get_text(): t.xy for t in ax.texts  # type: ignore[attr-defined]
             if t.get_text() in result.robot_names}  # fmt: skip
    assert set(names) == set(result.robot_names)
    for robot in s.robots:
        np.testing.assert_allclose(names[robot.name], robot.start.base[:2])
    pairs = {(tuple(_colours(18)[i]), _style(i, 18)) for i in range(18)}
    assert len(pairs) == 18
    width, height = fig.get_size_inches()
    xmin, ymin, xmax, ymax = s.world.bounds
    assert abs(height - 1.0 - width * (ymax - ymin) / (xmax - xmin)) < 1e-9 or height in (3.5, 9.0)


def test_the_paper_figures_keep_their_legend() -> None:
    s = generated("circle", 3, 0)
    s = s.model_copy(update={"time": s.time.model_copy(update={"limit": 0.5})})
    ax = plot_paths(solve(s, "force")).axes[0]
    legend = ax.get_legend()
    assert legend is not None and len(legend.get_texts()) == 3
