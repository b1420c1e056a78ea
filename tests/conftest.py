from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "problems" / "paper"


def scenario_dict(**overrides: Any) -> dict[str, Any]:
    """A small valid scenario as a mapping: one xavier crossing an empty world."""
    data: dict[str, Any] = {
        "name": "tiny",
        "time": {"dt": 0.1, "limit": 30.0},
        "world": {"bounds": [-5.0, -5.0, 5.0, 5.0]},
        "method": {"update": "force"},
        "robots": [
            {
                "name": "a",
                "model": "xavier",
                "priority": 1,
                "start": [-3.0, 0.0, 0.0],
                "goal": [3.0, 0.0, 0.0],
            },
        ],
    }
    data.update(overrides)
    return data


@pytest.fixture
def paper_dir() -> Path:
    return PAPER
