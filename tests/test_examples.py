"""Every script in examples/ runs to the end and prints what its docstring promises."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

EXPECTED = {
    "free_space_loop.py": "worst tool position error",
    "channel_head_tick.py": "carriage/tube_sheet",
    "urdf_robot.py": "nearest pair panda_",
    "custom_limit.py": "active ('link4/above_floor',)",
    "compare_methods.py": "same active set on 100.0 %",
}


def test_every_example_is_listed():
    assert {p.name for p in EXAMPLES.glob("*.py")} == set(EXPECTED)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_runs(name):
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name)], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert EXPECTED[name] in done.stdout, done.stdout
    doc = (EXAMPLES / name).read_text().split('"""')[1]
    assert "Run: ``python examples/" in doc  # each says what it shows and how to run it
