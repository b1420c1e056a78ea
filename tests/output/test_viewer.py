"""The run viewer: one self-contained page that shows what the run folder holds, and draws in a
real browser -- headless Chromium, driven by Playwright -- where moving the slider moves the
robots and hovering one names it."""

from __future__ import annotations

import io
import json
import re
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from qpcoord import load_scenario, solve
from qpcoord.cli import main
from qpcoord.output.files import save_run
from qpcoord.output.viewer import read_run, view_data, view_html
from qpcoord.results.run import RunResult
from qpcoord.run.recorder import SAFETY_BRAKED, SAFETY_CHANGED, SAFETY_RECOVERED, Recorder
from qpcoord.safety.filter import SafetyStats
from tests.conftest import ROOT

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
#: How the page is opened: headless, and with Chromium's own network traffic off (the page
#: must need none; a closed network refuses what Chromium would fetch for itself).
CHROMIUM_ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip


def shortened(path: Path, limit_s: float) -> Any:
    s = load_scenario(path)
    return s.model_copy(update={"time": s.time.model_copy(update={"limit": limit_s})})


@pytest.fixture(scope="module")
def planar(tmp_path_factory: pytest.TempPathFactory) -> tuple[RunResult, Path]:
    """Fig. 8 (the Scout passes PeopleBot closely: the safety layer acts at 7 s), its first 9 s."""
    result = solve(shortened(ROOT / "problems/paper/fig8_first.yaml", 9.0), "force")
    folder = save_run(result, tmp_path_factory.mktemp("planar"), plot=False, html=True)
    return result, folder


@pytest.fixture(scope="module")
def arm(tmp_path_factory: pytest.TempPathFactory) -> tuple[RunResult, Path]:
    """Fig. 10 (Bullwinkle's arm held on a line while its base detours), its first 4 s."""
    result = solve(shortened(ROOT / "problems/paper/fig10_task_consistent.yaml", 4.0), "force")
    folder = save_run(result, tmp_path_factory.mktemp("arm"), plot=False, html=True)
    return result, folder


def test_the_page_holds_the_run_and_needs_no_network(planar: tuple[RunResult, Path]) -> None:
    result, folder = planar
    page = (folder / "view.html").read_text()
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", page)  # everything inline
    assert "http://" not in page and "https://" not in page
    data = json.loads(re.search(r'id="run-data">(.*?)</script>', page, re.S)[1])  # type: ignore[index]
    assert [r["name"] for r in data["robots"]] == result.robot_names
    np.testing.assert_allclose(np.array(data["x"]).T, result.poses[:, :, 0], atol=1e-4)
    np.testing.assert_allclose(np.array(data["theta"]).T, result.poses[:, :, 2], atol=1e-4)
    np.testing.assert_allclose(np.array(data["chords"]), result.chords, atol=1e-4)
    assert result.safety_events is not None
    assert np.array_equal(np.array(data["events"]).T, result.safety_events)


def test_the_safety_events_are_what_the_layer_counted(planar: tuple[RunResult, Path]) -> None:
    """Every step the layer changed a command or braked a robot is marked for that robot, and
    nothing else is; the first sample has nothing before it."""
    result, _ = planar
    events = result.safety_events
    assert events is not None and result.safety_active is not None
    assert result.safety_brakes is not None and result.margin_recoveries is not None
    assert events.shape == result.poses.shape[:2] and not events[0].any()
    marked = np.count_nonzero(events, axis=0)
    assert marked.sum() > 0  # fig. 8 is where the layer acts
    assert np.all(marked >= np.maximum(result.safety_active, result.safety_brakes))
    assert np.all(marked <= result.safety_active + result.safety_brakes
                  + result.margin_recoveries)  # fmt: skip


def test_an_event_is_the_counter_that_grew_with_the_highest_precedence() -> None:
    recorder = Recorder([])

    def stats(active: list[int], braking: list[int], recoveries: list[int]) -> SafetyStats:
        return SafetyStats(np.array(active), np.zeros(3), np.array(braking), np.array(recoveries))

    assert not recorder._safety_events(stats([5, 0, 1], [0, 0, 0], [0, 0, 0])).any()  # baseline
    codes = recorder._safety_events(stats([6, 0, 2], [0, 1, 1], [0, 0, 0]))
    assert codes.tolist() == [SAFETY_CHANGED, SAFETY_BRAKED, SAFETY_BRAKED]
    codes = recorder._safety_events(stats([6, 0, 2], [0, 1, 1], [1, 0, 0]))
    assert codes.tolist() == [SAFETY_RECOVERED, 0, 0]


