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

#: Where each public name lives, grouped as the docs are (the solvers, the robot, the scene,
#: the protocols, a tick's results, the errors); every other name is importable from its
#: module (``dampath.task.pose_error``, ``dampath.scenario.Scenario``, ...). ``import
#: dampath`` loads none of them: each module is
#: imported at a name's first use (PEP 562), so that the ``dampath`` command can take
#: SIGINT and SIGTERM before the library loads (``dampath.launch``), and a program that
#: uses one part pays for that part.
EXPORTS = {
    # the solvers
    "VelocityIK": "dampath.qp",
    "WorkingSetIK": "dampath.working_set",
    "IKSolver": "dampath.solver",
    "IKConfig": "dampath.config",
    # the robot
    "Robot": "dampath.robots",
    "kaerot": "dampath.robots",
    "load_robot": "dampath.robots",
    # the scene
    "Scene": "dampath.scene",
    "Payload": "dampath.scene",
    "load_scene": "dampath.scenes",
    # the protocols and their built-ins
    "Limit": "dampath.limits",
    "Rows": "dampath.limits",
    "JointLimits": "dampath.limits",
    "VelocityLimits": "dampath.limits",
    "DistanceLimits": "dampath.limits",
    "Objective": "dampath.objective",
    "InverseManipulability": "dampath.objective",
    "PayloadPotential": "dampath.objective",
    # a tick and its results
    "TickState": "dampath.state",
    "TickProblem": "dampath.problem",
    "StepResult": "dampath.result",
    "StepStatus": "dampath.result",
    # the errors (the others: dampath.errors)
    "DampathError": "dampath.errors",
    "InputError": "dampath.errors",
    "ConfigError": "dampath.errors",
    "NumericalError": "dampath.errors",
    "ServiceError": "dampath.errors",
}

if TYPE_CHECKING:  # what a type checker and an editor see
    from dampath.client import Client
    from dampath.config import IKConfig
    from dampath.errors import ConfigError, DampathError, InputError, NumericalError, ServiceError
    from dampath.limits import DistanceLimits, JointLimits, Limit, Rows, VelocityLimits
    from dampath.objective import InverseManipulability, Objective, PayloadPotential
    from dampath.problem import TickProblem
    from dampath.qp import VelocityIK
    from dampath.result import StepResult, StepStatus
    from dampath.robots import Robot, kaerot, load_robot
    from dampath.scene import Payload, Scene
    from dampath.scenes import load_scene
    from dampath.solver import IKSolver
    from dampath.state import TickState
    from dampath.working_set import WorkingSetIK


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
    "ConfigError",
    "DampathError",
    "DistanceLimits",
    "IKConfig",
    "IKSolver",
    "InputError",
    "InverseManipulability",
    "JointLimits",
    "Limit",
    "NumericalError",
    "Objective",
    "Payload",
    "PayloadPotential",
    "Robot",
    "Rows",
    "Scene",
    "ServiceError",
    "StepResult",
    "StepStatus",
    "TickProblem",
    "TickState",
    "VelocityIK",
    "VelocityLimits",
    "WorkingSetIK",
    "__version__",
    "kaerot",
    "load_robot",
    "load_scene",
]
