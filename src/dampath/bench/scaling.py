"""The scaling studies: the QP tick against the number of collision pairs (the channel
head's facet tolerance) and against the number of joints (serial chains in a room of
boxes), and their figures."""

from __future__ import annotations

import dataclasses
import tempfile
import time
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import yaml

from dampath.bench.states import State
from dampath.qp import VelocityIK
from dampath.robots.robot import Robot
from dampath.scenario import Scenario, make_solver
from dampath.scenes import load_scene


def serial_chain(dofs: int, length: float = 1.4, radius: float = 0.03) -> Robot:
    """A synthetic arm of ``dofs`` revolute joints (axes alternating z and y), links of
    ``length / dofs`` along z with capsules of ``radius`` (m), a tool at its tip."""
    model, geometry = pin.Model(), pin.GeometryModel()
    link = length / dofs
    parent = 0
    for k in range(dofs):
        joint = pin.JointModelRZ() if k % 2 == 0 else pin.JointModelRY()
        offset = pin.SE3(np.eye(3), np.array([0.0, 0.0, link if k else 0.0]))
        parent = model.addJoint(
            parent,
            joint,
            offset,
            f"j{k + 1}",
            np.ones(1),
            np.ones(1),
            np.array([-2.5]),
            np.array([2.5]),
        )
        model.addJointFrame(parent)
        body = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5 * link]))
        geometry.addGeometryObject(
            pin.GeometryObject(f"link{k + 1}", parent, 0, body, coal.Capsule(radius, link))
        )
    model.addFrame(
        pin.Frame(
            "tool",
            parent,
            0,
            pin.SE3(np.eye(3), np.array([0.0, 0.0, link])),
            pin.FrameType.OP_FRAME,
        )
    )
    return Robot(model, geometry, "tool", name=f"chain{dofs}")


def scaling_joints(dofs: list[int], ticks: int) -> list[dict]:
    """The QP tick (median, us) of serial chains in a room of boxes, the tool on a circle."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "room.yaml"
        path.write_text(yaml.safe_dump(ROOM))
        scene = load_scene(path)
    out = []
    for n in dofs:
        robot = serial_chain(n)
        ik = VelocityIK(robot, scene)
        q = np.where(np.arange(n) % 2 == 1, -1.2 / (n // 2), 0.0)  # leaning away, to -x
        centre = ik.fk(q)
        times = []
        for k in range(ticks):
            phase = 2 * np.pi * k / ticks
            target = centre.copy()
            target[:3, 3] += 0.05 * np.array([np.cos(phase) - 1.0, np.sin(phase), 0.0])
            start = time.perf_counter()
            result = ik.step(q, np.zeros(6), 1e-3, target=target)
            times.append(1e6 * (time.perf_counter() - start))
            q = q + 1e-3 * result.qdot
        out.append(
            {
                "dofs": n,
                "pairs": len(ik.engine.pairs.group),
                "median_us": float(np.median(times)),
                "p99_us": float(np.percentile(times, 99)),
            }
        )
    return out


#: The room of the joint-scaling study: a floor, a pillar and a shelf beside a 1.4 m arm.
ROOM = {
    "builder": "boxes",
    "robot": {"base_xyz": [0.0, 0.0, 0.1]},
    "geometry": {
        "workspace": {"low": [-2.0, -2.0, 0.0], "high": [2.0, 2.0, 2.5]},
        "boxes": {
            "floor": {"size": [4.0, 4.0, 0.1], "xyz": [0.0, 0.0, -0.05]},
            "pillar": {"size": [0.2, 0.2, 1.6], "xyz": [0.5, 0.0, 0.8]},
            "shelf": {"size": [0.6, 0.6, 0.05], "xyz": [-0.5, 0.5, 1.0]},
        },
    },
}


def scaling_pairs(scenario: Scenario, tolerances: list[float], states: list[State]) -> list[dict]:
    """The QP tick (median, us) on the same states with the channel head tiled at each of
    ``tolerances`` (m)."""
    source = scenario.source.parent / scenario.config.scene
    data = yaml.safe_load(source.read_text())
    out = []
    with tempfile.TemporaryDirectory() as folder:
        for tolerance in tolerances:
            data["geometry"]["facet_tolerance"] = tolerance
            path = Path(folder) / source.name
            path.write_text(yaml.safe_dump(data))
            if isinstance(data.get("payload"), str):  # the payload file beside the scene
                (Path(folder) / data["payload"]).write_text(
                    (source.parent / data["payload"]).read_text()
                )
            scaled = dataclasses.replace(scenario, scene=load_scene(path))
            ik = make_solver(scaled, "qp")
            times = []
            for state in states:
                start = time.perf_counter()
                ik.step(state[0], state[1], scenario.dt, target=state[2])
                times.append(1e6 * (time.perf_counter() - start))
            warm = min(50, len(times) // 2)  # the first ticks fill the caches
            out.append(
                {
                    "facet_tolerance": tolerance,
                    "solids": len(ik.engine.solids),
                    "pairs": len(ik.engine.pairs.group),
                    "median_us": float(np.median(times[warm:])),
                    "p99_us": float(np.percentile(times[warm:], 99)),
                }
            )
    return out


def plot_scaling(result: dict, out: Path) -> list[Path]:
    """The two scaling plots (PNG), when matplotlib is installed."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    written = []
    for key, x, label in (
        ("pairs", "pairs", "collision pairs (facet tolerance)"),
        ("joints", "dofs", "joints (serial chains, room of boxes)"),
    ):
        points = result["scaling"][key]
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot([p[x] for p in points], [p["median_us"] for p in points], "o-", label="median")
        ax.plot([p[x] for p in points], [p["p99_us"] for p in points], "s--", label="p99")
        ax.set_xlabel(label)
        ax.set_ylabel("QP tick (us)")
        ax.set_ylim(bottom=0)
        ax.legend()
        ax.set_title(f"dampath QP tick against {label.split(' (')[0]}")
        fig.tight_layout()
        path = out / f"scaling_{key}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written
