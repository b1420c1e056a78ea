"""qpcoord: prioritized elastic-chord motion coordination of heterogeneous robots.

>>> from qpcoord import load_scenario, solve
>>> result = solve(load_scenario("problems/paper/fig6_priority.yaml"), update="force")
>>> result.metrics.success
True
"""

from qpcoord.errors import QpcoordError, ScenarioError, UnsupportedError
from qpcoord.results.run import RunResult
from qpcoord.run.coordinator import Coordinator
from qpcoord.run.estimate import Observation, Setpoint
from qpcoord.run.simulate import solve
from qpcoord.scenario import Scenario, load_scenario, parse_scenario
from qpcoord.version import __version__

__all__ = [
    "Coordinator",
    "Observation",
    "QpcoordError",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "Setpoint",
    "UnsupportedError",
    "__version__",
    "load_scenario",
    "parse_scenario",
    "solve",
]
