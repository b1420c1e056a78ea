"""The examples run as a user would run them, and do what they say."""

from __future__ import annotations

import subprocess
import sys

from tests.conftest import ROOT


def test_the_online_loop_brings_every_robot_home() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "online_loop.py")],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "every robot home: True" in proc.stdout, proc.stdout
    assert "collisions=0" in proc.stdout, proc.stdout
