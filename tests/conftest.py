"""Shared fixtures and independent reference computations for the tests."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import dampath
from dampath.distances import DistanceEngine
from dampath.robots import KaerotOptions
from dampath.scenario import Scenario

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
#: The hand-taught whole job (install_dam.yaml, remove_dam.yaml): the job runner's fixture.
TAUGHT = Path(__file__).resolve().parent / "data" / "taught"

# Table 1 of the paper, typed in again here (mm, deg) so that the reference does not read the
# library's own copy: (alpha_{i-1}, a_{i-1}, d_i) for arm joints 1..7.
PAPER_DH = [
    (0, 0.0, 0.0),
    (90, 279.5, 0.0),
    (0, 689.3, 0.0),
    (0, 482.6, 0.0),
    (-90, 133.6, 0.0),
    (-90, 0.0, 375.0),
    (90, 0.0, 0.0),
]


def rot_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans(x: float, y: float, z: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = [x, y, z]
    return out


def dh_frames(q: np.ndarray, platform_axis=(0.0, 0.0, 1.0)) -> list[np.ndarray]:
    """Poses of frames {0}..{7} in the base frame by a plain product of modified-DH matrices.

    ``q`` is in configuration order [platform (m), theta_1..theta_7 (rad)].
    """
    axis = np.asarray(platform_axis, dtype=float)
    pose = trans(*(q[0] * axis / np.linalg.norm(axis)))
    frames = [pose]
    for (alpha_deg, a_mm, d_mm), theta in zip(PAPER_DH, q[1:], strict=True):
        link = rot_x(np.deg2rad(alpha_deg)) @ trans(a_mm / 1e3, 0, 0)
        pose = pose @ link @ rot_z(theta) @ trans(0, 0, d_mm / 1e3)
        frames.append(pose)
    return frames


@pytest.fixture(scope="session")
def kaerot() -> dampath.Robot:
    return dampath.kaerot()


@pytest.fixture(scope="session")
def unbounded_kaerot() -> dampath.Robot:
    """The KAEROT with velocity limits of 100 rad/s and m/s: for the closed forms of
    eqs. (12)-(14), which the velocity rows would otherwise join."""
    return dampath.kaerot(KaerotOptions(joint_speed=(100.0,) * 7, platform_speed=100.0))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


@pytest.fixture(scope="session")
def scene() -> dampath.Scene:
    return dampath.load_scene(CONFIGS / "channel_head.yaml")


@pytest.fixture(scope="session")
def engine(scene, kaerot) -> DistanceEngine:
    return DistanceEngine(kaerot.placed(scene.base_pose), scene)


def probe_robot(position: np.ndarray, radius: float) -> dampath.Robot:
    """A one-joint 'robot' holding a sphere of ``radius`` (m) at ``position`` (world, m).

    Its single prismatic joint moves along world x within +-1 mm around the position.
    """
    import coal
    import pinocchio as pin

    model = pin.Model()
    joint = model.addJoint(
        0,
        pin.JointModelPX(),
        pin.SE3(np.eye(3), np.asarray(position, dtype=float)),
        "probe",
        np.ones(1),
        np.ones(1),
        np.array([-1e-3]),
        np.array([1e-3]),
    )
    model.addFrame(pin.Frame("tip", joint, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    geometry = pin.GeometryModel()
    geometry.addGeometryObject(
        pin.GeometryObject("probe", joint, 0, pin.SE3.Identity(), coal.Sphere(radius))
    )
    return dampath.Robot(model, geometry, "tip", name="probe")


#: A folded, non-singular arm pose, clear of the manway when the robot stands on its axis.
MANWAY_HOME = [0.0, 1.83, 0.04, -1.68, -0.29, -1.19, -1.35, 0.61]


def manway_scene(tmp_path: Path, offset: float, home=None):
    """The channel head with the robot standing on the manway axis, ``offset`` (m) outside
    its outer end, base z (the platform axis) pointing into the bowl."""
    import math

    import pinocchio as pin
    import yaml

    from dampath.scenes.channel_head import bore_frame, bore_outer_end

    data = yaml.safe_load((CONFIGS / "channel_head.yaml").read_text())
    config = dampath.load_scene(CONFIGS / "channel_head.yaml").builder
    frame = bore_frame(config.manway)
    rotation = frame @ np.diag([1.0, -1.0, -1.0])  # z inwards, right-handed
    position = frame[:, 2] * (bore_outer_end(config, config.manway) + offset)
    data["robot"] = {
        "base_xyz": [float(v) for v in position],
        "base_rpy": [float(v) for v in pin.rpy.matrixToRpy(rotation)],
        "home": list(MANWAY_HOME if home is None else home),
    }
    assert math.isfinite(offset)
    (tmp_path / "dam_segment.yaml").write_text((CONFIGS / "dam_segment.yaml").read_text())
    path = tmp_path / "manway_scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return dampath.load_scene(path)


def write_scene(tmp_path: Path, mutate, name: str = "channel_head.yaml") -> Path:
    """A copy of a shipped scene file (and the payload file it names) in ``tmp_path``,
    its YAML data changed by ``mutate(data)``."""
    import shutil

    import yaml

    data = yaml.safe_load((CONFIGS / name).read_text())
    mutate(data)
    shutil.copy(CONFIGS / "dam_segment.yaml", tmp_path / "dam_segment.yaml")
    path = tmp_path / f"scene_{name}"
    path.write_text(yaml.safe_dump(data))
    return path


def panda_urdf() -> tuple[str, str]:
    """The Panda's URDF from example-robot-data (a dev dependency) and its package folder."""
    import importlib.metadata

    files = importlib.metadata.files("example-robot-data") or []
    urdf = next(f for f in files if str(f).endswith("panda_description/urdf/panda.urdf"))
    path = str(urdf.locate())
    return path, path.split("example-robot-data/robots")[0]


