"""dampath: constrained velocity inverse kinematics for redundant robot arms.

One control tick: a :class:`TickState` at q, objectives (H, grad H), the tool task and the
limits' named rows make a :class:`TickProblem`; :class:`VelocityIK` solves it as a QP and
:class:`WorkingSetIK` with the paper's working-set method; both return a
:class:`StepResult`. ``dampath.compare`` holds the tick and trajectory comparison of the
two. SI units throughout (m, rad, s).
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING

#: Where each public name lives. ``import dampath`` loads none of them: each module is
#: imported at a name's first use (PEP 562), so that the ``dampath`` command can take
#: SIGINT and SIGTERM before the library loads (``dampath.launch``), and a program that
#: uses one part pays for that part.
EXPORTS = {
    "IKConfig": "dampath.config",
    "DistanceEngine": "dampath.distances",
    "DistanceReport": "dampath.distances",
    "ConcurrencyError": "dampath.errors",
    "ConfigError": "dampath.errors",
    "DampathError": "dampath.errors",
    "InputError": "dampath.errors",
    "NumericalError": "dampath.errors",
    "RobotModelError": "dampath.errors",
    "ScenarioError": "dampath.errors",
    "ServiceError": "dampath.errors",
    "DistanceLimits": "dampath.limits",
    "JointLimits": "dampath.limits",
    "Limit": "dampath.limits",
    "Rows": "dampath.limits",
    "VelocityLimits": "dampath.limits",
    "InverseManipulability": "dampath.objective",
    "Objective": "dampath.objective",
    "PayloadPotential": "dampath.objective",
    "TickProblem": "dampath.problem",
    "VelocityIK": "dampath.qp",
    "StepResult": "dampath.result",
    "StepStatus": "dampath.result",
    "KaerotOptions": "dampath.robots",
    "Limits": "dampath.robots",
    "Robot": "dampath.robots",
    "UrdfRobot": "dampath.robots",
    "kaerot": "dampath.robots",
    "load_robot": "dampath.robots",
    "to_urdf": "dampath.robots",
    "Scenario": "dampath.scenario",
    "Part": "dampath.scene",
    "Payload": "dampath.scene",
    "Scene": "dampath.scene",
    "Solid": "dampath.scene",
    "load_scene": "dampath.scenes",
    "IKSolver": "dampath.solver",
    "TickState": "dampath.state",
    "PoseTask": "dampath.task",
    "pose_error": "dampath.task",
    "WorkingSetIK": "dampath.working_set",
    "WorkingSetResult": "dampath.working_set",
}

if TYPE_CHECKING:  # what a type checker and an editor see
    from dampath.client import Client
    from dampath.config import IKConfig
    from dampath.distances import DistanceEngine, DistanceReport
    from dampath.errors import (
        ConfigError,
        DampathError,
        InputError,
        NumericalError,
        RobotModelError,
        ScenarioError,
        ServiceError,
    )
    from dampath.limits import DistanceLimits, JointLimits, Limit, Rows, VelocityLimits
    from dampath.objective import InverseManipulability, Objective, PayloadPotential
    from dampath.problem import TickProblem
    from dampath.qp import VelocityIK
    from dampath.result import StepResult, StepStatus
    from dampath.robots import KaerotOptions, Limits, Robot, UrdfRobot, kaerot, load_robot, to_urdf
    from dampath.scenario import Scenario
    from dampath.scene import Part, Payload, Scene, Solid
    from dampath.solver import IKSolver
    from dampath.state import TickState
    from dampath.task import PoseTask, pose_error
    from dampath.working_set import WorkingSetIK, WorkingSetResult


def __getattr__(name: str) -> object:
    """A public name at its first use, from its module (:data:`EXPORTS`); ``dampath.Client``
    needs the service extra (pyzmq, msgpack)."""
    if name == "Client":
        try:
            from dampath.client import Client
        except ImportError as exc:
            raise ImportError(
                f"dampath.Client needs the service extra ({exc.name} is missing): "
                f"pip install 'dampath[service]'"
            ) from exc
        return Client
    if name in EXPORTS:
        value = getattr(importlib.import_module(EXPORTS[name]), name)
        globals()[name] = value  # the next use is a plain attribute
        return value
    raise AttributeError(f"module 'dampath' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *EXPORTS, "Client"})


try:
    __version__ = version("dampath")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

__all__ = [  # noqa: F822 -- Client is loaded on first use
    "Client",
    "ConcurrencyError",
    "ConfigError",
    "DampathError",
    "DistanceEngine",
    "DistanceLimits",
    "DistanceReport",
    "IKConfig",
    "IKSolver",
    "InputError",
    "InverseManipulability",
    "JointLimits",
    "KaerotOptions",
    "Limit",
    "Limits",
    "NumericalError",
    "Objective",
    "Part",
    "Payload",
    "PayloadPotential",
    "PoseTask",
    "Robot",
    "RobotModelError",
    "Rows",
    "Scenario",
    "ScenarioError",
    "ServiceError",
    "Scene",
    "Solid",
    "StepResult",
    "StepStatus",
    "TickProblem",
    "TickState",
    "UrdfRobot",
    "VelocityIK",
    "VelocityLimits",
    "WorkingSetIK",
    "WorkingSetResult",
    "__version__",
    "kaerot",
    "load_robot",
    "load_scene",
    "pose_error",
    "to_urdf",
]
