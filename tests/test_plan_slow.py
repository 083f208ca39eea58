"""`dampath plan` end to end on a small synthetic plant (tests/slot_plant.py: a slot the
plate must turn to pass, a collar to seat it in, boxes only), with the joints' margin of a
planned job (configs/ik_job.yaml), verified at 200 Hz: the plan passes its own
verification; its job, run again, reports no clearance that an independent engine
(python-fcl on the same shapes) does not confirm, and keeps the plate inside the slot by a
closed form; every transfer it wrote keeps d_s along every edge by an exact engine and
python-fcl; the same seed gives the same job files, byte for byte. The presets' own plans
are `make jobs` (docs/plants.md); their planned jobs run in tests/test_job.py."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from conftest import CONFIGS, exact_engine
from dampath.cli import main
from dampath.job import Job
from dampath.methods import METHODS
from fcl_reference import FclDistances, least_along
from slot_plant import SLOT, SLOT_LENGTH, slot_margin, write_plate_plan

pytestmark = pytest.mark.slow

IK = CONFIGS / "ik_job.yaml"
SHIFT = 0.03  #: m: the plant's mount this far off in x; the plan's one mount move takes it back


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """The one-plate plan in the slot plant, planned and verified by the command, the
    plant's mount 30 mm off in x and the plan's one mount move taking it back."""
    here = tmp_path_factory.mktemp("slot")
    path = write_plate_plan(here, IK, shift=SHIFT)
    code = main(["plan", str(path), "--out", str(here / "out"), "--quiet"])
    return here, code


def test_the_plan_is_written_only_verified(planned):
    here, code = planned
    record = json.loads((here / "out" / "plan.json").read_text())
    assert code == 0 and record["ok"], record["blocked"]
    for kind in ("install", "remove"):
        figures = record["verification"][kind]
        assert figures["ok"] and figures["stages_run"] == figures["stages_in_job"]
        assert figures["collisions"] == figures["joint_limit_violations"] == 0
        assert figures["unsolved_ticks"] == figures["ticks_below_safety_distance"] == 0
        assert figures["ticks_inside_joint_margin"] == 0
        assert figures["fraction_same_sets"] == 1.0
    job = Job.from_yaml(here / "out" / "install.yaml")
    assert job.ik.joint_limits.margin_rad == pytest.approx(math.radians(2.0), abs=1e-4)
    first = (here / "out" / "payload_plate.yaml").read_text().splitlines()[0]
    assert "as the plan's dam gives it" in first and "cut" not in first  # a given dam


def test_a_moved_mount_s_jobs_run_in_the_plant_beside_them(planned):
    """The mount moved by the plan: the jobs name plant.yaml beside them, whose base is the
    plant's moved by -30 mm in x (the preset's: an independent reading of the files), and
    plan.json and report.md say so."""
    here, _ = planned
    out = here / "out"
    for name in ("install.yaml", "remove.yaml"):
        assert yaml.safe_load((out / name).read_text())["scene"] == "plant.yaml"
    given = yaml.safe_load((here / "plant.yaml").read_text())["robot"]["base_xyz"]
    placed = yaml.safe_load((out / "plant.yaml").read_text())["robot"]["base_xyz"]
    assert placed == pytest.approx([given[0] - SHIFT, *given[1:]], abs=1e-12)
    preset = yaml.safe_load((CONFIGS / "plants" / "westinghouse_51.yaml").read_text())
    assert placed == pytest.approx(preset["robot"]["base_xyz"], abs=1e-12)
    job = Job.from_yaml(out / "install.yaml")
    assert np.allclose(job.plant.base_pose[:3, 3], placed, atol=1e-12)
    record = json.loads((out / "plan.json").read_text())
    assert record["mount_move"] == {"dx_m": -SHIFT, "dy_m": 0.0, "dyaw_deg": 0.0}
    assert "moved -30.0 mm in x" in (out / "report.md").read_text()


def test_the_job_reports_no_clearance_an_independent_engine_does_not_confirm(planned):
    """The install run again with the QP: at every 10th tick python-fcl, over the same
    shapes, measures what the run recorded (within 1e-6 m), so no tick is reported
    farther from anything than it is; along the take and pull-out, every corner and edge
    point of the plate inside the slot stays inside its square (a closed form on the slot's
    faces)."""
    here, _ = planned
    out = here / "run"
    job_file = str(here / "out" / "install.yaml")
    assert main(["job", job_file, "--method", "qp", "--out", str(out), "--quiet"]) == 0
    arrays = np.load(out / "trajectory.npz")
    q, clearance, stage = arrays["qp_q"], arrays["qp_clearance"], arrays["qp_stage"]
    job = Job.from_yaml(here / "out" / "install.yaml")
    engines = {}
    for k in range(0, len(clearance), 10):
        s = int(stage[k])
        if s not in engines:
            scene = job.scene(job.config.stages[s])
            engines[s] = FclDistances(exact_engine(job.placed, scene))
        distance, overlap = engines[s].compute(q[k + 1])
        assert not overlap.any()
        assert clearance[k] <= float(distance.min()) + 1e-6, (k, clearance[k], distance.min())
    first = job.scene(job.config.stages[0])  # the take and pull-out, the plate held
    slot, payload = first.frame("slot"), first.payload
    take = [k for k in range(len(clearance)) if stage[k] == 0]
    probe = METHODS["qp"](job.robot, first, job.ik)
    edges = _edge_points(payload.solid(payload.placement).vertices)
    least = math.inf
    for k in take[::20]:
        tool = probe.fk(q[k + 1])
        points = edges @ tool[:3, :3].T + tool[:3, 3]
        least = min(least, slot_margin(slot, points, SLOT, 0.0, SLOT_LENGTH))
    assert 0.0 < least < math.inf


def _edge_points(vertices: np.ndarray, step: float = 0.002) -> np.ndarray:
    """Points every ``step`` (m) along every edge between the box's 8 corners."""
    points = [vertices]
    for i in range(len(vertices)):
        for j in range(i + 1, len(vertices)):
            a, b = vertices[i], vertices[j]
            if np.count_nonzero(np.abs(a - b) > 1e-9) != 1 and len(vertices) == 8:
                continue
            count = max(2, int(np.linalg.norm(b - a) / step))
            points.append(a + np.linspace(0.0, 1.0, count)[:, None] * (b - a))
    return np.vstack(points)


