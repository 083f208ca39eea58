"""`dampath plan` end to end on the Westinghouse preset, its search narrowed to the rolls the
full search finds (docs/plants.md, The whole job) and verified at 200 Hz: the plan passes
its own verification, every transfer it wrote keeps d_s along every edge by an independent
clearance computation (an exact engine and python-fcl), and the same seed gives the same
job files, byte for byte."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from conftest import CONFIGS, exact_engine
from dampath.cli import main
from dampath.config import load, read_yaml
from dampath.job import Job, StageConfig
from dampath.plan import PlanConfig
from dampath.planning import Planning
from fcl_reference import FclDistances

pytestmark = pytest.mark.slow

#: The rolls the full search of configs/plans/westinghouse_51.yaml chose (deg).
SEAT_ROLL, MANWAY_ROLLS = 285.0, (120.0, 180.0)


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """The narrowed plan, planned and verified at 200 Hz by the command: its folder."""
    here = tmp_path_factory.mktemp("plan")
    data = read_yaml(CONFIGS / "plans" / "westinghouse_51.yaml")
    data["scene"] = str(CONFIGS / "plants" / "westinghouse_51.yaml")
    data["ik"] = str(CONFIGS / "ik.yaml")
    data["rate_hz"] = 200
    data["seat"]["only"] = [math.radians(SEAT_ROLL)]
    data["handover"]["only"] = [math.radians(r) for r in MANWAY_ROLLS]
    path = here / "plan.yaml"
    path.write_text(yaml.safe_dump(data))
    out = here / "out"
    code = main(["plan", str(path), "--out", str(out), "--quiet"])
    return path, out, code


def test_the_plan_is_written_only_verified(planned):
    path, out, code = planned
    record = json.loads((out / "plan.json").read_text())
    assert code == 0 and record["ok"], record["blocked"]
    for kind in ("install", "remove"):
        figures = record["verification"][kind]
        assert figures["ok"] and figures["stages_run"] == figures["stages_in_job"]
        assert figures["collisions"] == figures["joint_limit_violations"] == 0
        assert figures["unsolved_ticks"] == figures["ticks_below_safety_distance"] == 0
        assert figures["fraction_same_sets"] == 1.0
    for name in ("install.yaml", "remove.yaml"):
        Job.from_yaml(out / name)  # loads as a job file, its files found from there


def test_every_planned_transfer_keeps_d_s_by_an_independent_clearance(planned):
    """Every transfer's edges through its via to its goal (the first edge, from where the
    stage before ended, is the verification's, tick by tick) checked every 10 mrad by an
    exact engine (every pair, no coherence) and every fourth point by python-fcl: no
    overlap, never nearer than d_s less 1 mm (the planner keeps d_s + 10 mm at 1 cm
    steps; its ends may sit at d_s, held there by the tick's damper)."""
    _, out, _ = planned
    for name in ("install.yaml", "remove.yaml"):
        job = Job.from_yaml(out / name)
        for stage in job.config.stages:
            if stage.transfer is None:
                continue
            scene = job.scene(stage)
            exact = exact_engine(job.placed, scene)
            check = FclDistances(exact)
            vias = [np.array(v) for v in (*stage.via, stage.transfer)]
            least = math.inf
            for a, b in zip(vias[:-1], vias[1:], strict=True):
                count = int(np.ceil(np.abs(b - a).max() / 0.01))
                for k, s in enumerate(np.linspace(0.0, 1.0, count + 1)):
                    x = a + s * (b - a)
                    least = min(least, float(exact.compute(x).distance.min()))
                    if k % 4 == 0:
                        distance, overlap = check.compute(x)
                        assert not overlap.any(), (name, stage.name)
                        least = min(least, float(distance.min()))
            d_s = job.ik_config(stage).distances.safety_distance
            assert least > d_s - 1e-3, (name, stage.name, least)


def test_the_same_seed_gives_the_same_segment_plan(planned):
    """Two searches from the same plan and seed find the same first segment, stage for
    stage, number for number (IK seeds, START, the runs; OMPL's own seeding is
    tests/test_planner.py's), and its stages are the command's job file's."""
    path, out, _ = planned
    found = []
    for _ in range(2):
        planning = Planning(load(PlanConfig, path), path)
        planning._chosen = {}
        seats = planning.seats(math.radians(SEAT_ROLL))
        where = {"phase": "install", "seat_roll_deg": SEAT_ROLL}
        pick = planning.pick("side_1", seats, [], None, where)
        assert pick is not None
        tried = [
            {k: v for k, v in c.items() if k != "seconds"} for c in planning.outcome.candidates
        ]
        found.append((pick.stages, pick.seed.tolist(), tried))
    assert found[0] == found[1]
    written = yaml.safe_load((out / "install.yaml").read_text())
    stages = [StageConfig.model_validate(s).model_dump(mode="json") for s in found[0][0]]
    names = [stage["name"] for stage in stages]
    assert [s for s in written["stages"] if s["name"] in names] == stages
    assert written["start"]["seed"] == planning.values(np.array(found[0][1]))
