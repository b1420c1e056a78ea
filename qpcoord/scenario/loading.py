"""Reading scenario files: safe YAML, schema validation, and the geometric checks.

Every failure raises :class:`~qpcoord.errors.ScenarioError` with one line
``<file>: <field path>: <reason>`` before any planning starts.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import ValidationError

from qpcoord.errors import ScenarioError
from qpcoord.geometry import polygon_area, polygon_distance
from qpcoord.robots.catalog import get_model
from qpcoord.robots.model import MJCF_SUFFIX
from qpcoord.scenario.schema import MAX_FILE_BYTES, Pose, Robot, Scenario


class _UniqueKeyLoader(yaml.SafeLoader):
    """The safe loader, refusing a mapping that repeats a key (PyYAML keeps the last), and
    reading YAML 1.2's floats in exponent form (see :data:`_EXPONENT_FLOAT`)."""


#: ``1e-3``, ``2E5``, ``1.5e3``: numbers in YAML 1.2 (and in JSON), strings to PyYAML's YAML 1.1
#: resolver, which wants a dot and a signed exponent (``1.0e+3``); a file's ``mu: 1e-3`` would
#: otherwise be refused as "not a valid number". Resolved after PyYAML's own int and float
#: patterns, so it only decides what they leave as a string.
_EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", _EXPONENT_FLOAT, list("-+0123456789.")
)


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False) -> Any:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


#: A key a scenario file can hold; other parts of an error's location name the member of a union
#: that was tried (``constrained-float``, ``dict[...]``) and mean nothing to the file's author.
_KEY = re.compile(r"^[a-z_][a-z0-9_]*$")


def _field_path(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, str) and not _KEY.match(part):
            continue
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _first_error(source: str, err: ValidationError) -> ScenarioError:
    errors = err.errors()
    # A value that fails every member of a union: the member of the value's own type says why
    # (``{qp: -1}``: "greater than 0", not "a valid number").
    first = next((e for e in errors if not e["type"].endswith("_type")), errors[0])
    reason = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        reason = "unknown key"
    elif isinstance(first.get("input"), int | float | str) and first["type"] != "missing":
        reason += f", got {first['input']!r}"
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    return ScenarioError(source, _field_path(tuple(first["loc"])) or "(top level)", reason + more)


def parse_scenario(data: Any, source: str = "<scenario>") -> Scenario:
    """Validate an already-parsed mapping (schema and geometry)."""
    if not isinstance(data, dict):
        raise ScenarioError(source, "(top level)", "a scenario is a mapping of keys to values")
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as err:
        raise _first_error(source, err) from None
    check_scenario(scenario, source)
    return scenario


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate one scenario file."""
    source = str(path)
    try:
        size = Path(path).stat().st_size
        if size > MAX_FILE_BYTES:
            raise ScenarioError(source, "", f"file of {size} bytes, more than {MAX_FILE_BYTES}")
        text = Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise ScenarioError(source, "", f"cannot read: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise ScenarioError(source, "", "not UTF-8 text") from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "YAML"
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ScenarioError(source, where, f"invalid YAML: {problem}") from None
    return parse_scenario(_resolve_model_paths(data, Path(path).parent), source)


def _resolve_model_paths(data: Any, folder: Path) -> Any:
    """Relative MJCF model paths are relative to the scenario file's folder."""
    robots = data.get("robots") if isinstance(data, dict) else None
    if not isinstance(robots, list):
        return data
    for robot in robots:
        model = robot.get("model") if isinstance(robot, dict) else None
        if isinstance(model, str) and model.endswith(MJCF_SUFFIX):
            robot["model"] = str(folder / model)
    return data


def _check_pose(source: str, where: str, robot: Robot, pose: Pose) -> None:
    model = get_model(robot.model)
    if pose.arm is not None and len(pose.arm) != model.arm_dof:
        reason = (
            f"model {robot.model} has no arm"
            if model.arm_dof == 0
            else f"model {robot.model} has {model.arm_dof} arm joints, got {len(pose.arm)}"
        )
        raise ScenarioError(source, f"{where}.arm", reason)
    if pose.arm is not None:
        from qpcoord.robots.manipulator import manipulator_for
        from qpcoord.robots.model import BASE_DOF

        arm = manipulator_for(model)
        names = arm.joint_names[BASE_DOF:]
        lower, upper = arm.lower[BASE_DOF:], arm.upper[BASE_DOF:]
        for k, value in enumerate(pose.arm):
            if not lower[k] <= value <= upper[k]:
                raise ScenarioError(
                    source,
                    f"{where}.arm[{k}]",
                    f"joint {names[k]} at {value} rad is outside its limits "
                    f"[{lower[k]}, {upper[k]}]",
                )


def _control_points(model_name: str) -> set[str]:
    """The control-point names the ``elastic`` map may use for a model."""
    model = get_model(model_name)
    if not model.arm_dof:
        return {"base"}
    from qpcoord.robots.manipulator import CONTROL_POINT_PREFIX, manipulator_for

    arm = manipulator_for(model)
    return {c.name.removeprefix(CONTROL_POINT_PREFIX) for c in arm.control_points}


def _check_polygon(source: str, at: str, vertices: list[list[float]]) -> None:
    """A polygon encloses an area and its boundary does not cross itself: the distances, the
    even-odd inside test and the guidance's buffers all take it as a simple polygon (a bow tie
    would be two triangles to one and something else to another)."""
    if abs(polygon_area(np.asarray(vertices, float))) < 1e-12:
        raise ScenarioError(source, at, "polygon has zero area")
    from shapely.geometry import Polygon
    from shapely.validation import explain_validity

    polygon = Polygon(vertices)
    if not polygon.is_valid:
        # explain_validity names the fault and a point of it, e.g. "Self-intersection[1 0.5]".
        reason, _, where = explain_validity(polygon).partition("[")
        xy = [f"{float(v):.3f}" for v in where.rstrip("]").split()]
        point = f" at ({', '.join(xy)})" if xy else ""
        raise ScenarioError(source, at, f"polygon is not simple: {reason.strip().lower()}{point}")


