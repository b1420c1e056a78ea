"""What a benchmark prints is what it writes: each line goes to stdout as it comes, and (but
for ``--quick``) the whole output to ``results/bench/<name>.md`` under a title naming the
command."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


class Report:
    def __init__(self, name: str, title: str, *, write: bool, stem: str | None = None) -> None:
        """``name`` the script's; ``stem`` the file's, if it is not the script's."""
        self.path = ROOT / "results" / "bench" / f"{stem or name}.md"
        self.lines = [f"# {title} (python benchmarks/{name}.py)", ""]
        self.write = write

    def __call__(self, line: str = "") -> None:
        print(line, flush=True)
        self.lines.append(line)

    def close(self) -> None:
        if self.write:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.write_text("\n".join(self.lines).rstrip() + "\n")
