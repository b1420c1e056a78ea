"""The barrier math against hand-computed cases, and the unicycle's look-ahead map against
finite differences and an exact arc."""

from __future__ import annotations

import numpy as np
import pytest

from qpcoord.motion.base import BaseState
from qpcoord.robots.catalog import CATALOG
from qpcoord.safety.barriers import (
    closing_speed_bound,
    closing_speed_limit,
    polygon_normals,
    reach_gap_m,
    wall_rows,
)
from qpcoord.safety.bodies import (
    holonomic_body,
    inscribed_polygon,
    look_ahead_map,
    unicycle_body,
    unicycle_input_bounds,
)
from qpcoord.scenario.schema import World
from qpcoord.world.static import StaticWorld

DT = 0.1


def test_head_on_pair_closing_limit_by_hand() -> None:
    # Gap 1 m, joint braking 2 m/s^2: c^2 = 2*2*(1 - 0.1 c)  ->  c^2 + 0.4 c - 4 = 0.
    c = closing_speed_limit(1.0, 2.0, DT)
    assert c == pytest.approx((-0.4 + np.sqrt(0.16 + 16.0)) / 2.0, abs=1e-12)
    assert c**2 == pytest.approx(2 * 2.0 * (1.0 - DT * c), abs=1e-12)


def test_a_pair_at_exactly_its_braking_distance_may_keep_its_speed() -> None:
    a, c = 1.5, 0.8
    gap = c**2 / (2 * a) + c * DT  # move one step at c, then brake to rest in what is left
    assert closing_speed_limit(gap, a, DT) == pytest.approx(c, abs=1e-12)
    assert closing_speed_limit(0.0, a, DT) == 0.0
    assert closing_speed_limit(-0.3, a, DT) == 0.0  # inside the margins: no closer


@pytest.mark.parametrize("seed", range(5))
def test_braking_from_the_limit_never_touches(seed: int) -> None:
    """Invariance: at c = c_max(g), braking keeps c <= c_max and the gap >= 0 to rest."""
    rng = np.random.default_rng(seed)
    for gap, a in zip(rng.uniform(0.0, 3.0, 50), rng.uniform(0.3, 4.0, 50), strict=True):
        c = float(closing_speed_limit(gap, a, DT))
        while c > 0.0:
            gap -= c * DT
            assert gap >= -1e-12
            c = max(c - a * DT, 0.0)
            assert c <= float(closing_speed_limit(gap, a, DT)) + 1e-9


@pytest.mark.parametrize("gap", [0.5, 0.02, 0.005, -0.01])
def test_with_drift_the_gap_at_the_next_sample_stays_non_negative(gap: float) -> None:
    """Moving at the bound, then straying the whole drift inward, leaves a gap >= 0 (or, once
    inside, no smaller a gap than before)."""
    delta, a = 0.01, 0.5
    c = float(closing_speed_bound(gap, delta, a, DT))
    after = gap - c * DT - delta
    assert after >= -1e-12 if gap >= 0.0 else after >= gap - 1e-12
    assert c <= float(closing_speed_limit(gap, a, DT))  # never looser than without drift


def test_a_row_never_binds_beyond_its_reach() -> None:
    v, a = 1.6, 2.0
    assert closing_speed_limit(reach_gap_m(v, a, DT), a, DT) == pytest.approx(v)


def test_a_robot_approaching_the_walls() -> None:
    gaps, normals = wall_rows(np.array([[-4.5, 1.0]]), np.array([-5.0, -3.0, 5.0, 3.0]))
    np.testing.assert_allclose(gaps, [[0.5, 4.0, 9.5, 2.0]])
    np.testing.assert_allclose(normals[0], [1.0, 0.0])  # moving +x moves away from xmin


def test_a_polygon_corner_repels_along_the_diagonal() -> None:
    square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    spec = World.model_validate({"bounds": [-5, -5, 5, 5], "obstacles": [{"polygon": square}]})
    d, n = polygon_normals(np.array([[1.3, 1.4], [0.5, 0.4]]), StaticWorld.from_spec(spec))
    np.testing.assert_allclose(d[0, 0], 0.5)
    np.testing.assert_allclose(n[0, 0], [0.6, 0.8])
    assert d[1, 0] == pytest.approx(-0.4) and n[1, 0] == pytest.approx([0.0, -1.0])  # inside


def test_the_inscribed_polygon_stays_inside_its_disc() -> None:
    G, h = inscribed_polygon(np.array([0.3, -0.2]), 0.5)
    angles = np.linspace(0, 2 * np.pi, 721)
    for r in (0.5 * np.cos(np.pi / 16), 0.5):
        points = np.array([0.3, -0.2]) + r * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        inside = np.all(points @ G.T <= h + 1e-12, axis=1)
        assert inside.all() if r < 0.5 else not inside.all()


