"""Kinematic screening: the configurations that put the tool on a pose, from many seeds, and
their clearance in the plant; what a planner tries before it runs a stage tick by tick.

Each seed converges by the tick itself (the QP method, its joint limits and the held
payload's rows kept, the plant's parts left out, so that a seed inside an obstacle still
moves; or, ``avoid``, with the whole scene, from a seed clear of it, the dampers keeping it
clear): the target steps from the tool towards the pose by at most ``reach`` (m) and
``turn`` (rad) a step (the task refuses a target far from the tool), the tick's answer
integrated over ``dt`` (s). A seed has converged when the tool is within ``tolerance`` (m,
rad) of the pose; a tick whose task is relaxed still moves towards it (a step beyond the
velocity limits, a joint at its limit), one the method gives up on ends the seed.
Configurations less than ``distinct`` (rad or m, on every joint) from one already found
are the same solution. Each is then measured in the whole scene: its clearance (m, the
smallest signed distance of any monitored pair; beyond the detection distance, a lower
bound) and that pair's name.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from dampath import kernels
from dampath.config import IKConfig
from dampath.methods import METHODS
from dampath.result import StepStatus
from dampath.robots.robot import Robot
from dampath.scene import Scene
from dampath.solver import IKSolver

#: The ticks that move towards the target: solved, or the task relaxed (a target too far
#: for the velocity limits in one tick, a joint at its limit) or a return into the limits.
MOVING = (StepStatus.SOLVED, StepStatus.TASK_RELAXED, StepStatus.RECOVERING)


@dataclass(frozen=True)
class Reached:
    """A configuration ``q`` (n,) that puts the tool on the pose, its ``clearance`` (m) in
    the scene and the ``nearest`` monitored pair (``body/part``)."""

    q: np.ndarray
    clearance: float
    nearest: str


def reach_pose(
    robot: Robot,
    scene: Scene,
    ik: IKConfig,
    pose: np.ndarray,
    seeds: Iterable[np.ndarray],
    *,
    dt: float = 0.05,
    steps: int = 400,
    reach: float = 0.05,
    turn: float = 0.2,
    tolerance: tuple[float, float] = (1e-4, 1e-3),
    distinct: float = 0.05,
    avoid: bool = False,
    via: tuple[np.ndarray, ...] = (),
    accept: tuple[float, float] | None = None,
) -> list[Reached]:
    """The distinct configurations the ``seeds`` (each (n,)) converge to on ``pose`` (4x4,
    world), the clearest first. With ``avoid``, each seed converges in the whole scene
    (the tick's dampers keep it clear on the way) and a seed nearer than d_s is skipped.
    Each seed visits the ``via`` poses (4x4, world) first, in order. With ``accept`` (m,
    rad), a seed that ends its steps within it of ``pose`` (held off by a joint limit or
    a damper) counts too: its tool is then near the pose, not on it."""
    whole = METHODS["qp"](robot, scene, ik)
    free = whole if avoid else METHODS["qp"](robot, dataclasses.replace(scene, parts=()), ik)
    lower, upper = robot.limits.lower, robot.limits.upper
    least = ik.distances.safety_distance
    found: list[Reached] = []
    for seed in seeds:
        start = np.clip(np.asarray(seed, dtype=float), lower, upper)
        if avoid and whole.distances(start).distance.min() < least:
            continue
        q: np.ndarray | None = start
        for target in (*via, pose):
            if q is not None:
                last = target is pose and accept is not None
                q = converge(
                    free, target, q, dt, steps, reach, turn, tolerance, accept if last else None
                )
        if q is None or any(np.abs(q - r.q).max() < distinct for r in found):
            continue
        report = whole.distances(q)
        k = int(np.argmin(report.distance))
        found.append(Reached(q, float(report.distance[k]), report.names[k]))
    return sorted(found, key=lambda r: -r.clearance)


#: Steps without progress after which a seed is held off its pose (:func:`converge`).
STALL = 50


def _stalled(least: list[tuple[float, float]], tolerance: tuple[float, float]) -> bool:
    """Whether in the last ``STALL`` steps of ``least`` (the least errors so far) neither
    error has fallen by its ``tolerance``."""
    if len(least) <= STALL:
        return False
    (p0, a0), (p1, a1) = least[-1 - STALL], least[-1]
    return p0 - p1 < tolerance[0] and a0 - a1 < tolerance[1]


def converge(
    solver: IKSolver,
    pose: np.ndarray,
    q: np.ndarray,
    dt: float,
    steps: int,
    reach: float,
    turn: float,
    tolerance: tuple[float, float],
    accept: tuple[float, float] | None = None,
) -> np.ndarray | None:
    """``q`` moved by ``solver``'s ticks until the tool is on ``pose``, or None when it is
    not within ``steps`` (a tick the method gives up on ends it); with ``accept`` (m, rad),
    ``q`` after the last step when the tool is within it of the pose. A seed held off the
    pose stops early: when in ``STALL`` steps neither its least position error nor its
    least angle error has fallen by ``tolerance`` (held by a limit or a damper; in the
    screening, 95 % of the steps were such seeds' until their last step)."""
    still = np.zeros(6)
    least: list[tuple[float, float]] = []  # the least errors so far, per step (m, rad)
    for step in range(steps + 1):
        here = solver.fk(q)
        error = kernels.pose_error(here, pose)
        position, angle = float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))
        if position <= tolerance[0] and angle <= tolerance[1]:
            return q
        best = (
            (position, angle)
            if not least
            else (min(least[-1][0], position), min(least[-1][1], angle))
        )
        least.append(best)
        if step == steps or _stalled(least, tolerance):
            break
        share = min(1.0, reach / max(position, 1e-12), turn / max(angle, 1e-12))
        target = np.eye(4)
        target[:3, 3] = here[:3, 3] + share * error[:3]
        target[:3, :3] = pin.exp3(share * error[3:]) @ here[:3, :3]
        result = solver.step(q, still, dt, target)
        if result.status not in MOVING:
            return None
        q = q + dt * result.qdot
    if accept is not None and position <= accept[0] and angle <= accept[1]:
        return q
    return None
