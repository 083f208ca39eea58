"""dampath: constrained velocity inverse kinematics for redundant robot arms.

``dampath.compare`` holds the tick and trajectory comparison of the two methods.

SI units throughout (m, rad, s). The public API is re-exported here.
"""

from importlib.metadata import PackageNotFoundError, version

from dampath.config import IKConfig
from dampath.distances import DistanceEngine, DistanceReport
from dampath.errors import ConfigError, DampathError, InputError, RobotModelError
from dampath.qp import VelocityIK
from dampath.result import StepResult, StepStatus
from dampath.robots import KaerotOptions, Limits, Robot, kaerot, to_urdf
from dampath.scenario import Scenario
from dampath.scene import Scene
from dampath.working_set import WorkingSetIK, WorkingSetResult

try:
    __version__ = version("dampath")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

__all__ = [
    "ConfigError",
    "DampathError",
    "DistanceEngine",
    "DistanceReport",
    "IKConfig",
    "InputError",
    "KaerotOptions",
    "Limits",
    "Robot",
    "RobotModelError",
    "Scenario",
    "Scene",
    "StepResult",
    "StepStatus",
    "VelocityIK",
    "WorkingSetIK",
    "WorkingSetResult",
    "__version__",
    "kaerot",
    "to_urdf",
]
