"""Scenario files: schema (pydantic models) and loading (YAML, geometric checks)."""

from qpcoord.scenario.loading import load_scenario, parse_scenario
from qpcoord.scenario.schema import Method, Robot, Scenario

__all__ = ["Method", "Robot", "Scenario", "load_scenario", "parse_scenario"]