def exact_engine(robot, scene, **options):
    """A distance engine that measures every monitored pair exactly at every call: the
    reference of the tests (a detection distance beyond any reach, no coherence)."""
    return DistanceEngine(robot, scene, detection_distance=10.0, coherent=False, **options)


def contact_of(report, name: str) -> int:
    """Index of the nearest contact (rank 1) of the monitored pair ``name`` in ``report``."""
    k = report.names.index(name)
    hits = np.flatnonzero((report.contact_group == k) & (report.contact_rank == 1))
    assert hits.size == 1, f"{name} has no contact"
    return int(hits[0])


def scenario_copy(tmp_path, **changes) -> str:
    """The shipped scenario, its scene and IK files copied to tmp_path, top-level keys
    changed."""
    for name in ("channel_head.yaml", "dam_segment.yaml", "ik.yaml"):
        shutil.copy(CONFIGS / name, tmp_path / name)
    data = yaml.safe_load((CONFIGS / "nozzle_dam.yaml").read_text())
    data.update(changes)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


TICKS = """
import json, sys, numpy as np
from dampath.scenario import Scenario, make_solver
scenario = Scenario.from_yaml(sys.argv[1])
solver = make_solver(scenario, sys.argv[4])
solver.reset(json.loads(sys.argv[5]))
print(type(solver.engine.narrow).__name__, file=sys.stderr)
q = np.array(json.loads(sys.argv[2]))
out = []
for k in range(int(sys.argv[3])):
    pose, twist = scenario.path.at(k * scenario.dt)
    result = solver.step(q, twist, scenario.dt, target=pose)
    out.append([result.qdot.tolist(), result.active_names])
    q = q + scenario.dt * result.qdot
print(json.dumps(out))
"""


