"""Time-indexed plans a tracked base or a manipulator executes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpcoord.geometry import Array
from qpcoord.motion.arm import ArmState


@dataclass(frozen=True)
class Plan:
    """A time-indexed plan: states (N+1, 3) at ``t0 + k h`` and controls (N, 2) between them."""

    t0_s: float
    step_s: float
    states: Array
    inputs: Array

    @property
    def t_end_s(self) -> float:
        return self.t0_s + self.step_s * (self.states.shape[0] - 1)

    def state_at(self, t_s: float) -> Array:
        """The planned state at ``t_s`` (linear between knots, held after the end)."""
        s = np.clip((t_s - self.t0_s) / self.step_s, 0.0, self.states.shape[0] - 1)
        k = min(int(np.floor(s)), self.states.shape[0] - 2)
        f = s - k
        return np.asarray((1 - f) * self.states[k] + f * self.states[k + 1])

    def input_at(self, t_s: float) -> Array:
        """The planned control at ``t_s`` (held per interval; zero after the end)."""
        k = int(np.floor((t_s - self.t0_s) / self.step_s + 1e-9))
        if k >= self.inputs.shape[0]:
            return np.zeros(2)
        return np.asarray(self.inputs[max(k, 0)])

    def positions(self, times_s: Array) -> Array:
        """Planned positions (len, 2) at ``times_s``."""
        return np.array([self.state_at(float(t))[:2] for t in times_s])

    @classmethod
    def standing(cls, t0_s: float, step_s: float, state: Array, knots: int) -> Plan:
        """Stay where you are: the fallback when no plan exists."""
        return cls(
            t0_s, step_s, np.tile(np.asarray(state, float), (knots + 1, 1)), np.zeros((knots, 2))
        )


@dataclass(frozen=True)
class JointPlan:
    """Configurations (N+1, n) and drive rates (N+1,) at ``t0 + k h``: a rolled-out chord."""

    t0_s: float
    step_s: float
    configurations: Array
    rates: Array

    def at(self, t_s: float) -> ArmState:
        s = np.clip((t_s - self.t0_s) / self.step_s, 0.0, self.rates.shape[0] - 1)
        k = min(int(np.floor(s)), self.rates.shape[0] - 2)
        f = s - k
        q = (1 - f) * self.configurations[k] + f * self.configurations[k + 1]
        return ArmState(np.asarray(q), float((1 - f) * self.rates[k] + f * self.rates[k + 1]))
