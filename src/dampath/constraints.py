"""Inequality constraints as rows ``G qdot <= h`` of the per-tick problem, with the paper's ids.

Every position constraint is written as in the paper, ``R_i(q) <= 0``, and held on the
*predicted* next pose with a gain gamma in (0, 1]:

    R_i(q) + dt grad R_i^T qdot <= (1 - gamma) R_i(q)
    <=>  grad R_i^T qdot <= -gamma R_i(q) / dt            (row g_i = grad R_i, h_i)

so rows are in velocity units (rad/s, m/s) and a tick closes at most the fraction gamma of
the gap to a boundary. Ids:

- ``1 .. 2n``: joint limits of eq. (16); joint number i owns ``2i-1`` (``theta_min - theta``)
  and ``2i`` (``theta - theta_max``);
- ``2n + 1 + k``: the distance damper of collision pair k of the distance engine (a body and
  one solid, or the payload and a link; named ``link3/bowl.123``), ``R = d_s - d``,
  grad R = -dd/dq, for every contact of the tick's distance report;
- after those, ``2n + C + 2i - 1`` and ``2n + C + 2i`` (C collision pairs) for the velocity
  limits of joint number i, ``-qdot <= v`` and ``qdot <= v`` (only when configured).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dampath.distances import DistanceReport
from dampath.robots.robot import Robot


@dataclass(frozen=True)
class Rows:
    """Rows ``G qdot <= h``: ``ids`` (k,) ascending, ``names`` (k,), ``G`` (k, n), ``h`` (k,).

    ``family`` (k,) groups rows of one physical constraint: the two limits of a joint
    (family = joint number), the contacts of one monitored pair (``n + 1 + pair``), the
    velocity limits of a joint (after those). The working-set method exchanges within a
    family.
    """

    ids: np.ndarray
    names: tuple[str, ...]
    G: np.ndarray
    h: np.ndarray
    family: np.ndarray

    @staticmethod
    def stack(parts: list[Rows], n: int) -> Rows:
        """All rows of ``parts``, in order."""
        parts = [p for p in parts if p.ids.size]
        if not parts:
            empty = np.zeros(0, dtype=int)
            return Rows(empty, (), np.zeros((0, n)), np.zeros(0), empty)
        return Rows(
            np.concatenate([p.ids for p in parts]),
            tuple(name for p in parts for name in p.names),
            np.vstack([p.G for p in parts]),
            np.concatenate([p.h for p in parts]),
            np.concatenate([p.family for p in parts]),
        )


def _number_order(robot: Robot) -> np.ndarray:
    """Configuration indices sorted by the paper's joint number."""
    return np.argsort(robot.joint_numbers)


class JointLimits:
    """Eq. (16) for every joint, ids ``2i-1`` (lower) and ``2i`` (upper), i the joint number."""

    def __init__(self, robot: Robot, gain: float) -> None:
        self.gain = gain
        order = _number_order(robot)
        n = robot.n
        self.index = np.repeat(order, 2)  # configuration index of each row, in id order
        self.sign = np.tile([-1.0, 1.0], n)  # R = lo - q (grad -1), R = q - hi (grad +1)
        self.bound = np.ravel(np.column_stack([robot.limits.lower, robot.limits.upper])[order])
        self.ids = np.arange(1, 2 * n + 1)
        self.names = tuple(
            f"{robot.joint_names[k]}/{side}" for k in order for side in ("min", "max")
        )
        self.G = np.zeros((2 * n, n))
        self.G[np.arange(2 * n), self.index] = self.sign
        self.family = np.repeat(robot.joint_numbers[order], 2)

    def values(self, q: np.ndarray) -> np.ndarray:
        """R_i(q) in id order (rad or m; <= 0 inside the limits)."""
        return self.sign * (q[self.index] - self.bound)

    def rows(self, q: np.ndarray, dt: float) -> Rows:
        return Rows(self.ids, self.names, self.G, -self.gain * self.values(q) / dt, self.family)


class DistanceDampers:
    """``R = d_s - d <= 0`` for every contact of a distance report (``names`` per collision
    pair of the engine, ids from ``first_id``)."""

    def __init__(
        self, names: tuple[str, ...], first_id: int, first_family: int, safety: float, gain: float
    ) -> None:
        self.names = names
        self.first_id = first_id
        self.first_family = first_family
        self.safety = safety
        self.gain = gain

    def rows(self, report: DistanceReport, dt: float) -> Rows:
        pairs = report.contact_pair
        values = self.safety - report.contact_distance
        return Rows(
            self.first_id + pairs,
            tuple(self.names[k] for k in pairs),
            -report.rows,
            -self.gain * values / dt,
            self.first_family + report.contact_group,
        )


class VelocityLimits:
    """``|qdot| <= v`` per joint (rad/s or m/s), two rows per joint, ids from ``first_id``."""

    def __init__(
        self, robot: Robot, velocity: np.ndarray, first_id: int, first_family: int
    ) -> None:
        order = _number_order(robot)
        n = robot.n
        self.ids = first_id + np.arange(2 * n)
        self.names = tuple(f"{robot.joint_names[k]}/{s}" for k in order for s in ("-v", "+v"))
        self.G = np.zeros((2 * n, n))
        self.G[np.arange(2 * n), np.repeat(order, 2)] = np.tile([-1.0, 1.0], n)
        self.h = np.repeat(np.asarray(velocity, dtype=float)[order], 2)
        self.family = first_family + np.repeat(robot.joint_numbers[order], 2)

    def rows(self) -> Rows:
        return Rows(self.ids, self.names, self.G, self.h, self.family)
