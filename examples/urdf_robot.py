"""A robot from a URDF: the Franka Panda of example-robot-data at a table with a shelf.

Shows that nothing is KAEROT- or plant-specific: ``Robot.from_urdf`` loads the arm and its
collision meshes (its fingers locked: one of them mimics the other), the ``boxes`` scene
builder makes the table (``configs/table_shelf.yaml``), and the same ``VelocityIK`` keeps
every link 2 cm from it. The hand is sent 15 cm below the
table top, its target moving there at 0.4 m/s (a target is a pose near the tool, not a
far goal: one more than 0.5 m away is refused); the distance rows stop it at the safety
distance, and the task is relaxed.

Needs example-robot-data (in the ``dev`` extra). Run: ``python examples/urdf_robot.py``
"""

import importlib.metadata
from pathlib import Path

import numpy as np

import dampath

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

files = importlib.metadata.files("example-robot-data") or []
urdf = str(next(f for f in files if str(f).endswith("panda_description/urdf/panda.urdf")).locate())
packages = urdf.split("example-robot-data/robots")[0]  # where package:// meshes resolve

fingers = ["panda_finger_joint1", "panda_finger_joint2"]  # the gripper: locked half open
panda = dampath.Robot.from_urdf(
    urdf, tool_frame="panda_hand_tcp", package_dirs=[packages], locked_joints=fingers
)
scene = dampath.load_scene(CONFIGS / "table_shelf.yaml")
ik = dampath.VelocityIK(panda, scene)
print(f"{panda.name}: {panda.n} joints; {len(ik.engine.names)} monitored pairs")

q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
start = ik.fk(q)  # the hand's pose in the world frame
goal = start[:3, 3].copy()
goal[:] = [0.55, 0.0, scene.frame("table/top")[2, 3] - 0.15]  # under the table top
dt, speed = 1e-3, 0.4  # s, m/s
line = goal - start[:3, 3]
duration = float(np.linalg.norm(line)) / speed
target = start.copy()
for k in range(1500):
    s = min(1.0, k * dt / duration)  # the target moves along the line, then waits
    target[:3, 3] = start[:3, 3] + s * line
    twist = np.concatenate([line / duration if s < 1.0 else np.zeros(3), np.zeros(3)])
    result = ik.step(q, twist, dt, target=target)
    q = q + dt * result.qdot

pair, distance = ik.distances(q).minimum()
print(f"after 1.5 s: hand at {np.round(ik.fk(q)[:3, 3], 3)} m, status {result.status}")
print(f"nearest pair {pair} at {distance * 1e3:.1f} mm (safety distance 20 mm)")
print(f"active rows: {', '.join(result.active_names)}")
