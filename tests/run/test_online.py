"""The online coordinator: robots qpcoord does not simulate, driven by its setpoints.

Every test here closes the loop with an *outside* plant written in the test -- Euler
integration in ten sub-steps, its own errors -- not qpcoord's :mod:`qpcoord.run.plants`, and
checks contact on the outside plant's true states, sub-steps included.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

import numpy as np
import pytest

from qpcoord import (
    Coordinator,
    Observation,
    QpcoordError,
    Setpoint,
    load_scenario,
    parse_scenario,
    solve,
)
from qpcoord.robots.catalog import robot_model
from qpcoord.run.estimate import Sent, carried, predicted
from qpcoord.run.plants import SimulatedPlant
from qpcoord.scenario.generate import generate
from qpcoord.scenario.schema import PlantSpec, Robot, Scenario, Uncertainty
from tests.conftest import PAPER, scenario_dict

SUBSTEPS = 10


@dataclass
class OutsidePlant:
    """Robots as another simulator would integrate them: Euler in sub-steps, with a velocity
    error ``gain`` (every executed rate times ``1 + gain``, the worst the bound allows when
    ``gain`` is the declared fraction), observation noise within ``noise_m``, observations
    ``late`` sampling times old, and headings reported ``turns`` full turns off (as an
    odometer that counts them does; ``None``: wrapped to (-pi, pi])."""

    scenario: Scenario
    gain: float = 0.0
    noise_m: float = 0.0
    late: int = 0
    seed: int = 0
    turns: int | None = 0
    poses: dict[str, np.ndarray] = field(default_factory=dict)
    joints: dict[str, np.ndarray] = field(default_factory=dict)
    past: list[tuple[float, dict[str, np.ndarray]]] = field(default_factory=list)
    #: Every robot's position at every sub-step: (K, R, 2).
    track: list[np.ndarray] = field(default_factory=list)

    def __post_init__(self) -> None:
        for r in self.scenario.robots:
            self.poses[r.name] = np.array(r.start.base, float)
            if r.start.arm is not None:
                self.joints[r.name] = np.array(r.start.arm, float)
        self.rng = np.random.default_rng(self.seed)
        self.track.append(self._positions())

    def _positions(self) -> np.ndarray:
        return np.array([p[:2] for p in self.poses.values()])

    def observe(self, t: float) -> dict[str, Observation]:
        self.past.append((t, {n: p.copy() for n, p in self.poses.items()}))
        stamp, poses = self.past[max(0, len(self.past) - 1 - self.late)]
        out = {}
        for name, p in poses.items():
            noise = self.rng.uniform(-1.0, 1.0, 2) * self.noise_m / np.sqrt(2.0)
            joints = self.joints.get(name)
            out[name] = Observation(
                float(p[0] + noise[0]), float(p[1] + noise[1]), self._heading(p[2]),
                joints=None if joints is None else [float(q) for q in joints], stamp_s=stamp,
            )  # fmt: skip
        return out

    def _heading(self, theta: float) -> float:
        if self.turns is None:
            return float(np.angle(np.exp(1j * theta)))
        return float(theta + 2.0 * np.pi * self.turns)

    def execute(self, setpoints: dict[str, Setpoint], dt: float) -> None:
        h, k = dt / SUBSTEPS, 1.0 + self.gain
        for _ in range(SUBSTEPS):
            for name, sp in setpoints.items():
                p = self.poses[name]
                if sp.v_mps is not None:
                    v = sp.v_mps
                    p += h * k * np.array([v * np.cos(p[2]), v * np.sin(p[2]), 0.0])
                else:
                    p[:2] += h * k * np.array([sp.vx_mps, sp.vy_mps])
                p[2] += h * k * sp.omega_radps
                if sp.joint_rates_radps is not None:
                    self.joints[name] += h * k * np.asarray(sp.joint_rates_radps)
            self.track.append(self._positions())

    def min_clearance(self) -> float:
        """Smallest true clearance between footprints and from the walls, at every sub-step."""
        radii = np.array([r.robot_model().radius_m for r in self.scenario.robots])
        track = np.stack(self.track)
        rel = track[:, :, None] - track[:, None]
        gap = np.linalg.norm(rel, axis=-1) - radii[:, None] - radii[None]
        gap[:, np.arange(radii.size), np.arange(radii.size)] = np.inf
        xmin, ymin, xmax, ymax = self.scenario.world.bounds
        walls = (
            np.minimum.reduce(
                [
                    track[..., 0] - xmin,
                    track[..., 1] - ymin,
                    xmax - track[..., 0],
                    ymax - track[..., 1],
                ]
            )
            - radii
        )
        return float(min(gap.min(), walls.min()))


def drive(coordinator: Coordinator, plant: OutsidePlant, limit_s: float) -> Iterator[float]:
    """The outside loop: observe, step, execute, until every robot settled or ``limit_s``
    (from where an earlier loop left off)."""
    dt = coordinator.dt_s
    t = 0.0 if coordinator.time_s is None else round(coordinator.time_s + dt, 9)
    while t < limit_s:
        setpoints = coordinator.step(t, plant.observe(t))
        if coordinator.done:
            return
        plant.execute(setpoints, dt)
        t = round(t + dt, 9)
        yield t


def with_bounds(scenario: Scenario, **bounds: float) -> Scenario:
    method = scenario.method.model_copy(update={"uncertainty": Uncertainty(**bounds)})
    return scenario.model_copy(update={"method": method})


def home(coordinator: Coordinator, plant: OutsidePlant) -> list[str]:
    """The robots whose true pose is within the goal tolerance of their goal."""
    tol = coordinator.scenario.method.goal_tolerance
    goals = {r.name: np.asarray(r.goal.base[:2]) for r in coordinator.scenario.robots}
    return [n for n, g in goals.items() if np.linalg.norm(plant.poses[n][:2] - g) <= tol]


BOUNDS = {"position_m": 0.01, "velocity_frac": 0.1, "latency_s": 0.1}


@pytest.mark.parametrize("model", ["xavier", "scout2"])
def test_robots_of_each_drive_arrive_through_an_outside_plant_with_errors(model: str) -> None:
    scenario = with_bounds(parse_scenario(generate("circle", 4, 0, model=model)), **BOUNDS)
    coordinator = Coordinator(scenario, "qp")
    plant = OutsidePlant(scenario, gain=0.1, noise_m=0.01, late=1)
    for _ in drive(coordinator, plant, 60.0):
        pass
    assert coordinator.done
    assert home(coordinator, plant) == [r.name for r in scenario.robots]
    assert plant.min_clearance() >= 0.0


@pytest.mark.parametrize("turns", [0, -3, 2])
def test_a_heading_any_number_of_turns_off_is_the_same_heading(turns: int) -> None:
    """Unicycles whose plant reports headings unwrapped and whole turns away from (-pi, pi]
    (an odometer's yaw, navground's orientation) move as those reporting them wrapped, to
    rounding: robots of a circle that start facing +-pi and turn through it."""
    scenario = parse_scenario(generate("circle", 4, 0, model="scout2"))
    tracks = []
    for k in (None, turns):
        coordinator = Coordinator(scenario, "qp")
        plant = OutsidePlant(scenario, turns=k)
        for _ in drive(coordinator, plant, 20.0):
            pass
        tracks.append(np.stack(plant.track))
    assert tracks[0].shape == tracks[1].shape
    assert np.abs(tracks[0] - tracks[1]).max() < 1e-6


@pytest.mark.parametrize("figure", ["fig10_task_consistent.yaml", "fig11_parts.yaml"])
def test_manipulators_arrive_through_an_outside_plant(figure: str) -> None:
    scenario = load_scenario(PAPER / figure)
    coordinator = Coordinator(scenario, "qp")
    plant = OutsidePlant(scenario)
    for _ in drive(coordinator, plant, scenario.time.limit):
        pass
    assert coordinator.done
    for r in scenario.robots:
        if r.goal.arm is not None:
            np.testing.assert_allclose(plant.joints[r.name], r.goal.arm, atol=0.1)
    assert plant.min_clearance() >= 0.0


def test_setpoints_carry_each_drive_s_fields() -> None:
    scenario = load_scenario(PAPER / "fig11_parts.yaml")
    coordinator = Coordinator(scenario, "force")
    plant = OutsidePlant(scenario)
    setpoints: dict[str, Setpoint] = {}
    for k in range(6):
        setpoints = coordinator.step(0.1 * k, plant.observe(0.1 * k))
        plant.execute(setpoints, 0.1)
    kinds = {r.name: r.robot_model() for r in scenario.robots}
    for name, sp in setpoints.items():
        if kinds[name].drive.is_nonholonomic:
            assert sp.v_mps is not None
            th = coordinator.poses()[name][2]
            assert sp.vx_mps == pytest.approx(sp.v_mps * np.cos(th), abs=1e-12)
        else:
            assert sp.v_mps is None
        arm = next(r for r in scenario.robots if r.name == name).start.arm
        assert (sp.joint_rates_radps is not None) == (arm is not None)


def test_solve_is_the_coordinator_loop_with_the_exact_plant() -> None:
    scenario = load_scenario(PAPER / "fig6_priority.yaml")
    result = solve(scenario, "qp")
    coordinator = Coordinator(scenario, "qp")
    robots = SimulatedPlant(scenario)
    dt = scenario.time.dt
    coordinator.observe(0.0, robots.observations(0.0))
    step = 0
    while not coordinator.done:
        robots.execute(coordinator.decide(step * dt), dt)
        step += 1
        coordinator.observe(step * dt, robots.observations(step * dt))
    np.testing.assert_array_equal(coordinator.result().poses, result.poses)


def test_an_observation_is_carried_over_its_latency_by_the_setpoints_sent() -> None:
    history = [Sent(0.0, 0.1, Setpoint(0.5, 0.0, 0.0)), Sent(0.1, 0.1, Setpoint(0.0, 0.5, 0.2))]
    moved = carried((0.0, 0.0, 0.0), None, history, 0.05, 0.2)
    np.testing.assert_allclose(moved.pose, (0.025, 0.05, 0.02), atol=1e-15)
    assert moved.length_m == pytest.approx(0.075)
    # A unicycle on one arc: radius v / w.
    arc = [Sent(0.0, 1.0, Setpoint(0.0, 0.0, 0.5, v_mps=1.0))]
    x, y, th = carried((0.0, 0.0, 0.0), None, arc, 0.0, 1.0).pose
    assert (x, y, th) == pytest.approx((2 * np.sin(0.5), 2 * (1 - np.cos(0.5)), 0.5))


def test_the_estimate_grows_with_the_distance_carried_and_an_unknown_age() -> None:
    history = [Sent(0.0, 0.1, Setpoint(0.5, 0.0, 0.0)), Sent(0.1, 0.1, Setpoint(0.5, 0.0, 0.0))]
    bounds = Uncertainty(position_m=0.01, velocity_frac=0.1, latency_s=0.1)
    stamped = Observation(0.0, 0.0, 0.0, stamp_s=0.1)
    now, estimate = predicted(stamped, 0.2, 0.2, history, bounds, unicycle=False)
    assert now.pose[0] == pytest.approx(0.05)
    assert estimate.position_m == pytest.approx(0.01 + 0.1 * 0.05)
    # Without a stamp it is as old as the latency, and its true age is unknown in [0, L].
    _, unstamped = predicted(Observation(0.0, 0.0, 0.0), 0.2, 0.2, history, bounds, False)
    assert unstamped.position_m == pytest.approx(0.01 + 0.1 * 0.05 + 1.1 * 0.05)
    exact, none = predicted(stamped, 0.2, 0.2, history, Uncertainty(), unicycle=False)
    assert none.exact and exact.pose[0] == pytest.approx(0.05)


def test_a_robot_missing_from_a_call_keeps_its_last_observation_aged() -> None:
    scenario = with_bounds(parse_scenario(scenario_dict()), position_m=0.01, velocity_frac=0.1)
    coordinator = Coordinator(scenario, "qp")
    plant = OutsidePlant(scenario)
    for _ in zip(range(10), drive(coordinator, plant, 10.0), strict=False):
        pass
    before = coordinator.poses()["a"]
    first = coordinator.estimates()["a"].position_m
    t = coordinator.time_s
    assert t is not None
    setpoints = coordinator.step(round(t + 0.1, 9), {})
    plant.execute(setpoints, 0.1)
    coordinator.step(round(t + 0.2, 9), {})
    after = coordinator.poses()["a"]
    assert after[0] > before[0]  # carried forward by the setpoints it was sent
    assert coordinator.estimates()["a"].position_m > first


def test_a_robot_inside_a_margin_is_steered_out_never_deeper() -> None:
    data = scenario_dict(
        world={"bounds": [-5.0, -5.0, 5.0, 5.0],
               "obstacles": [{"circle": {"center": [0.0, 0.0], "radius": 0.5}}]},
        robots=[{"name": "a", "model": "xavier", "start": [-2.0, 0.0, 0.0],
                 "goal": [2.0, 0.0, 0.0]}],
    )  # fmt: skip
    scenario = parse_scenario(data)
    coordinator = Coordinator(scenario, "qp")
    radius = robot_model("xavier", None).radius_m
    # Pushed 5 cm into the post, from the side, beyond any declared bound.
    x = -(0.5 + radius - 0.05)
    state = np.array([x, 0.0, 0.0])
    gaps = []
    t = 0.0
    for _ in range(15):
        setpoints = coordinator.step(t, {"a": Observation(*state)})
        sp = setpoints["a"]
        state[:2] += 0.1 * np.array([sp.vx_mps, sp.vy_mps])
        gaps.append(float(np.linalg.norm(state[:2])) - 0.5 - radius)
        t = round(t + 0.1, 9)
    assert gaps[0] > -0.05
    assert all(b >= a - 1e-12 for a, b in pairwise(gaps) if a < 0.0)
    assert max(gaps) >= 0.0
    result = coordinator.result()
    assert result.margin_recoveries is not None and result.margin_recoveries[0] > 0
    assert result.run_row()["margin_recoveries"] > 0


def test_robots_join_leave_and_take_new_goals_online() -> None:
    scenario = parse_scenario(scenario_dict(time={"dt": 0.1, "limit": 60.0}))
    coordinator = Coordinator(scenario, "qp")
    plant = OutsidePlant(scenario)
    t = 0.0
    for t in drive(coordinator, plant, 2.0):  # noqa: B007
        pass
    spec = Robot.model_validate(
        {"name": "b", "model": "xavier", "start": [0.0, 3.0, 0.0], "goal": [0.0, -3.0, 0.0]}
    )
    coordinator.add_robot(spec, Observation(0.0, 3.0, -np.pi / 2))
    plant.poses["b"] = np.array([0.0, 3.0, -np.pi / 2])
    coordinator.set_goal("a", [3.0, 2.0, 0.0])
    plant.scenario = coordinator.scenario
    for t in drive(coordinator, plant, 40.0):  # noqa: B007
        pass
    assert coordinator.done
    assert np.linalg.norm(plant.poses["a"][:2] - [3.0, 2.0]) <= 0.05
    assert np.linalg.norm(plant.poses["b"][:2] - [0.0, -3.0]) <= 0.05
    coordinator.remove_robot("b")
    assert set(coordinator.chords()) == {"a"}
    with pytest.raises(QpcoordError, match="no observation since the fleet last changed"):
        coordinator.result()
    coordinator.step(t, {"a": Observation(*plant.poses["a"])})
    assert coordinator.result().poses.shape[1] == 1
    assert t > 2.0


@pytest.mark.parametrize("figure", ["fig10_task_consistent.yaml", "fig11_parts.yaml"])
def test_a_manipulator_takes_a_new_goal_while_it_moves(figure: str) -> None:
    scenario = load_scenario(PAPER / figure)
    coordinator = Coordinator(scenario, "qp")
    plant = OutsidePlant(scenario)
    for _ in zip(range(20), drive(coordinator, plant, 10.0), strict=False):
        pass
    name = next(r.name for r in scenario.robots if r.start.arm is not None)
    x, y, _ = coordinator.poses()[name]
    speed = np.hypot(*coordinator._agent(name).state.vel_mps)
    coordinator.set_goal(name, [x + 1.0, y, 0.0])
    for _ in zip(range(5), drive(coordinator, plant, 10.0), strict=False):
        pass
    assert speed > 0.0 and np.hypot(*coordinator._agent(name).state.vel_mps) > 0.0
    assert coordinator.scenario.robots[[r.name for r in scenario.robots].index(name)].goal.arm


def test_solve_takes_a_faulty_plant_and_measures_its_true_states() -> None:
    data: dict[str, Any] = generate("crossing", 4, 1)
    data["method"] = {**data.get("method", {}), "uncertainty": dict(BOUNDS)}
    data["plant"] = {"position_noise_m": 0.01, "velocity_error_frac": 0.1, "latency_steps": 1,
                     "seed": 3}  # fmt: skip
    scenario = parse_scenario(data)
    result = solve(scenario, "qp")
    again = solve(scenario, "qp")
    np.testing.assert_array_equal(result.poses, again.poses)  # seeded: deterministic
    assert result.metrics.success and result.metrics.collisions == 0
    exact = solve(scenario, "qp", plant=PlantSpec())
    assert not np.array_equal(exact.poses, result.poses)