def ticks_in_a_process(
    variable: str, value: str, ticks: int, method: str = "qp"
) -> tuple[list, str]:
    """The demo path's first ``ticks`` ticks of ``method`` from START, in a fresh process
    with the environment ``variable=value``: per tick [qdot, active names]; and the class of
    the narrow phase it ran."""
    scenario = Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")
    from dampath.scenario import make_solver
    from dampath.start import optimal_start

    start = optimal_start(
        scenario, make_solver(scenario, "qp"), make_solver(scenario, "working-set")
    )
    args = [sys.executable, "-c", TICKS, str(CONFIGS / "nozzle_dam.yaml")]
    done = subprocess.run(
        [
            *args,
            json.dumps(start.q.tolist()),
            str(ticks),
            method,
            json.dumps(sorted(start.working_set)),
        ],
        capture_output=True,
        text=True,
        env={**os.environ, variable: value},
        check=True,
    )
    return json.loads(done.stdout), done.stderr.strip().splitlines()[-1]


# --- the catalogue's count (docs/robustness.md, "The count") --------------------------------
#
# With DAMPATH_REFUSALS=FILE, every DampathError the library makes during the run is counted:
# each is one bad input the suite tried and dampath refused (in this process; the command
# line's and the service's subprocesses are not counted). Its family is its type and the
# shape of its message (numbers, quoted values and paths taken out). FILE gets the totals.

_REFUSALS: list[tuple[str, str]] = []


def _family(error: BaseException) -> str:
    import re

    text = str(error).split(", got ")[0].split(" got ")[0]  # the value given is no family
    text = re.sub(r"[a-z]+://\S+|(?:/[^\s:/]+)+/?", "PATH", text)  # files, folders, addresses
    text = re.sub(r"'[^']*'|\"[^\"]*\"", "'_'", text)  # quoted values and names
    text = re.sub(r"[-+]?\d[\d.eE+-]*", "#", text)  # numbers
    text = re.sub(r"\[[^\]]*\]|\([^)]*\)", "(_)", text)  # lists, shapes
    return f"{type(error).__name__}: {' '.join(text.split()[:8])}"


if os.environ.get("DAMPATH_REFUSALS"):
    _init = dampath.DampathError.__init__

    def _counted(self, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003
        _init(self, *args, **kwargs)
        _REFUSALS.append((type(self).__name__, _family(self)))

    dampath.DampathError.__init__ = _counted  # type: ignore[method-assign]


def pytest_sessionfinish(session, exitstatus):  # noqa: ANN001
    path = os.environ.get("DAMPATH_REFUSALS")
    if path:
        from collections import Counter

        families = Counter(family for _, family in _REFUSALS)
        kinds = Counter(kind for kind, _ in _REFUSALS)
        Path(path).write_text(
            json.dumps(
                {
                    "refused": len(_REFUSALS),
                    "families": len(families),
                    "by_type": dict(kinds),
                    "by_family": dict(families.most_common()),
                },
                indent=1,
            )
        )


#: The frames per second of the animated run (test_animate, test_recording, test_viewer).
ANIMATE_FPS = 5.0


@pytest.fixture(scope="session")
def run(tmp_path_factory):
    """The nozzle-dam scenario at 50 Hz, both methods, simulated with --animate: made once
    for the picture tests."""
    from dampath.cli import main

    folder = tmp_path_factory.mktemp("animate")
    config = scenario_copy(folder, rate_hz=50)
    out = folder / "run"
    main(
        ["simulate", config, "--method", "both", "--animate", "--fps", str(ANIMATE_FPS)]
        + ["--out", str(out), "--quiet", "--no-figures"]
    )
    return out


@pytest.fixture(scope="module")
def nozzle() -> Scenario:
    """The nozzle-dam scenario (the service's tests, the client's)."""
    return Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml")


@pytest.fixture(scope="module")
def free() -> Scenario:
    """The KAEROT in free space (a box out of reach)."""
    return Scenario.from_yaml(CONFIGS / "free_space.yaml")


@pytest.fixture
def address(tmp_path) -> str:
    """An ipc address in the test's own folder."""
    return f"ipc://{tmp_path / 'ik.ipc'}"
