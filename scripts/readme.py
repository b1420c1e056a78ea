"""Regenerate the README's result sections from ``results/`` (``--check``: only compare).

Every number the README quotes from the reference batch lives in a block between
``<!-- begin NAME -->`` and ``<!-- end NAME -->``, rendered here from ``results/runs.csv`` and
``results/robots.csv``. A claim the numbers no longer support (the paper's orderings, no contact)
raises instead of being printed, so the prose cannot drift from the tables:

    qpcoord batch problems/ --out results/ --update force,qp
    python scripts/readme.py            # rewrite README.md's blocks
    python scripts/readme.py --check    # exit 1 if a block is stale (the tests run this)
"""

from __future__ import annotations

import argparse
import csv
import re
import sys
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Columns of the README's reference table, in order.
TABLE_COLUMNS = (
    "scenario", "update", "success", "collisions", "min_clearance_m", "makespan_s",
    "path_ratio_mean", "jerk_mean", "ee_line_failures", "safety_active_frac",
    "safety_infeasible", "safety_brakes", "deadlocks_resolved",
)  # fmt: skip

Row = dict[str, str]


class Results:
    """The reference batch's tables, looked up by scenario, update and robot."""

    def __init__(self, folder: Path) -> None:
        with (folder / "runs.csv").open() as f:
            self.runs = list(csv.DictReader(f))
        with (folder / "robots.csv").open() as f:
            self.robots = list(csv.DictReader(f))

    def run(self, scenario: str, update: str) -> Row:
        return next(r for r in self.runs if (r["scenario"], r["update"]) == (scenario, update))

    def robot(self, scenario: str, update: str, robot: str) -> Row:
        key = (scenario, update, robot)
        return next(r for r in self.robots if (r["scenario"], r["update"], r["robot"]) == key)

    def total_path_m(self, scenario: str, update: str) -> float:
        """Every robot's travelled length, summed."""
        rows = [r for r in self.robots if (r["scenario"], r["update"]) == (scenario, update)]
        return sum(float(r["path_length_m"]) for r in rows)

    def value(self, scenario: str, update: str, robot: str, column: str) -> float:
        return float(self.robot(scenario, update, robot)[column])


def claim(holds: bool, what: str) -> None:
    """Refuse to render a sentence the results no longer support."""
    if not holds:
        raise SystemExit(f"README claim no longer holds: {what}")


def reference_table(res: Results) -> str:
    lines = [
        "| " + " | ".join(TABLE_COLUMNS) + " |",
        "|" + "---|" * len(TABLE_COLUMNS),
    ]
    for row in res.runs:
        lines.append("| " + " | ".join(row[c] for c in TABLE_COLUMNS) + " |")
    contacts = sum(int(r["collisions"] or 0) for r in res.runs)
    claim(contacts == 0, "no run of the reference batch has a contact")
    errors = [r for r in res.runs if r["error"]]
    claim(not errors, "every run of the reference batch completes")
    return "\n".join(lines)


def paper_claims(res: Results) -> str:
    f = "force"
    bw6 = res.value("fig6-priority", f, "bullwinkle", "path_ratio")
    bw5 = res.value("fig5-no-priority", f, "bullwinkle", "path_ratio")
    total = {
        s: sum(
            float(r["path_length_m"]) for r in res.robots if (r["scenario"], r["update"]) == (s, f)
        )
        for s in ("fig5-no-priority", "fig6-priority")
    }
    claim(bw6 < 1.0 + 0.01 and bw5 > bw6, "Bullwinkle goes straight with priority only")
    claim(total["fig6-priority"] < total["fig5-no-priority"], "priority shortens the paths")
    jerk = {
        name: res.value(f"fig{k}-{name}", f, "peoplebot", "jerk")
        for k, name in ((7, "basic"), (8, "first"), (9, "second"))
    }
    claim(jerk["basic"] > jerk["second"] > jerk["first"], "jerk: basic > second > first")
    pb8 = res.value("fig8-first", f, "peoplebot", "path_ratio")
    claim(
        pb8 > max(res.value(f"fig{k}-{n}", f, "peoplebot", "path_ratio")
                  for k, n in ((7, "basic"), (9, "second"))),
        "with first, PeopleBot's path is the longest",
    )  # fmt: skip
    ee_qp = res.value("fig10-task-consistent", "qp", "bullwinkle", "ee_line_dev_max_m")
    ee_force = res.value("fig10-task-consistent", f, "bullwinkle", "ee_line_dev_max_m")
    line_failures = int(res.run("fig10-task-consistent", "qp")["ee_line_failures"])
    claim(ee_qp <= 1e-9 and ee_force > 1e3 * ee_qp, "the QP holds the line, force does not")
    parts = {u: res.robot("fig11-parts", u, "bullwinkle") for u in ("force", "qp")}
    unified = {u: res.robot("fig11-unified", u, "bullwinkle") for u in ("force", "qp")}
    claim(all(p["reached"] == "yes" for p in parts.values()), "in parts Bullwinkle arrives")
    claim(all(res.run("fig11-unified", u)["success"] == "no" for u in unified),
          "in unified neither run succeeds")  # fmt: skip
    track_parts = max(float(p["tracking_err_max_m"]) for p in parts.values())
    track_unified = min(float(u["tracking_err_max_m"]) for u in unified.values())
    claim(track_unified > 1e3 * track_parts, "unified cannot be tracked, parts can")
    return f"""\
- **Fig. 6, priority**: Bullwinkle (priority 1) goes straight, path ratio {bw6:.4f} (it stops within
  the 5 cm goal tolerance); the three robots travel {total["fig6-priority"]:.2f} m in all, against \
{total["fig5-no-priority"]:.2f} m without
  priority (Fig. 5), where Bullwinkle detours (path ratio {bw5:.4f}).
- **Figs. 7-9**: PeopleBot's jerk is largest with `basic` ({jerk["basic"]:.4f}), then `second`
  ({jerk["second"]:.4f}), smallest with `first` ({jerk["first"]:.4f}). With `first` its chord is \
dragged along by
  the Scout that leaves through it, and its path is the longest (ratio {pb8:.4f}).
- **Fig. 10, task-consistent motion**: with the QP the end effector stays within {ee_qp:.3g} m of
  its start-goal segment (mink holds the line to 1e-9 m within the joint limits; it failed to in
  {line_failures} way-pose updates); with the paper's k_c,ee = 500 k_c it strays {ee_force:.4f} m.
- **Fig. 11, unified against parts** on the skid-steered Bullwinkle: in parts the tracker stays
  within {track_parts:.3g} m of its plan and Bullwinkle arrives \
({parts["force"]["time_to_goal_s"]} s force, {parts["qp"]["time_to_goal_s"]} s qp); in
  unified the tracker falls {track_unified:.3f} m behind the whole-body plan, the end effector \
strays
  {float(unified["force"]["ee_plan_dev_max_m"]):.4f} m (force) and \
{float(unified["qp"]["ee_plan_dev_max_m"]):.4f} m (qp) from where the plan puts it, and neither run
  succeeds."""


