r"""qpcoord's own simulated robots: setpoints in, true states out, observations of them.

Every robot integrates its setpoint over the sampling time ``dt`` as its drive does:

* a base that moves in any direction (holonomic): ``p' = p + (v_x, v_y) dt``,
  ``theta' = wrap(theta + omega dt)``;
* a unicycle (differential drive, skid steer): its python-control plant
  (:func:`qpcoord.motion.tracking.plant`) with ``(v, omega)`` held over the step -- the very
  integration the coordinator's tracker predicts with;
* an arm: ``q' = q + qdot dt``.

With ``plant: none`` (exact) that is all: the executed states are the coordinator's own
predictions, bit for bit for the bases (the arms to rounding of ``q + ((q' - q)/dt) dt``).

A **faulty plant** (:class:`~qpcoord.scenario.schema.PlantSpec`) adds bounded, seeded errors:
every executed velocity is off its setpoint by a draw within ``velocity_error_frac`` of its size
(uniform in that disc for a holonomic base's velocity; a factor ``1 + e``, ``|e| <= frac``, on a
unicycle's speed, every turn rate and every joint rate), held over the step; a robot misses
its setpoint with probability ``drop_rate`` and executes its previous one instead; observations
are the true states ``latency_steps`` sampling times old (stamped with when they were taken),
their positions off by a draw in a disc of ``position_noise_m``, their headings by one within
``+- heading_noise_rad``. One generator, seeded, drawn in robot order: deterministic.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from qpcoord.agents.protocol import Sample
from qpcoord.geometry import Array, wrap_angle
from qpcoord.robots.model import RobotModel
from qpcoord.run.estimate import Observation, Setpoint
from qpcoord.scenario.schema import PlantSpec, Scenario


@dataclass
class TrueState:
    """One simulated robot's true state."""

    x_m: float
    y_m: float
    theta_rad: float
    joints: Array | None = None


def _disc(rng: np.random.Generator, radius: float) -> Array:
    """A uniform draw in the disc of ``radius`` (two numbers drawn whatever the radius)."""
    r, phi = radius * np.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * np.pi)
    return np.array([r * np.cos(phi), r * np.sin(phi)])


class SimulatedPlant:
    """Every robot of a scenario as qpcoord simulates it, exact or faulty."""

    def __init__(self, scenario: Scenario, spec: PlantSpec | None = None) -> None:
        self.names = [r.name for r in scenario.robots]
        self.models: list[RobotModel] = [r.robot_model() for r in scenario.robots]
        self.states = [
            TrueState(float(r.start.base[0]), float(r.start.base[1]),
                      float(wrap_angle(r.start.base[2])),
                      None if r.start.arm is None else np.asarray(r.start.arm, float))
            for r in scenario.robots
        ]  # fmt: skip
        self.spec = spec
        self._rng = np.random.default_rng(spec.seed if spec else 0)
        self._last: dict[str, Setpoint] = {}
        depth = (spec.latency_steps if spec else 0) + 1
        self._past: deque[tuple[float, list[TrueState]]] = deque(maxlen=depth)
        self._plants: dict[int, Any] = {}

    @property
    def exact(self) -> bool:
        s = self.spec
        return s is None or not (
            s.position_noise_m or s.heading_noise_rad or s.velocity_error_frac
            or s.latency_steps or s.drop_rate
        )  # fmt: skip

    def samples(self) -> list[Sample]:
        """The true state of every robot, as the recorder keeps it."""
        return [
            Sample(np.array([s.x_m, s.y_m, s.theta_rad]),
                   None if s.joints is None else s.joints.copy())
            for s in self.states
        ]  # fmt: skip

    def observations(self, t_s: float) -> dict[str, Observation]:
        """What the robots report at ``t_s``: their states ``latency_steps`` old, noisy."""
        self._past.append((t_s, [TrueState(s.x_m, s.y_m, s.theta_rad, s.joints)
                                 for s in self.states]))  # fmt: skip
        stamp, states = self._past[0]
        out = {}
        for name, s in zip(self.names, states, strict=True):
            x, y, th = s.x_m, s.y_m, s.theta_rad
            if self.spec is not None and (
                self.spec.position_noise_m or self.spec.heading_noise_rad
            ):
                dx, dy = _disc(self._rng, self.spec.position_noise_m)
                x, y = x + float(dx), y + float(dy)
                noise = self.spec.heading_noise_rad
                th = float(wrap_angle(th + self._rng.uniform(-noise, noise)))
            joints = None if s.joints is None else tuple(float(q) for q in s.joints)
            out[name] = Observation(x, y, th, joints=joints, stamp_s=stamp)
        return out

    def execute(self, setpoints: Mapping[str, Setpoint], dt_s: float) -> None:
        """Every robot executes its setpoint (or, dropped, its previous one) for ``dt_s``."""
        for k, name in enumerate(self.names):
            setpoint = setpoints[name]
            spec = self.spec
            if spec is not None and spec.drop_rate and name in self._last:
                if self._rng.uniform() < spec.drop_rate:
                    setpoint = self._last[name]
            self._last[name] = setpoint
            self.states[k] = self._moved(k, self._executed(setpoint), dt_s)

    def _executed(self, sp: Setpoint) -> Setpoint:
        """The setpoint as the robot really executes it: off by the velocity error."""
        spec = self.spec
        if spec is None or not spec.velocity_error_frac:
            return sp
        f, rng = spec.velocity_error_frac, self._rng
        w = sp.omega_radps * (1.0 + rng.uniform(-f, f))
        rates = sp.joint_rates_radps
        if rates is not None:
            rates = tuple(r * (1.0 + rng.uniform(-f, f)) for r in rates)
        if sp.v_mps is not None:
            v = sp.v_mps * (1.0 + rng.uniform(-f, f))
            return Setpoint(sp.vx_mps, sp.vy_mps, w, v, rates)
        vel = np.array([sp.vx_mps, sp.vy_mps])
        vel = vel + _disc(rng, f * float(np.linalg.norm(vel)))
        return Setpoint(float(vel[0]), float(vel[1]), w, None, rates)

    def _moved(self, k: int, sp: Setpoint, dt_s: float) -> TrueState:
        s = self.states[k]
        joints = s.joints
        if joints is not None and sp.joint_rates_radps is not None:
            joints = joints + np.asarray(sp.joint_rates_radps) * dt_s
        if sp.v_mps is not None:
            from qpcoord.motion.tracking import plant, step_plant

            system = self._plants.get(k)
            if system is None:
                system = self._plants[k] = plant(self.models[k], "base")
            x = np.array([s.x_m, s.y_m, s.theta_rad])
            u = np.array([sp.v_mps, sp.omega_radps])
            x_new = step_plant(system, x, u, dt_s)
            return TrueState(float(x_new[0]), float(x_new[1]), float(wrap_angle(x_new[2])), joints)
        p = np.array([s.x_m, s.y_m]) + np.array([sp.vx_mps, sp.vy_mps]) * dt_s
        theta = float(wrap_angle(s.theta_rad + sp.omega_radps * dt_s))
        return TrueState(float(p[0]), float(p[1]), theta, joints)
