"""Every invalid scenario is rejected before any work with one line naming file, field, reason."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
import tracemalloc
from pathlib import Path
from typing import Any

import pytest
import yaml

from qpcoord.cli import main
from qpcoord.errors import ScenarioError
from qpcoord.robots.catalog import CATALOG
from qpcoord.scenario import load_scenario
from tests.conftest import scenario_dict


def _write(tmp_path: Path, data: Any, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _with(path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    data = scenario_dict()
    data["robots"].append(
        {
            "name": "b",
            "model": "scout2",
            "priority": 2,
            "start": [0.0, -3.0, 1.57],
            "goal": [0.0, 3.0, 1.57],
        }
    )
    data["world"]["obstacles"] = [{"circle": {"center": [0.0, 0.0], "radius": 0.5}}]
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


ARM = [0.0, 0.9, -1.2, 0.3, 0.0]


def _manipulator(
    start_arm: list[float] | None = ARM,
    goal_arm: list[float] | None = ARM,
    elastic: dict[str, float] | None = None,
) -> dict[str, Any]:
    data = _with(("method", "application"), "unified")
    robot: dict[str, Any] = {
        "name": "arm",
        "model": "bullwinkle",
        "priority": 3,
        "start": {"base": [-3.0, 3.0, 0.0], "arm": start_arm},
        "goal": {"base": [3.0, 3.0, 0.0], "arm": goal_arm},
        "elastic": elastic or {"base": 1.0, "ee": 10.0},
    }
    for pose in ("start", "goal"):
        if robot[pose]["arm"] is None:
            del robot[pose]["arm"]
    data["robots"].append(robot)
    return data


REJECTED = {
    "unknown key": (_with(("method", "colour"), "red"), "method.colour", "unknown key"),
    "unknown nested key": (_with(("robots", 0, "speed"), 1.0), "robots[0].speed", "unknown key"),
    "wrong type": (_with(("method", "way_poses"), "twenty"), "method.way_poses", "integer"),
    "quoted number": (_with(("time", "dt"), "0.1"), "time.dt", "number"),
    "nan": (_with(("method", "k_r"), float("nan")), "method.k_r", "finite"),
    "inf": (_with(("time", "limit"), float("inf")), "time.limit", "finite"),
    "zero dt": (_with(("time", "dt"), 0.0), "time.dt", "greater than 0"),
    "negative limit": (_with(("time", "limit"), -1.0), "time.limit", "greater than 0"),
    "zero radius": (
        _with(("world", "obstacles"), [{"circle": {"center": [0, 0], "radius": 0.0}}]),
        "world.obstacles[0].circle.radius",
        "greater than 0",
    ),
    "way poses": (
        _with(("method", "way_poses"), 0),
        "method.way_poses",
        "greater than or equal to 1",
    ),
    "priority": (
        _with(("robots", 1, "priority"), 0),
        "robots[1].priority",
        "greater than or equal to 1",
    ),
    "duplicate name": (_with(("robots", 1, "name"), "a"), "robots[1].name", "duplicate robot name"),
    "unknown model": (_with(("robots", 1, "model"), "r2d2"), "robots[1].model", "unknown model"),
    "goal outside": (
        _with(("robots", 0, "goal"), [4.9, 0.0, 0.0]),
        "robots[0].goal.base",
        "inside the world bounds",
    ),
    "start outside": (
        _with(("robots", 1, "start"), [0.0, -7.0, 0.0]),
        "robots[1].start.base",
        "inside the world bounds",
    ),
    "start on robot": (
        _with(("robots", 1, "start"), [-2.8, 0.1, 0.0]),
        "robots[1].start.base",
        "overlaps a's start",
    ),
    "start on obstacle": (
        _with(("robots", 1, "start"), [0.3, 0.5, 0.0]),
        "robots[1].start.base",
        "overlaps world.obstacles[0]",
    ),
    "goals overlap": (
        _with(("robots", 1, "goal"), [3.1, 0.2, 0.0]),
        "robots[1].goal.base",
        "overlaps a's goal",
    ),
    "short pose": (_with(("robots", 0, "start"), [1.0, 2.0]), "robots[0].start.base", "at least 3"),
    "bad bounds": (
        _with(("world", "bounds"), [5.0, -5.0, -5.0, 5.0]),
        "world.bounds",
        "xmin < xmax",
    ),
    "two shapes": (
        _with(
            ("world", "obstacles"),
            [{"circle": {"center": [0, 0], "radius": 1.0}, "polygon": [[0, 0], [1, 0], [0, 1]]}],
        ),
        "world.obstacles[0]",
        "exactly one",
    ),
    "flat polygon": (
        _with(("world", "obstacles"), [{"polygon": [[0, 0], [1, 0], [2, 0]]}]),
        "world.obstacles[0].polygon",
        "zero area",
    ),
    "polygon whose edges cross": (
        _with(("world", "obstacles"), [{"polygon": [[0, -0.5], [2, 1.5], [2, -0.5], [0, 0.8]]}]),
        "world.obstacles[0].polygon",
        "not simple: self-intersection at (0.788, 0.288)",
    ),
    "polygon touching itself": (
        _with(("world", "obstacles"), [{"polygon": [[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]]}]),
        "world.obstacles[0].polygon",
        "not simple: ring self-intersection at (1.000, 0.000)",
    ),
    "arm on a base": (
        _with(("robots", 1, "start"), {"base": [0.0, -3.0, 1.57], "arm": [0.0]}),
        "robots[1].start.arm",
        "has no arm",
    ),
    "iterations per update": (
        _with(("method", "iterations"), {"force": 10, "qp": 0}),
        "method.iterations.qp",
        "greater than or equal to 1",
    ),
    "iterations of no update": (
        _with(("method", "iterations"), {"gradient": 10}),
        "method.iterations.gradient",
        "'force' or 'qp'",
    ),
    "arm joint beyond its limit": (
        _manipulator(start_arm=[0.0, 2.5, -1.2, 0.3, 0.0]),
        "robots[2].start.arm[1]",
        "joint arm_2 at 2.5 rad is outside its limits",
    ),
    "arm at start only": (
        _manipulator(goal_arm=None),
        "robots[2].goal.arm",
        "start gives arm joints, so goal must too",
    ),
    "unknown control point": (
        _manipulator(elastic={"base": 1.0, "gripper": 5.0}),
        "robots[2].elastic.gripper",
        "known: base, ee, elbow, forearm, upper_arm",
    ),
    "missing MJCF": (_with(("robots", 1, "model"), "no_such_robot.xml"), "robots[1].model", "MJCF"),
    "bad name": (_with(("name",), "Fig 6!"), "name", "pattern"),
    "no robots": (_with(("robots",), []), "robots", "at least 1"),
    # Sizes that multiply work have upper bounds, refused at once.
    "huge way_poses": (_with(("method", "way_poses"), 10**9), "method.way_poses", "less than"),
    "huge iterations": (_with(("method", "iterations"), 10**6), "method.iterations", "less than"),
    # A union (a number or one per update): the reason is the member of the value's own type.
    "d_r of one update not positive": (
        _with(("method", "d_r"), {"qp": -0.3}),
        "method.d_r.qp",
        "greater than 0, got -0.3",
    ),
    "d_r not a number": (_with(("method", "d_r"), "far"), "method.d_r:", "a valid number"),
    "huge plan_knots": (_with(("method", "plan_knots"), 10**5), "method.plan_knots", "less than"),
    "huge step count": (_with(("time",), {"dt": 1e-6, "limit": 60.0}), "time", "sampling times"),
    "huge polygon": (
        _with(("world", "obstacles"), [{"polygon": [[0.0, float(k) * 1e-3] for k in range(1001)]}]),
        "world.obstacles[0].polygon",
        "at most 1000",
    ),
    "too many robots": (
        _with(
            ("robots",),
            [
                {"name": f"r{k}", "model": "xavier", "start": [0, 0, 0], "goal": [1, 0, 0]}
                for k in range(1025)
            ],
        ),
        "robots",
        "at most 1024",
    ),
}


def _wall_with_gap(gap_m: float) -> dict[str, Any]:
    """Robot ``a`` from (-3, 0) to (3, 0) across a wall at x = 0 with a gap of ``gap_m``."""
    data = scenario_dict()
    half = gap_m / 2
    data["world"]["obstacles"] = [
        {"polygon": [[-0.1, -5.0], [0.1, -5.0], [0.1, -half], [-0.1, -half]]},
        {"polygon": [[-0.1, half], [0.1, half], [0.1, 5.0], [-0.1, 5.0]]},
    ]
    return data


XAVIER_DIAMETER_M = 2 * CATALOG["xavier"].radius_m


def test_a_goal_walled_off_from_its_start_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """1 cm too narrow a gap: no way from start to goal, named before anything runs."""
    path = _write(tmp_path, _wall_with_gap(XAVIER_DIAMETER_M - 0.01))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "robots[0].goal.base" in err, err
    assert "no way from a's start to its goal past the static obstacles" in err, err


def test_a_gap_the_robot_fits_through_keeps_the_goal_reachable(tmp_path: Path) -> None:
    load_scenario(_write(tmp_path, _wall_with_gap(XAVIER_DIAMETER_M + 0.01)))


@pytest.mark.parametrize("case", sorted(REJECTED))
def test_rejection_names_file_field_and_reason(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data, field, reason = REJECTED[case]
    path = _write(tmp_path, data)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and field in err and reason in err, err


@pytest.mark.parametrize("case", [c for c in sorted(REJECTED) if c.startswith(("huge", "too"))])
def test_absurd_sizes_are_refused_before_anything_of_their_size_is_built(
    case: str, tmp_path: Path
) -> None:
    """The refusal comes from validation: loading allocates no more than parsing the file takes
    (a chord of 10**9 way poses, or 10**11 sampling times of a run, would take gigabytes)."""
    path = _write(tmp_path, REJECTED[case][0])
    tracemalloc.start()
    try:
        with pytest.raises(ScenarioError):
            load_scenario(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 32 * 2**20, peak


def test_an_oversized_file_is_refused_before_it_is_parsed(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    path.write_text("# " + "x" * 8_000_001 + "\n")
    with pytest.raises(ScenarioError, match="more than 8000000"):
        load_scenario(path)


@pytest.mark.parametrize(
    ("text", "where"),
    [
        ("name: a\nname: b\n", "line 2"),
        ("name: [unclosed\n", "line"),
        ("- just\n- a list\n", "(top level)"),
    ],
)
def test_yaml_problems_are_one_line_errors(
    text: str, where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path, text)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and where in err and str(path) in err


def test_missing_file_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "absent.yaml")


def test_yaml_is_read_with_the_safe_loader(tmp_path: Path) -> None:
    path = _write(tmp_path, "name: !!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(ScenarioError, match="invalid YAML"):
        load_scenario(path)


@pytest.mark.parametrize(("written", "value"), [("2e-3", 2e-3), ("2E-3", 2e-3), ("0.5e1", 5.0)])
def test_numbers_in_exponent_form_are_numbers(tmp_path: Path, written: str, value: float) -> None:
    # PyYAML's YAML 1.1 resolver reads ``2e-3`` (no dot) and ``0.5e1`` (unsigned exponent) as
    # strings; YAML 1.2 and JSON read them as numbers, and so must a scenario file.
    data = scenario_dict()
    data.setdefault("method", {})["mu"] = "MU"
    scenario = load_scenario(_write(tmp_path, yaml.safe_dump(data).replace("MU", written)))
    assert scenario.method.mu == value


def test_valid_file_passes_with_documented_defaults(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path, _with(("name",), "ok-scenario"))
    assert main(["validate", str(path)]) == 0
    s = load_scenario(path)
    assert s.method.way_poses == 20 and s.method.modification == "first" and s.method.k_r == 4.0
    assert s.robots[0].start.base == [-3.0, 0.0, 0.0] and s.robots[0].k_c_base == 1.0


def test_every_paper_scenario_is_valid(paper_dir: Path) -> None:
    files = sorted(paper_dir.glob("*.yaml"))
    assert len(files) >= 5
    assert main(["validate", *map(str, files)]) == 0


def test_schema_command_prints_json_schema(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert "robots" in schema["properties"] and "method" in schema["properties"]


def test_console_script_exit_code_and_single_line(tmp_path: Path) -> None:
    bad = copy.deepcopy(REJECTED["unknown model"][0])
    path = _write(tmp_path, bad)
    proc = subprocess.run(
        [sys.executable, "-m", "qpcoord.cli", "validate", str(path)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr


def test_iterations_may_be_one_number_or_one_per_update() -> None:
    from qpcoord.scenario import parse_scenario

    both = parse_scenario(_with(("method", "iterations"), 7))
    assert (both.method.iterations_for("force"), both.method.iterations_for("qp")) == (7, 7)
    split = parse_scenario(_with(("method", "iterations"), {"force": 100}))
    assert (split.method.iterations_for("force"), split.method.iterations_for("qp")) == (100, 3)


def test_the_repulsion_range_may_be_one_number_or_one_per_update() -> None:
    """By default each update gets its own range; one number holds for every update, a user's
    registered update too; an update not named in a mapping gets its default."""
    from qpcoord.scenario import parse_scenario

    default = parse_scenario(_with(("method", "update"), "force")).method
    assert (default.d_r_for("force"), default.d_r_for("qp"), default.d_r_for("mine")) == (
        0.8,
        0.3,
        0.8,
    )
    one = parse_scenario(_with(("method", "d_r"), 0.5)).method
    assert (one.d_r_for("force"), one.d_r_for("qp"), one.d_r_for("mine")) == (0.5, 0.5, 0.5)
    split = parse_scenario(_with(("method", "d_r"), {"qp": 0.4})).method
    assert (split.d_r_for("force"), split.d_r_for("qp")) == (0.8, 0.4)


def test_a_user_mjcf_model_is_found_beside_the_scenario(tmp_path: Path) -> None:
    import shutil

    from qpcoord.robots.catalog import get_model
    from qpcoord.robots.model import BULLWINKLE_MJCF

    (tmp_path / "robots").mkdir()
    shutil.copy(BULLWINKLE_MJCF, tmp_path / "robots" / "my_arm.xml")
    data = _manipulator()
    data["robots"][2]["model"] = "robots/my_arm.xml"
    scenario = load_scenario(_write(tmp_path, data))
    model = get_model(scenario.robots[2].model)
    assert model.arm_dof == 5 and model.radius_m == pytest.approx(0.45)
    assert Path(scenario.robots[2].model).is_absolute()
