"""The package: a lean core whose import pulls in no extra, and the public API."""

from __future__ import annotations

import importlib.metadata
import re
import subprocess
import sys

import dampath

CORE = {"numpy", "pin", "qpsolvers", "daqp", "pyyaml", "pydantic"}


def test_core_dependencies_are_the_lean_set():
    required = importlib.metadata.requires("dampath") or []
    core = {re.split(r"[<>=!~ ;\[]", r)[0].lower() for r in required if "extra ==" not in r}
    assert core == CORE


def test_importing_the_library_and_its_cli_loads_no_extra():
    code = (
        "import sys, dampath, dampath.cli, dampath.compare, dampath.scenario;"
        "print(sorted(m for m in ('matplotlib', 'tqdm', 'fcl', 'pink') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_public_api_is_exported():
    for name in dampath.__all__:
        assert hasattr(dampath, name), name
    assert dampath.Limit and dampath.Objective and dampath.TickState and dampath.IKSolver


def test_the_public_api_is_small_and_every_other_name_has_a_home():
    """About 25 names at the top (Pink exports 11), no two a reader could confuse; the
    names that left the top level are where their module is."""
    assert len(set(dampath.__all__) - {"__version__"}) == 28
    assert "Limits" not in dir(dampath) and not hasattr(dampath, "Limits")
    from dampath.clearance import DistanceReport
    from dampath.robots import JointBounds, kaerot
    from dampath.scenario import Scenario
    from dampath.task import pose_error

    assert isinstance(kaerot().limits, JointBounds)
    assert DistanceReport and Scenario and pose_error