def test_a_manipulator_brings_its_arm(arm: tuple[RunResult, Path]) -> None:
    result, folder = arm
    data = view_data(*read_run(folder))
    points = np.array(data["arms"]["1"])  # Bullwinkle is the second robot
    assert points.shape[:2] == (result.poses.shape[0], len(data["arms"]["1"][0]))
    # The base's control point stands on the base, the end effector out on the line.
    np.testing.assert_allclose(points[:, 0, :2], result.poses[:, 1, :2], atol=0.05)
    assert points[:, -1, 2].min() > 0.3


def test_view_writes_the_page_and_refuses_a_folder_that_is_not_a_run(
    planar: tuple[RunResult, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, folder = planar
    out = tmp_path / "page.html"
    assert main(["view", str(folder), "--out", str(out)]) == 0
    assert out.read_text() == view_html(*read_run(folder))
    assert main(["view", str(tmp_path), "--out", str(tmp_path / "no.html")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "summary.json" in err and "not a run folder" in err
    assert not (tmp_path / "no.html").exists()


# -- in a real browser ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    if CHROMIUM is None:
        pytest.skip("Debian's chromium is not installed (.ci/run installs it)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        yield b
        b.close()


def pixels(element: Any) -> np.ndarray:
    """An element's screenshot as (H, W, 3) floats in [0, 1]."""
    import matplotlib.image

    return np.asarray(matplotlib.image.imread(io.BytesIO(element.screenshot()), format="png"))[
        ..., :3
    ]


def drawn(image: np.ndarray) -> float:
    """Share of pixels that are not the background's white."""
    return float(np.mean(np.any(image < 0.97, axis=2)))


def filled(image: np.ndarray, box: dict[str, float], at: list[float], radius_px: float) -> float:
    """Share of the pixels within ``radius_px`` of the window point ``at`` that are drawn."""
    rows, cols = np.indices(image.shape[:2])
    inside = np.hypot(rows - (at[1] - box["y"]), cols - (at[0] - box["x"])) <= radius_px
    return float(np.mean(np.any(image[inside] < 0.97, axis=1)))


def open_page(browser: Any, folder: Path) -> tuple[Any, list[str], list[str]]:
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    errors: list[str] = []
    requests: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("request", lambda r: requests.append(r.url))
    page.goto((folder / "view.html").as_uri())
    page.wait_for_function("window.qpcoordView !== undefined")
    return page, errors, requests


def test_the_page_draws_and_the_slider_moves_the_robots(
    browser: Any, planar: tuple[RunResult, Path]
) -> None:
    result, folder = planar
    page, errors, requests = open_page(browser, folder)
    canvas = page.locator("#world")
    first = pixels(canvas)
    assert drawn(first) > 0.01  # the world, the robots, their chords: not a blank page
    assert len(np.unique((first * 8).round().reshape(-1, 3), axis=0)) > 3  # robots' colours
    start = page.evaluate("[0, 1].map(i => window.qpcoordView.screen(i))")
    last = result.poses.shape[0] - 1
    page.locator("#time").fill(str(last))  # what a user does: the slider's input event
    assert page.evaluate("window.qpcoordView.index()") == last
    end = page.evaluate("[0, 1].map(i => window.qpcoordView.screen(i))")
    moved_m = np.linalg.norm(result.poses[last, :, :2] - result.poses[0, :, :2], axis=1)
    moved_px = np.linalg.norm(np.array(end) - np.array(start), axis=1)
    assert np.all(moved_px > 5) and np.all(moved_m > 0.1)
    # Each footprint is a filled disc where the page says the robot is now, and no longer
    # where it started (a trail or a chord crosses a disc, it does not fill it).
    after = pixels(canvas)
    box = canvas.bounding_box()
    scale = page.evaluate("window.qpcoordView.pixelsPerMetre")
    for i, robot in enumerate(result.scenario.robots):
        radius_px = robot.robot_model().radius_m * scale
        assert filled(after, box, end[i], 0.6 * radius_px) > 0.9
        assert filled(first, box, start[i], 0.6 * radius_px) > 0.9
        assert filled(after, box, start[i], 0.6 * radius_px) < 0.5
    page.mouse.move(*end[1])  # hover the second robot
    tip = page.locator("#tip")
    assert tip.is_visible()
    name = result.robot_names[1]
    assert name in tip.inner_text() and "priority" in tip.inner_text()
    assert not errors
    assert all(url.startswith("file://") for url in requests), requests


def test_the_arm_is_drawn_from_the_side_and_moves(browser: Any, arm: tuple[RunResult, Path]
                                                  ) -> None:  # fmt: skip
    result, folder = arm
    page, errors, _ = open_page(browser, folder)
    side = page.locator("#sides canvas")
    assert side.count() == 1
    first = pixels(side)
    assert drawn(first) > 0.005
    page.locator("#time").fill(str(result.poses.shape[0] - 1))
    assert np.mean(np.any(np.abs(pixels(side) - first) > 0.1, axis=2)) > 0.001
    assert not errors