def safety_activity(res: Results) -> str:
    def frac(scenario: str) -> list[float]:
        return [float(res.run(scenario, u)["safety_active_frac"]) for u in ("force", "qp")]

    figures = {"fig5-no-priority": "5", "fig6-priority": "6", "fig7-basic": "7",
               "fig8-first": "8", "fig9-second": "9", "fig10-task-consistent": "10",
               "fig11-parts": "11 (parts)", "fig11-unified": "11 (unified)"}  # fmt: skip
    # The paper's manipulator method moves the base clear of everyone: nothing for the layer.
    quiet = ("fig10-task-consistent", "fig11-parts")
    claim(all(v == 0 for s in quiet for v in frac(s)), "the layer never acts in figs. 10, 11 parts")
    fig8 = frac("fig8-first")
    others = [v for s in figures if s != "fig8-first" for v in frac(s)]
    claim(max(others) < min(fig8), "fig. 8 is where the layer acts most")
    idle = [figures[s] for s in figures if max(frac(s)) == 0]
    busy = [s for s in figures if s != "fig8-first" and max(frac(s)) > 0]
    light = [100 * v for s in busy for v in frac(s) if v > 0]
    share = f"{min(light):.2f}%" if len(light) == 1 else f"{min(light):.2f}-{max(light):.2f}%"
    some = (
        f", acts on {share} of robot-steps in fig{'s' if len(busy) > 1 else ''}. "
        f"{', '.join(figures[s] for s in busy)}"
        if busy
        else ""
    )
    dropped = sum(int(r["planner_obstacles_dropped"] or 0) for r in res.runs)
    brakes = sum(int(r["safety_brakes"] or 0) for r in res.runs)
    paper = [r for r in res.runs if r["scenario"].startswith("fig")]
    families = [r for r in res.runs if not r["scenario"].startswith("fig")]
    return f"""\
**What the safety layer does here.** It never acts in figs. {", ".join(idle)}{some} and acts \
on {100 * min(fig8):.1f}-{100 * max(fig8):.1f}% of robot-steps in fig. 8, where the Scout passes
PeopleBot closely; its shield made {brakes} robot-steps brake in all {len(res.runs)} runs. None of
the {len(paper)} paper runs and {len(families)} family runs has a contact; the level planner left
{dropped} obstacles within reach out of its solves."""


BLOCKS: dict[str, Callable[[Results], str]] = {
    "reference-table": reference_table,
    "paper-claims": paper_claims,
    "safety-activity": safety_activity,
}


def render(readme: str, res: Results) -> str:
    """``readme`` with every block rendered afresh; a block it lacks is an error."""
    for name, make in BLOCKS.items():
        pattern = re.compile(rf"(<!-- begin {name} -->\n).*?(\n<!-- end {name} -->)", re.S)
        if not pattern.search(readme):
            raise SystemExit(f"README.md: no block {name!r}")
        body = make(res)

        def fill(m: re.Match[str], body: str = body) -> str:
            return m.group(1) + body + m.group(2)

        readme = pattern.sub(fill, readme)
    return readme


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare only; exit 1 if stale")
    parser.add_argument("--results", type=Path, default=ROOT / "results")
    parser.add_argument("--readme", type=Path, default=ROOT / "README.md")
    args = parser.parse_args(argv)
    text = args.readme.read_text()
    fresh = render(text, Results(args.results))
    if args.check:
        if fresh != text:
            print(f"{args.readme}: result blocks are stale; run python scripts/readme.py")
            return 1
        return 0
    args.readme.write_text(fresh)
    return 0


if __name__ == "__main__":
    sys.exit(main())