@pytest.mark.parametrize("theta", [0.0, 0.7, -2.4])
def test_the_look_ahead_map_matches_finite_differences(theta: float) -> None:
    ahead, v, w, h = 0.15, 0.6, 1.3, 1e-7
    M, M_inv = look_ahead_map(theta, ahead)

    def point(t: float) -> np.ndarray:  # the exact unicycle, P = p + l e(theta)
        th = theta + w * t
        p = np.array([v / w * (np.sin(th) - np.sin(theta)), -v / w * (np.cos(th) - np.cos(theta))])
        return p + ahead * np.array([np.cos(th), np.sin(th)])

    fd = (point(h) - point(-h)) / (2 * h)
    np.testing.assert_allclose(M @ [v, w], fd, atol=1e-7)
    np.testing.assert_allclose(M_inv @ M, np.eye(2), atol=1e-12)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_the_drift_allowance_covers_the_footprint_over_a_step(direction: float) -> None:
    """The axle centre, moving on the step's arc, stays within the drift of the segment
    ``c + u t`` the rows reason about (``u`` the look-ahead point's velocity); driving in
    reverse the arc and the turning offset add up, so the bound is tight there."""
    model = CATALOG["scout2"]
    v, w = direction * model.v_max_mps, model.omega_max_radps
    state = BaseState(0.0, 0.0, 0.3, v_mps=v, omega_radps=w)
    body = unicycle_body(model, state, state, DT, 0.15, 1, lambda u: None)  # type: ignore[arg-type,return-value]
    delta = body.drift_m
    u = body.nominal_mps
    worst = 0.0
    for t in np.linspace(0.0, DT, 51):
        th = 0.3 + w * t
        p = np.array([v / w * (np.sin(th) - np.sin(0.3)), -v / w * (np.cos(th) - np.cos(0.3))])
        worst = max(worst, float(np.linalg.norm(p - (body.point_m + u * t))))
    assert worst <= delta  # enough
    if direction < 0:
        assert worst > 0.8 * delta  # and tight


@pytest.mark.parametrize("model", ["scout2", "bullwinkle"])
def test_a_velocity_inside_the_unicycle_bounds_is_a_valid_command(model: str) -> None:
    m = CATALOG[model]
    state = BaseState(0.0, 0.0, 0.4, v_mps=0.2, omega_radps=-0.3)
    body = unicycle_body(m, state, state, DT, 0.15, 1, lambda u: None)  # type: ignore[arg-type,return-value]
    G, h = body.bounds
    _, M_inv = look_ahead_map(0.4, 0.15)
    B, c = unicycle_input_bounds(m, 0.2, -0.3, DT)
    rng = np.random.default_rng(1)
    for u in rng.uniform(-1.5, 1.5, (2000, 2)):
        if np.all(G @ u <= h):
            assert np.all(B @ (M_inv @ u) <= c + 1e-12)


def test_a_holonomic_body_brakes_inside_its_bounds() -> None:
    m = CATALOG["xavier"]
    state = BaseState(0.0, 0.0, 0.0, vel_mps=(0.5, 0.2), v_mps=0.54)
    body = holonomic_body(m, state, state, DT, 1, lambda u: None)  # type: ignore[arg-type,return-value]
    G, h = body.bounds
    acceleration = slice(0, 16)  # the first polygon: |u - v| <= a_max dt
    for angle in np.linspace(0, 2 * np.pi, 36, endpoint=False):
        n = np.array([np.cos(angle), np.sin(angle)])
        u = body.velocity_mps - body.brake_mps2 * DT * n
        assert np.all(G[acceleration] @ u <= h[acceleration] + 1e-12)
    assert np.all(G @ body.braking(DT) <= h + 1e-12)  # braking toward rest: every bound


def test_the_look_ahead_velocity_turns_by_at_most_the_jump() -> None:
    """By the next step the point's velocity is R(w dt) u: within the body's jump of u."""
    model = CATALOG["scout2"]
    state = BaseState(0.0, 0.0, 0.3, v_mps=0.8, omega_radps=1.5)
    body = unicycle_body(model, state, state, DT, 0.15, 1, lambda u: None)  # type: ignore[arg-type,return-value]
    worst = 0.0
    for v in np.linspace(-1.0, 1.0, 21):
        for w in np.linspace(-2.0, 2.0, 21):
            M0, _ = look_ahead_map(0.3, 0.15)
            u = M0 @ [v, w]
            if np.all(body.bounds[0] @ u <= body.bounds[1] + 1e-12):
                M1, _ = look_ahead_map(0.3 + w * DT, 0.15)
                worst = max(worst, float(np.linalg.norm(M1 @ [v, w] - u)))
    assert 0.5 * body.jump_mps < worst <= body.jump_mps + 1e-12
