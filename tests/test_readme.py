"""The README's numbers are the result files' numbers: its reference table is results/runs.csv,
and every benchmark figure it quotes stands in that benchmark's output under results/bench/."""

from __future__ import annotations

import csv
import re

from tests.conftest import ROOT

README = (ROOT / "README.md").read_text()


def table_after(heading: str) -> list[dict[str, str]]:
    """The first Markdown table after ``heading``, as rows keyed by its header."""
    lines = README.split(heading, 1)[1].splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("|"))
    block = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        block.append([c.strip() for c in line.strip().strip("|").split("|")])
    return [dict(zip(block[0], row, strict=True)) for row in block[2:]]


def test_the_reference_table_is_results_runs_csv() -> None:
    with (ROOT / "results" / "runs.csv").open() as f:
        runs = {(r["scenario"], r["update"]): r for r in csv.DictReader(f)}
    table = table_after("## Reference results")
    assert len(table) == len(runs)
    for row in table:
        stored = runs[(row["scenario"], row["update"])]
        for column, cell in row.items():
            expected = {"True": "yes", "False": "no"}.get(stored[column], stored[column])
            assert cell == expected, (row["scenario"], row["update"], column)


def test_quoted_benchmark_figures_stand_in_their_outputs() -> None:
    """Every ``(results/bench/X.md: a, b, ...)`` citation lists numbers found in X.md."""
    cited = re.findall(r"\(results/bench/([a-z_]+\.md): ([^)]*)\)", README)
    assert cited, "the README quotes no benchmark"
    for name, numbers in cited:
        text = (ROOT / "results" / "bench" / name).read_text()
        for number in re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", numbers):
            assert number in text, (name, number)
