"""Robot models: the KAEROT built from the paper's tables, and any robot from a URDF file."""

from __future__ import annotations

from pathlib import Path

from dampath.config import Model
from dampath.errors import RobotModelError
from dampath.robots.kaerot import (
    KaerotOptions,
    from_kaerot_notation,
    kaerot,
    kaerot_notation_offsets,
    to_kaerot_notation,
)
from dampath.robots.robot import JointBounds, Robot
from dampath.robots.urdf import to_urdf

#: The KAEROT as a URDF file, generated from the same tables by ``dampath robot urdf kaerot``.
KAEROT_URDF = Path(__file__).with_name("kaerot.urdf")

#: Robots known by name.
BUILTIN_ROBOTS = {"kaerot": kaerot}


class UrdfRobot(Model):
    """A robot from a URDF file: ``urdf`` its path (relative to the file that names it),
    ``tool_frame`` the task's frame, ``package_dirs`` for ``package://`` meshes,
    ``cylinders_as_capsules`` and ``locked_joints`` (see :meth:`Robot.from_urdf`)."""

    urdf: str
    tool_frame: str
    package_dirs: tuple[str, ...] = ()
    cylinders_as_capsules: bool = False
    locked_joints: tuple[str, ...] = ()


def load_robot(spec: str | UrdfRobot, base: Path = Path()) -> Robot:
    """A built-in robot by name, or a :class:`UrdfRobot` (paths relative to ``base``)."""
    if isinstance(spec, UrdfRobot):
        return Robot.from_urdf(
            base / spec.urdf,
            tool_frame=spec.tool_frame,
            package_dirs=[base / d for d in spec.package_dirs],
            cylinders_as_capsules=spec.cylinders_as_capsules,
            locked_joints=spec.locked_joints,
        )
    if spec in BUILTIN_ROBOTS:
        return BUILTIN_ROBOTS[spec]()
    names = ", ".join(BUILTIN_ROBOTS)
    raise RobotModelError(f"robot {spec!r} is neither a built-in robot ({names}) nor a .urdf file")


__all__ = [
    "BUILTIN_ROBOTS",
    "KAEROT_URDF",
    "KaerotOptions",
    "JointBounds",
    "Robot",
    "UrdfRobot",
    "from_kaerot_notation",
    "kaerot",
    "kaerot_notation_offsets",
    "load_robot",
    "to_kaerot_notation",
    "to_urdf",
]
