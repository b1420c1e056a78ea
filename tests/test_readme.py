"""The README's numbers are the result files' numbers: its result blocks are rendered from
results/ by scripts/readme.py, and every benchmark figure it quotes stands in that benchmark's
output under results/bench/."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path
from types import ModuleType

from tests.conftest import ROOT

README = (ROOT / "README.md").read_text()


def readme_script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("readme_script", ROOT / "scripts" / "readme.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_result_blocks_are_rendered_from_the_reference_tables() -> None:
    """The reference table, the paper's claims and the safety layer's activity are what
    ``python scripts/readme.py`` renders from results/ today (it refuses claims that fail)."""
    script = readme_script()
    assert script.render(README, script.Results(ROOT / "results")) == README


def test_a_stale_block_is_found(tmp_path: Path) -> None:
    script = readme_script()
    stale = README.replace("| fig6-priority | force | yes |", "| fig6-priority | force | no |")
    (tmp_path / "README.md").write_text(stale)
    args = ["--check", "--readme", str(tmp_path / "README.md")]
    assert script.main(args) == 1
    assert script.main(args[1:]) == 0 and script.main(args) == 0  # rewritten, then current


#: A number as a whole token: not a piece of a longer one (``38.8`` is not in ``38.81``).
NUMBER = re.compile(r"(?<![\d.])-?\d+(?:\.\d+)?(?:e-?\d+)?(?!\d|\.\d)")


def numbers_in(text: str) -> set[float]:
    return {float(token) for token in NUMBER.findall(text)}


def test_numbers_are_read_as_whole_tokens() -> None:
    assert numbers_in("| 38.81 | 1.23x | 7 ms, 0.5.") == {38.81, 1.23, 7.0, 0.5}
    assert 38.8 not in numbers_in("38.81") and 1.0 not in numbers_in("12 and 1.5")


#: ``(results/bench/X.md: a, b, ...)``: numbers quoted from a benchmark's output.
CITATION = re.compile(r"\(results/bench/([a-z_-]+\.md): ([^)]*)\)")

#: The README and the design notes, every page that quotes a benchmark.
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_quoted_benchmark_figures_stand_in_their_outputs() -> None:
    """Every citation lists numbers that stand in its benchmark's output as numbers of their
    own, token by token, in the README and in every page of docs/."""
    cited = {page.name: CITATION.findall(page.read_text()) for page in PAGES}
    assert cited["README.md"] and cited["benchmarks.md"], (
        "a page that quotes benchmarks quotes none"
    )
    for page, citations in cited.items():
        for name, numbers in citations:
            found = numbers_in((ROOT / "results" / "bench" / name).read_text())
            for number in NUMBER.findall(numbers):
                assert float(number) in found, (page, name, number)


def test_a_citation_that_does_not_stand_is_found() -> None:
    """The check reads hyphenated outputs and catches a number its output does not hold."""
    [(name, numbers)] = CITATION.findall("(results/bench/sensitivity-ranked.md: 37.9, 60.0)")
    assert name == "sensitivity-ranked.md" and NUMBER.findall(numbers) == ["37.9", "60.0"]
    found = numbers_in((ROOT / "results" / "bench" / "sensitivity-ranked.md").read_text())
    assert 37.9 in found and 37.95 not in found


def test_the_first_screen_has_the_commands_and_the_readme_is_short() -> None:
    """A newcomer finds the two commands on the first screen, and the API and the scenario
    file format soon after; the README stays a first hour's read (at most 15 KB)."""
    assert len(README.encode()) <= 15_000
    first_screen = "\n".join(README.splitlines()[:30])
    assert "qpcoord batch problems/ --out results/" in first_screen
    assert "python -m pytest" in first_screen
    headings = [line for line in README.splitlines() if line.startswith("## ")]
    assert headings[:2] == ["## Using it", "## Scenario files"]
