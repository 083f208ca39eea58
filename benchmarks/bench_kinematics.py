"""Tool pose and Jacobian of the KAEROT: dampath (Pinocchio) against a plain numpy DH product.

Run with ``make bench``. Times are per call, in microseconds, measured in this one run.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import dampath  # noqa: E402
from dampath.robots.kaerot import dh_table_si  # noqa: E402
from timing import measure, report  # noqa: E402

COUNT = 20_000


def numpy_dh_pose(q: np.ndarray, table: np.ndarray) -> np.ndarray:
    """Baseline: tool pose by a product of 4x4 modified-DH matrices in numpy."""
    pose = np.eye(4)
    pose[2, 3] = q[0]
    for (alpha, a, d), theta in zip(table, q[1:], strict=True):
        ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
        link = np.array(
            [
                [ct, -st, 0, a],
                [st * ca, ct * ca, -sa, -sa * d],
                [st * sa, ct * sa, ca, ca * d],
                [0, 0, 0, 1],
            ]
        )
        pose = pose @ link
    tool = np.eye(4)
    tool[2, 3] = 0.25
    return pose @ tool


def main() -> None:
    robot = dampath.kaerot()
    rng = np.random.default_rng(0)
    qs = [robot.random_configuration(rng) for _ in range(COUNT)]
    table = dh_table_si()
    baseline = measure("numpy DH product (pose)", lambda i: numpy_dh_pose(qs[i], table), COUNT)
    timings = [
        baseline,
        measure("Robot.fk (pose)", lambda i: robot.fk(qs[i]), COUNT),
        measure("Robot.jacobian (6 x 8)", lambda i: robot.jacobian(qs[i]), COUNT),
    ]
    print(report(f"KAEROT kinematics, {COUNT} calls each, times in us", timings, baseline))


if __name__ == "__main__":
    main()
