"""The shield under declared errors: the tube bounds every execution within the bounds, and a
blind crowd whose observations and executions err within them never touches (and does with
the error-free shield)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from qpcoord.geometry import Array, wrap_angle
from qpcoord.motion.base import BaseState, arc_step
from qpcoord.robots.catalog import CATALOG
from qpcoord.robots.model import Drive
from qpcoord.safety.shield import Certificates, shield
from qpcoord.safety.uncertainty import Estimate, tube_radius_m
from qpcoord.world.clearance import Geometry, obstacle_clearance, pair_clearance
from tests.safety.test_shield import DT, WORLD, random_command

BOUNDS = Estimate(position_m=0.01, heading_rad=0.03, velocity_frac=0.15)


@pytest.mark.parametrize("unicycle", [False, True])
def test_the_tube_holds_every_execution_within_the_bounds(unicycle: bool) -> None:
    rng = np.random.default_rng(4)
    b = BOUNDS
    for _ in range(200):
        steps = int(rng.integers(1, 30))
        v = rng.uniform(-1.0, 1.0, (steps, 2))
        w = rng.uniform(-1.5, 1.5, steps)
        nominal = np.zeros(3)
        true = np.array([*(rng.uniform(-1, 1, 2) * b.position_m / np.sqrt(2)),
                         rng.uniform(-1, 1) * b.heading_rad])  # fmt: skip
        length = turn = 0.0
        for k in range(steps):
            f = rng.uniform(-b.velocity_frac, b.velocity_frac, 3)
            if unicycle:
                x, y, th = nominal
                nominal = np.array(arc_step(x, y, th, v[k, 0], w[k], DT))
                x, y, th = true
                true = np.array(arc_step(x, y, th, v[k, 0] * (1 + f[0]), w[k] * (1 + f[1]), DT))
                length += abs(v[k, 0]) * DT
            else:
                err = rng.normal(size=2)
                err *= rng.uniform() * b.velocity_frac * np.linalg.norm(v[k]) / np.linalg.norm(err)
                nominal[:2] += v[k] * DT
                true[:2] += (v[k] + err) * DT
                length += float(np.linalg.norm(v[k])) * DT
            turn += abs(w[k]) * DT
            bound = tube_radius_m(b, length, turn, unicycle)
            assert np.linalg.norm(true[:2] - nominal[:2]) <= bound + 1e-12


def erring_crowd(seed: int, *, declared: bool, robots: int = 7, steps: int = 120) -> float:
    """Blind random commands (as in ``test_shield``) executed with errors at the bounds --
    observations off by up to ``position_m`` and ``heading_rad``, every rate off by up to
    ``velocity_frac``, drawn at random -- through the shield; the true footprints' smallest
    clearance from each other and the static world, in continuous time."""
    rng = np.random.default_rng(seed)
    errors = np.random.default_rng(1000 + seed)
    names = ["xavier", "scout2", "peoplebot", "bullwinkle"]
    models = [CATALOG[names[k % 4]] for k in range(robots)]
    angles = 2 * np.pi * np.arange(robots) / robots
    truth = [BaseState(1.4 * float(np.cos(a)), 1.4 * float(np.sin(a)), float(a + np.pi))
             for a in angles]  # fmt: skip
    b = BOUNDS
    certified: Certificates | None = None
    track = [np.array([s.position for s in truth])]
    last = list(truth)  # the velocity state: the last setpoint
    for _ in range(steps):
        seen = []
        for s, v in zip(truth, last, strict=True):
            noise = errors.uniform(-1, 1, 2) * b.position_m / np.sqrt(2)
            th = float(wrap_angle(s.theta_rad + errors.uniform(-1, 1) * b.heading_rad))
            seen.append(replace(v, x_m=s.x_m + float(noise[0]), y_m=s.y_m + float(noise[1]),
                                theta_rad=th))  # fmt: skip
        bodies = [random_command(m, s, rng, 1 + k % 3)
                  for k, (m, s) in enumerate(zip(models, seen, strict=True))]  # fmt: skip
        if declared:
            bodies = [replace(body, estimate=b) for body in bodies]
        commands = [body.realise(body.nominal_mps) for body in bodies]
        out = shield(bodies, commands, WORLD, DT, 1e-3, certified)
        certified = out.certificates
        moved = []
        for m, s, seen_s, c in zip(models, truth, seen, out.commands, strict=True):
            f = errors.uniform(-b.velocity_frac, b.velocity_frac, 2)
            if m.drive is Drive.HOLONOMIC:
                u = np.asarray(c.state.vel_mps)
                err = errors.normal(size=2)
                err *= b.velocity_frac * np.linalg.norm(u) / max(np.linalg.norm(err), 1e-12)
                p = s.position + (u + err) * DT
                th = float(wrap_angle(s.theta_rad + c.state.omega_radps * DT * (1 + f[1])))
                moved.append(BaseState(float(p[0]), float(p[1]), th))
            else:
                x, y, th = arc_step(s.x_m, s.y_m, s.theta_rad, c.state.v_mps * (1 + f[0]),
                                    c.state.omega_radps * (1 + f[1]), DT)  # fmt: skip
                moved.append(BaseState(x, y, float(wrap_angle(th))))
            del seen_s
        truth = moved
        last = [c.state for c in out.commands]
        track.append(np.array([s.position for s in truth]))
    positions = np.stack(track)
    radii = np.array([m.radius_m for m in models])
    pairs = pair_clearance(positions, radii).min()
    static = obstacle_clearance(positions, Geometry.of(WORLD, radii)).min()
    return float(min(pairs, static))


@pytest.mark.parametrize("seed", range(3))
def test_a_blind_crowd_erring_within_the_bounds_never_touches(seed: int) -> None:
    assert erring_crowd(seed, declared=True) >= 0.0


def test_the_error_free_shield_touches_under_the_same_errors() -> None:
    clearances: Array = np.array([erring_crowd(seed, declared=False) for seed in range(3)])
    assert clearances.min() < 0.0, clearances
