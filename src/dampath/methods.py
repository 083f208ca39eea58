"""The two methods by name (``qp``: :class:`~dampath.qp.VelocityIK`, ``working-set``:
:class:`~dampath.working_set.WorkingSetIK`), and the one way to make a solver of either
from a robot, a scene and an :class:`~dampath.config.IKConfig`."""

from __future__ import annotations

import hashlib
import json
from typing import Literal

from dampath.config import IKConfig
from dampath.errors import ConfigError
from dampath.qp import VelocityIK
from dampath.robots.robot import Robot
from dampath.scene import Scene
from dampath.solver import IKSolver
from dampath.working_set import WorkingSetIK

Method = Literal["qp", "working-set"]
METHODS: dict[str, type[IKSolver]] = {"qp": VelocityIK, "working-set": WorkingSetIK}


def make(
    robot: Robot, scene: Scene | None, config: IKConfig, method: str, backend: str | None = None
) -> IKSolver:
    """The solver of ``method`` for ``robot`` in ``scene`` with ``config``, its QP backend
    ``backend`` when given (else the config's), or ConfigError naming the method."""
    if method not in METHODS:
        raise ConfigError(f"method {method!r} is not one of {', '.join(METHODS)}")
    if backend is not None:
        solver = config.solver.model_copy(update={"name": backend})
        config = IKConfig.model_validate({**config.model_dump(), "solver": solver.model_dump()})
    return METHODS[method](robot, scene, config)


def fingerprint(robot: Robot, scene: Scene, config: IKConfig) -> str:
    """A fingerprint of what a tick depends on: the robot (name and limits), the scene's
    geometry and the IK settings; equal for a server and a client of the same ones."""
    text = json.dumps(
        [
            robot.name,
            robot.limits.lower.tolist(),
            robot.limits.upper.tolist(),
            scene.digest(),
            config.model_dump(mode="json"),
        ]
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]
