"""One tick of the KAEROT in the steam generator's channel head, its rows by name.

Loads the scene (``configs/channel_head.yaml``: bowl, tube sheet, divider plate, manway,
nozzle and its ring, the dam segment carried at the tool) and asks for one 1 kHz tick at the
scene's home pose, the tool pushed 5 cm/s towards the tube sheet. Prints every active row
with its id and multiplier, the nearest monitored pairs and the time of each phase.

Run: ``python examples/channel_head_tick.py``
"""

from pathlib import Path

import numpy as np

import dampath

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

robot = dampath.kaerot()
scene = dampath.load_scene(CONFIGS / "channel_head.yaml")
ik = dampath.VelocityIK(robot, scene, dampath.IKConfig.from_yaml(CONFIGS / "ik.yaml"))

q = scene.home(robot.n)
up = np.array([0.0, 0.0, 0.05, 0.0, 0.0, 0.0])  # m/s, world z: towards the tube sheet
result = ik.step(q, up, 1e-3, target=ik.fk(q))  # a target is in the world frame

print(f"status {result.status}, |J qdot - b| = {result.task_residual:.2e}")
print("active rows (id, name, multiplier z >= 0):")
for row_id, name, z in zip(result.active, result.active_names, result.multipliers, strict=True):
    print(f"  {row_id:4d}  {name:<28} {z:.4g}")
report = result.problem.distances
nearest = np.argsort(report.distance)[:3]
print(
    "nearest monitored pairs (m):",
    ", ".join(f"{report.names[k]} {report.distance[k]:.4f}" for k in nearest),
)
print("phases (us):", {k: round(1e6 * v) for k, v in result.timings.items()})