def check_scenario(scenario: Scenario, source: str) -> None:
    """The checks beyond the schema: catalog models, names, and a feasible start and goal."""
    solver = scenario.method.qp_solver
    if solver.startswith("qpsolvers:"):
        import qpsolvers

        if solver.split(":", 1)[1] not in qpsolvers.available_solvers:
            known = ", ".join(sorted(qpsolvers.available_solvers))
            raise ScenarioError(
                source, "method.qp_solver", f"{solver!r} is not installed (available: {known})"
            )
    xmin, ymin, xmax, ymax = scenario.world.bounds
    for k, obstacle in enumerate(scenario.world.obstacles):
        if obstacle.polygon is not None:
            _check_polygon(source, f"world.obstacles[{k}].polygon", obstacle.polygon)
    names: set[str] = set()
    for i, robot in enumerate(scenario.robots):
        at = f"robots[{i}]"
        if robot.name in names:
            raise ScenarioError(source, f"{at}.name", f"duplicate robot name {robot.name!r}")
        names.add(robot.name)
        try:
            model = get_model(robot.model)
        except KeyError as err:
            raise ScenarioError(source, f"{at}.model", str(err.args[0])) from None
        _check_pose(source, f"{at}.start", robot, robot.start)
        _check_pose(source, f"{at}.goal", robot, robot.goal)
        if (robot.start.arm is None) != (robot.goal.arm is None):
            given, missing = ("start", "goal") if robot.goal.arm is None else ("goal", "start")
            raise ScenarioError(
                source,
                f"{at}.{missing}.arm",
                f"{given} gives arm joints, so {missing} must too (or neither: a base only)",
            )
        allowed = _control_points(robot.model)
        for key in robot.elastic:
            if key not in allowed:
                raise ScenarioError(
                    source,
                    f"{at}.elastic.{key}",
                    f"no control point {key!r} on {robot.model} "
                    f"(known: {', '.join(sorted(allowed))})",
                )
        if robot.task.ee_line and scenario.method.application == "parts":
            raise ScenarioError(
                source,
                f"{at}.task.ee_line",
                "needs method.application 'unified': task-consistent motion is not possible "
                "when base and arm are planned apart (paper Sect. 5)",
            )
        if robot.task.ee_line and not model.arm_dof:
            raise ScenarioError(
                source, f"{at}.task.ee_line", f"model {robot.model} has no end effector"
            )
        r = robot.robot_model().radius_m
        for which, pose in (("start", robot.start), ("goal", robot.goal)):
            x, y = pose.base[0], pose.base[1]
            if not (xmin + r <= x <= xmax - r and ymin + r <= y <= ymax - r):
                raise ScenarioError(
                    source,
                    f"{at}.{which}.base",
                    f"footprint (radius {r} m) at ({x}, {y}) is not inside the world bounds",
                )
            _check_free_of_obstacles(source, f"{at}.{which}.base", scenario, np.array([x, y]), r)
    _check_no_overlap(source, scenario, "start")
    _check_no_overlap(source, scenario, "goal")
    _check_goals_reachable(source, scenario)


def _check_free_of_obstacles(
    source: str, where: str, scenario: Scenario, p: np.ndarray, r: float
) -> None:
    for k, obstacle in enumerate(scenario.world.obstacles):
        if obstacle.circle is not None:
            c = np.asarray(obstacle.circle.center)
            clearance = float(np.linalg.norm(p - c)) - r - obstacle.circle.radius
        else:
            d, _ = polygon_distance(p[None], np.asarray(obstacle.polygon))
            clearance = float(d[0]) - r
        if clearance < 0.0:
            raise ScenarioError(
                source, where, f"footprint overlaps world.obstacles[{k}] by {-clearance:.3f} m"
            )


def _check_goals_reachable(source: str, scenario: Scenario) -> None:
    """Every goal lies in the piece of free space its robot starts in (static obstacles only:
    robots may give way, walls do not)."""
    if not scenario.world.obstacles:
        return  # the box alone is one piece
    from qpcoord.world.free_space import connected, reachable_space
    from qpcoord.world.static import StaticWorld

    world = StaticWorld.from_spec(scenario.world)
    spaces: dict[float, Any] = {}  # one free space per footprint radius
    for i, robot in enumerate(scenario.robots):
        r = robot.robot_model().radius_m
        if r not in spaces:
            spaces[r] = reachable_space(world, r)
        start, goal = np.asarray(robot.start.base[:2]), np.asarray(robot.goal.base[:2])
        if not connected(spaces[r], start, goal):
            raise ScenarioError(
                source,
                f"robots[{i}].goal.base",
                f"no way from {robot.name}'s start to its goal past the static obstacles for "
                f"a footprint of radius {r} m",
            )


def _check_no_overlap(source: str, scenario: Scenario, which: str) -> None:
    robots = scenario.robots
    for i in range(len(robots)):
        for j in range(i + 1, len(robots)):
            a, b = robots[i], robots[j]
            pa = np.asarray(getattr(a, which).base[:2])
            pb = np.asarray(getattr(b, which).base[:2])
            gap = (
                float(np.linalg.norm(pa - pb)) - a.robot_model().radius_m - b.robot_model().radius_m
            )
            if gap < 0.0:
                raise ScenarioError(
                    source,
                    f"robots[{j}].{which}.base",
                    f"{b.name}'s {which} overlaps {a.name}'s {which} by {-gap:.3f} m",
                )
