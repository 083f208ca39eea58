"""A 1 kHz control loop on the KAEROT in free space: the tool draws a 10 cm circle.

Shows the per-tick call a controller makes: ``ik.step(q, xdot_d, dt, target)`` with the
path's twist as feedforward and its pose as feedback, then q integrated with the answer.
Joint limits (ids 1..16 of eq. 16) are the only rows; the redundancy (n - m = 2) minimises
the paper's H. Prints the tracking error and which limits were touched.

Run: ``python examples/free_space_loop.py``
"""

import numpy as np

import dampath
from dampath.task import pose_error

robot = dampath.kaerot()
ik = dampath.VelocityIK(robot)  # no scene: the world is the robot's base frame
q = robot.neutral()
centre = ik.fk(q)  # the tool's pose in the world frame, the frame of targets
dt, radius, period = 1e-3, 0.10, 2.0  # s, m, s

worst, touched = 0.0, set()
for k in range(int(period / dt)):
    t = k * dt
    phase = 2 * np.pi * t / period
    target = centre.copy()
    target[:3, 3] += radius * np.array([np.cos(phase) - 1.0, np.sin(phase), 0.0])
    speed = 2 * np.pi * radius / period
    xdot = np.array([-speed * np.sin(phase), speed * np.cos(phase), 0.0, 0.0, 0.0, 0.0])
    result = ik.step(q, xdot, dt, target=target)
    q = q + dt * result.qdot
    touched |= set(result.active_names)
    worst = max(worst, float(np.linalg.norm(pose_error(ik.fk(q), target)[:3])))

print(f"{k + 1} ticks at {1 / dt:.0f} Hz; worst tool position error {worst * 1e3:.3f} mm")
print(f"rows active at some tick: {sorted(touched) or 'none'}")
print(f"last tick: status {result.status}, {1e6 * result.timings['total']:.0f} us")
