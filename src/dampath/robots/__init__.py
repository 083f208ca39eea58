"""Robot models: the KAEROT built from the paper's tables, and any robot from a URDF file."""

from pathlib import Path

from dampath.robots.kaerot import (
    KaerotOptions,
    from_kaerot_notation,
    kaerot,
    kaerot_notation_offsets,
    to_kaerot_notation,
)
from dampath.robots.robot import Limits, Robot
from dampath.robots.urdf import to_urdf

#: The KAEROT as a URDF file, generated from the same tables by ``dampath robot urdf kaerot``.
KAEROT_URDF = Path(__file__).with_name("kaerot.urdf")

__all__ = [
    "KAEROT_URDF",
    "KaerotOptions",
    "Limits",
    "Robot",
    "from_kaerot_notation",
    "kaerot",
    "kaerot_notation_offsets",
    "to_kaerot_notation",
    "to_urdf",
]
