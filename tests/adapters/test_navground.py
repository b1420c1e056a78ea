"""qpcoord as a navground behaviour: registered by its entry point, run by navground's own
simulator and experiments, judged by navground's own collision and task records."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.conftest import ROOT

sim = pytest.importorskip("navground.sim")
core = pytest.importorskip("navground.core")
EXAMPLES = ROOT / "examples" / "navground"


def run_experiment(text: str) -> Any:
    import qpcoord.adapters.navground  # noqa: F401

    experiment = sim.load_experiment(text)
    experiment.run()
    return next(iter(experiment.runs.values()))


def test_the_entry_point_registers_behaviour_type_qpcoord() -> None:
    """A fresh interpreter that only loads navground's plugins knows the type."""
    code = (
        "from navground import core, sim; sim.load_plugins(); "
        "b = core.Behavior.make_type('qpcoord'); print(type(b).__name__, b.update)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True)  # fmt: skip
    assert out.stdout.split() == ["QpcoordBehavior", "qp"]


def test_the_behaviour_s_properties_in_an_experiment_reach_its_coordinator() -> None:
    """Every property set in an experiment's YAML is what the world's coordinator runs with."""
    from qpcoord.adapters.navground import QpcoordBehavior

    data = yaml.safe_load((EXAMPLES / "antipodal.yaml").read_text())
    group = data["scenario"]["groups"][0]
    group["number"] = 3
    group["behavior"] |= {
        "update": "force", "d_r": 0.7, "way_poses": 12, "safety": False, "priority": "by_id",
        "position_uncertainty": 0.02, "velocity_uncertainty": 0.05, "latency": 0.1,
        "max_acceleration": 1.25, "max_angular_acceleration": 3.5, "large_levels": "sequential",
    }  # fmt: skip
    experiment = sim.load_experiment(yaml.safe_dump(data))
    world = sim.World()
    experiment.scenario.init_world(world)
    world.run(1, 0.1)
    coordinator = QpcoordBehavior.group().coordinator
    for agent in world.agents:  # the world is left: its agents leave the group, as after a run
        agent.behavior.close()
    assert coordinator is not None
    assert not QpcoordBehavior.group().members
    method, robots = coordinator.scenario.method, coordinator.scenario.robots
    close = pytest.approx  # navground keeps float properties in single precision
    assert (method.update, method.way_poses, method.safety) == ("force", 12, False)
    assert method.large_levels == "sequential"
    assert method.d_r == close(0.7)
    bounds = method.uncertainty
    assert (bounds.position_m, bounds.velocity_frac, bounds.latency_s) == close((0.02, 0.05, 0.1))
    assert [r.priority for r in robots] == [1, 2, 3]
    for r in robots:
        assert r.limits is not None
        assert (r.limits.a_max_mps2, r.limits.alpha_max_radps2) == (1.25, 3.5)


@pytest.mark.parametrize("kinematics", ["Omni", "2WDiff"])
def test_agents_swap_places_without_a_collision_event(kinematics: str) -> None:
    data = yaml.safe_load((EXAMPLES / "antipodal.yaml").read_text())
    group = data["scenario"]["groups"][0]
    group["number"] = 6
    if kinematics == "2WDiff":
        group["kinematics"] = {"type": "2WDiff", "max_speed": 0.8, "wheel_axis": 0.4}
    run = run_experiment(yaml.safe_dump(data))
    agents = run.world.agents
    assert len(run.collisions) == 0
    assert all(a.task.done() for a in agents), [a.position for a in agents]
    assert run.recorded_steps < data["steps"]  # ended because every agent was idle


def test_agents_that_cannot_back_up_crowd_the_doorway_without_a_collision_event() -> None:
    """The doorway example as it is: two-wheeled agents that cannot back up (navground's
    default), from both sides of a wall through its 1.6 m gap, over the 45 s in which they
    crowd it. That they all get through in the example's 90 s is not claimed: it turns on
    millimetres of the starts (docs/limitations.md)."""
    data = yaml.safe_load((EXAMPLES / "doorway.yaml").read_text())
    data["steps"] = 450
    run = run_experiment(yaml.safe_dump(data))
    assert len(run.collisions) == 0


def test_navground_s_command_line_runs_an_example(tmp_path: Path) -> None:
    data = yaml.safe_load((EXAMPLES / "cross.yaml").read_text())
    data["steps"] = 30
    path = tmp_path / "cross.yaml"
    path.write_text(yaml.safe_dump(data))
    proc = subprocess.run(["navground_py", "run", str(path)], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Experiment done" in proc.stdout + proc.stderr, proc.stdout + proc.stderr
