"""Drive robots qpcoord does not simulate: an outside loop, with its own integration, noise and
latency, that asks qpcoord's Coordinator for velocity setpoints every sampling time.

Run: ``python examples/online_loop.py [SCENARIO.yaml]`` (default: a generated 6-robot circle).
"""

import sys

import numpy as np

from qpcoord import Coordinator, Observation, load_scenario
from qpcoord.scenario.generate import scenario as generated
from qpcoord.scenario.schema import Uncertainty

scenario = load_scenario(sys.argv[1]) if len(sys.argv) > 1 else generated("circle", 6, 0)
bounds = Uncertainty(position_m=0.01, velocity_frac=0.1, latency_s=scenario.time.dt)
scenario = scenario.model_copy(
    update={"method": scenario.method.model_copy(update={"uncertainty": bounds})}
)
coordinator = Coordinator(scenario, "qp")
rng = np.random.default_rng(0)
poses = {r.name: np.array(r.start.base, float) for r in scenario.robots}  # the "real" robots
dt, t, measured = scenario.time.dt, 0.0, []
while not coordinator.done and t < scenario.time.limit:
    noise = {n: np.array([*rng.uniform(-0.007, 0.007, 2), 0.0]) for n in poses}
    measured.append({n: (p + noise[n], t) for n, p in poses.items()})
    late = measured[-2] if len(measured) > 1 else measured[-1]  # one sampling time old
    observations = {
        n: Observation(x, y, th, stamp_s=stamp) for n, ((x, y, th), stamp) in late.items()
    }
    for name, sp in coordinator.step(t, observations).items():
        gain = 1.0 + rng.uniform(-0.1, 0.1)  # the robot executes its setpoint within 10 %
        p = poses[name]
        if sp.v_mps is None:  # moves in any direction
            p += gain * dt * np.array([sp.vx_mps, sp.vy_mps, sp.omega_radps])
        else:  # a unicycle: speed along its heading
            v, w = sp.v_mps, sp.omega_radps
            p += gain * dt * np.array([v * np.cos(p[2]), v * np.sin(p[2]), w])
    t += dt
print(f"t = {t:.1f} s, every robot home: {coordinator.done}")
print(coordinator.result().metrics)
