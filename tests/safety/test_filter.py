"""The safety filter: untouched where safe, no contact where the nominal commands would
collide, the lower priority gives way, an infeasible QP brakes and is counted."""

from __future__ import annotations

import numpy as np

from qpcoord.agents.planar import moved_holonomic
from qpcoord.motion.base import BaseState
from qpcoord.motion.command import Command
from qpcoord.results.metrics import pair_clearance
from qpcoord.robots.catalog import CATALOG
from qpcoord.safety.bodies import SafetyBody, holonomic_body
from qpcoord.safety.filter import SafetyFilter, SafetySettings
from qpcoord.scenario import parse_scenario
from qpcoord.world.static import StaticWorld
from tests.conftest import scenario_dict

DT = 0.1
XAVIER = CATALOG["xavier"]
WORLD = StaticWorld.from_spec(parse_scenario(scenario_dict()).world)


def body(state: BaseState, velocity: np.ndarray, priority: int = 1) -> SafetyBody:
    """A holonomic robot whose nominal command is ``velocity``."""
    p = state.position + velocity * DT
    nominal = BaseState(float(p[0]), float(p[1]), 0.0, (float(velocity[0]), float(velocity[1])))
    return holonomic_body(
        XAVIER, state, nominal, DT, priority,
        lambda u: Command(moved_holonomic(state, nominal, u, DT)),
    )  # fmt: skip


def run_pair(
    priorities: tuple[int, int], steps: int = 60
) -> tuple[np.ndarray, SafetyFilter, np.ndarray]:
    """Two robots driving head on at full speed, nominal commands blind to each other; returns
    the positions, the filter and each robot's summed change of velocity."""
    changed = np.zeros(2)
    f = SafetyFilter(WORLD, 2)
    states = [BaseState(-2.0, 0.0, 0.0), BaseState(2.0, 0.02, 0.0)]
    want = [np.array([XAVIER.v_max_mps, 0.0]), np.array([-XAVIER.v_max_mps, 0.0])]
    track = [np.array([s.position for s in states])]
    for _ in range(steps):
        bodies = []
        for s, v, p in zip(states, want, priorities, strict=True):
            # the nominal command ramps toward the wanted velocity within the acceleration bound
            now = np.asarray(s.vel_mps)
            dv = np.clip(v - now, -XAVIER.a_max_mps2 * DT, XAVIER.a_max_mps2 * DT)
            bodies.append(body(s, now + dv, p))
        nominal = [b.realise(b.nominal_mps) for b in bodies]
        states = [c.state for c in f.filter(bodies, nominal, DT)]
        changed += [np.linalg.norm(np.asarray(s.vel_mps) - b.nominal_mps) for s, b in
                    zip(states, bodies, strict=True)]  # fmt: skip
        track.append(np.array([s.position for s in states]))
    return np.stack(track), f, changed


def test_safe_commands_are_returned_untouched() -> None:
    f = SafetyFilter(WORLD, 2)
    bodies = [body(BaseState(-3.0, 0.0, 0.0), np.array([0.3, 0.0])),
              body(BaseState(3.0, 0.0, 0.0), np.array([-0.3, 0.0]))]  # fmt: skip
    commands = [Command(BaseState(0, 0, 0)), Command(BaseState(1, 1, 0))]
    out = f.filter(bodies, commands, DT)
    assert out[0] is commands[0] and out[1] is commands[1]
    assert f.stats.active.sum() == 0 and not f.stats.qp_ms


def test_a_head_on_pair_never_touches_in_continuous_time() -> None:
    track, f, changed = run_pair((1, 1))
    gap = pair_clearance(track, np.full(2, XAVIER.radius_m))
    assert gap.min() >= SafetySettings().margin_m - 1e-6
    assert f.stats.active.sum() > 0 and f.stats.infeasible.sum() == 0
    assert abs(changed[0] - changed[1]) < 0.1 * changed.sum()  # peers share the burden
    without = pair_clearance(np.stack([track[0] + k * DT * np.array([[0.6, 0], [-0.6, 0]])
                                       for k in range(len(track))]), np.full(2, 0.305))  # fmt: skip
    assert without.min() < 0.0  # the nominal motion alone would have collided


def test_the_lower_priority_gives_way() -> None:
    track, _, changed = run_pair((1, 2))
    # The lower robot carries the barrier, up to its own acceleration bound (peers: 1:1).
    assert changed[1] > 3.0 * changed[0]
    assert pair_clearance(track, np.full(2, XAVIER.radius_m)).min() > 0.0


def test_an_infeasible_conflict_brakes_and_is_counted() -> None:
    f = SafetyFilter(WORLD, 2)
    # Already inside each other's margins and closing fast: no velocity keeps the rows.
    a = BaseState(-0.31, 0.0, 0.0, vel_mps=(0.6, 0.0), v_mps=0.6)
    b = BaseState(0.31, 0.0, 0.0, vel_mps=(-0.6, 0.0), v_mps=0.6)
    bodies = [body(a, np.array([0.6, 0.0])), body(b, np.array([-0.6, 0.0]))]
    out = f.filter(bodies, [x.realise(x.nominal_mps) for x in bodies], DT)
    assert f.stats.infeasible.tolist() == [1, 1]
    speeds = [abs(c.state.vel_mps[0]) for c in out]
    assert max(speeds) < 0.6  # both slow down
    closing = out[0].state.vel_mps[0] - out[1].state.vel_mps[0]
    assert closing < 1.2 - 2 * XAVIER.a_max_mps2 * DT * 0.9  # at least braking hard
