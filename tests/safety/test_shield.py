"""The shield: stopping trajectories are what the drives do, and with the shield no command
sequence -- not even random commands blind to everyone -- ends in contact (continuous time)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from qpcoord.agents.planar import moved_holonomic, tracked_body
from qpcoord.geometry import Array
from qpcoord.motion.base import BaseState
from qpcoord.motion.command import Command
from qpcoord.motion.tracked import TrackedBase
from qpcoord.robots.catalog import CATALOG
from qpcoord.robots.model import Drive, RobotModel
from qpcoord.safety.bodies import SafetyBody, holonomic_body, unicycle_input_bounds
from qpcoord.safety.shield import shield
from qpcoord.world.clearance import Geometry, obstacle_clearance, pair_clearance
from qpcoord.world.static import StaticWorld

DT = 0.1
LOOKAHEAD_M = 0.15
#: A field of 4 m x 4 m with two posts and a square block near its centre.
WORLD = StaticWorld(
    circle_centres=np.array([[0.5, 0.3], [-0.5, -0.4]]),
    circle_radii_m=np.array([0.2, 0.15]),
    circle_heights_m=np.array([1.0, 1.0]),
    polygons=(np.array([[0.1, -0.7], [0.4, -0.7], [0.4, -0.4], [0.1, -0.4]]),),
    polygon_heights_m=(1.0,),
    bounds=np.array([-2.0, -2.0, 2.0, 2.0]),
)


def holonomic(model: RobotModel, state: BaseState, velocity: Array, priority: int) -> SafetyBody:
    """A holonomic robot whose nominal command is ``velocity``."""
    p = state.position + velocity * DT
    nominal = BaseState(float(p[0]), float(p[1]), 0.0, (float(velocity[0]), float(velocity[1])),
                        float(np.linalg.norm(velocity)))  # fmt: skip
    return holonomic_body(
        model, state, nominal, DT, priority,
        lambda u: Command(moved_holonomic(state, nominal, u, DT)),
    )  # fmt: skip


def unicycle(model: RobotModel, state: BaseState, vw: Array, priority: int) -> SafetyBody:
    """A unicycle executing through its python-control plant, nominal inputs ``vw``."""
    base = TrackedBase(model)
    nominal = Command(base.integrate(state, vw, DT))
    return tracked_body(model, base, state, nominal, DT, LOOKAHEAD_M, priority)


@pytest.mark.parametrize("name", ["xavier", "scout2", "bullwinkle"])
def test_the_stopping_path_is_what_the_drive_does_when_it_brakes(name: str) -> None:
    """Brake step by step through the robot's own command (the plant for a unicycle): the
    positions are the stopping path, and the robot comes to rest."""
    model = CATALOG[name]
    if model.drive is Drive.HOLONOMIC:
        state = BaseState(0.0, 0.0, 0.0, (0.5, -0.2), float(np.hypot(0.5, -0.2)))
        make: Callable[[BaseState], SafetyBody] = lambda s: holonomic(  # noqa: E731
            model, s, np.asarray(s.vel_mps), 1
        )
    else:
        state = BaseState(0.0, 0.0, 0.4, v_mps=0.9 * model.v_max_mps, omega_radps=-0.7)
        make = lambda s: unicycle(model, s, np.array([s.v_mps, s.omega_radps]), 1)  # noqa: E731
    body = make(state)
    expected = body.stopping.path(state, DT)
    assert expected.shape[0] >= 3
    executed, s = [], state
    for _ in range(expected.shape[0] + 3):
        b = make(s)
        u = b.braking(DT)
        if model.drive is not Drive.HOLONOMIC:  # within every bound of the drive
            B, c = unicycle_input_bounds(model, s.v_mps, s.omega_radps, DT)
            G, h = b.bounds
            assert np.all(G @ u <= h + 1e-9)
            assert B.shape[0] == c.shape[0]
        s = b.realise(u).state
        executed.append(s.position)
    executed_arr = np.array(executed)
    K = expected.shape[0]
    assert np.allclose(executed_arr[:K], expected, atol=1e-9, rtol=0)
    assert np.allclose(executed_arr[K:], expected[-1], atol=1e-9, rtol=0)  # at rest


def random_command(model: RobotModel, state: BaseState, rng: np.random.Generator,
                   priority: int) -> SafetyBody:  # fmt: skip
    """A body whose nominal command is random within the drive's bounds, drawn toward the
    centre of the field (so that robots meet) and blind to everyone."""
    if model.drive is Drive.HOLONOMIC:
        v = np.asarray(state.vel_mps)
        pull = -state.position / max(float(np.linalg.norm(state.position)), 1e-9)
        dv = model.a_max_mps2 * DT * (0.7 * pull + 0.6 * rng.normal(size=2))
        u = v + dv * min(1.0, model.a_max_mps2 * DT / max(float(np.linalg.norm(dv)), 1e-12))
        u *= min(1.0, model.v_max_mps / max(float(np.linalg.norm(u)), 1e-12))
        return holonomic(model, state, u, priority)
    # Speed up more often than down (the crowd keeps moving), turn at random.
    speed = state.v_mps + model.a_max_mps2 * DT * rng.uniform(-0.3, 1.0)
    turn = state.omega_radps + model.alpha_max_radps2 * DT * rng.uniform(-1.0, 1.0)
    vw = np.clip([speed, turn], [-0.2, -model.omega_max_radps],
                 [model.v_max_mps, model.omega_max_radps])  # fmt: skip
    return unicycle(model, state, vw, priority)


def blind_crowd(seed: int, *, shielded: bool, robots: int = 7, steps: int = 120) -> Array:
    """Random-command robots of every drive in the field; returns the footprints' smallest
    clearance from each other and from the static world, in continuous time."""
    rng = np.random.default_rng(seed)
    names = ["xavier", "scout2", "peoplebot", "bullwinkle"]
    models = [CATALOG[names[k % 4]] for k in range(robots)]
    angles = 2 * np.pi * np.arange(robots) / robots
    states = [BaseState(1.4 * float(np.cos(a)), 1.4 * float(np.sin(a)), float(a + np.pi))
              for a in angles]  # fmt: skip
    track = [np.array([s.position for s in states])]
    for _ in range(steps):
        bodies = [random_command(m, s, rng, 1 + k % 3)
                  for k, (m, s) in enumerate(zip(models, states, strict=True))]  # fmt: skip
        commands = [b.realise(b.nominal_mps) for b in bodies]
        if shielded:
            commands = shield(bodies, commands, WORLD, DT, 1e-3).commands
        states = [c.state for c in commands]
        track.append(np.array([s.position for s in states]))
    positions = np.stack(track)
    radii = np.array([m.radius_m for m in models])
    pairs = pair_clearance(positions, radii).min()
    static = obstacle_clearance(positions, Geometry.of(WORLD, radii)).min()
    return np.array([pairs, static])


@pytest.mark.parametrize("seed", range(3))
def test_no_contact_whatever_the_commands(seed: int) -> None:
    """The claim of the shield: contact is impossible by construction, with any commands."""
    clearance = blind_crowd(seed, shielded=True)
    assert clearance.min() >= 0.0


def test_without_the_shield_the_same_commands_collide() -> None:
    """The same random commands unshielded hit each other or the posts (the test can fail)."""
    clearance = np.array([blind_crowd(seed, shielded=False) for seed in range(3)])
    assert np.all(clearance.min(axis=1) < -0.05)


def test_the_lower_robot_brakes_first() -> None:
    """Two holonomic robots on a collision course: only the lower priority brakes when that is
    enough, and the higher keeps its command."""
    model = CATALOG["xavier"]
    high = holonomic(model, BaseState(-0.3, 0.0, 0.0, (0.2, 0.0), 0.2), np.array([0.2, 0.0]), 1)
    low = holonomic(model, BaseState(-0.25, -0.75, 0.0, (0.0, 0.6), 0.6), np.array([0.0, 0.6]), 2)
    commands = [b.realise(b.nominal_mps) for b in (high, low)]
    empty = StaticWorld(np.zeros((0, 2)), np.zeros(0), np.zeros(0), (), (), WORLD.bounds)
    out = shield([high, low], commands, empty, DT, 1e-3)
    assert out.braking.tolist() == [False, True]
    assert out.commands[0] is commands[0]
    assert np.linalg.norm(out.commands[1].state.vel_mps) < 0.6 - 0.9 * model.a_max_mps2 * DT