def test_every_planned_transfer_keeps_d_s_by_an_independent_clearance(planned):
    """Every transfer's edges through its via to its goal (the first edge, from where the
    stage before ended, is the verification's, tick by tick) checked every 10 mrad by an
    exact engine (every pair, no coherence) and every fourth point by python-fcl: no
    overlap, never nearer than d_s less 1 mm (the planner keeps d_s + 10 mm at 1 cm
    steps; its ends may sit at d_s, held there by the tick's damper)."""
    here, _ = planned
    transfers = 0
    for name in ("install.yaml", "remove.yaml"):
        job = Job.from_yaml(here / "out" / name)
        for stage in job.config.stages:
            if stage.transfer is None:
                continue
            transfers += 1
            vias = [np.array(v) for v in (*stage.via, stage.transfer)]
            least = least_along(exact_engine(job.placed, job.scene(stage)), vias)
            d_s = job.ik_config(stage).distances.safety_distance
            assert least > d_s - 1e-3, (name, stage.name, least)
    assert transfers >= 2


def test_the_same_seed_gives_the_same_job_files(planned, tmp_path):
    """The same inputs and seed, planned again from another folder: the same job files."""
    here, _ = planned
    path = write_plate_plan(tmp_path, IK, shift=SHIFT)
    assert main(["plan", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    for name in ("install.yaml", "remove.yaml", "payload_plate.yaml", "plant.yaml"):
        assert (tmp_path / "out" / name).read_bytes() == (here / "out" / name).read_bytes()
