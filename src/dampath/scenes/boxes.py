"""A room of named boxes (a floor, a table, a shelf...), as a scene builder
(``builder: boxes``). The trivial builder: it shows that the core knows no plant.

Each box is a part of one solid; each has a frame at its centre and one at the centre of its
top face (``table/top``), z along the box's own z; ``frames`` names more (a slot's axis, a
seat), each at ``xyz`` (m) turned by ``rpy`` (rad). The tool may go anywhere inside the
``workspace`` (an axis-aligned region, m) that is not inside a box.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
import pydantic

from dampath.config import Angles3, Model, Vector3
from dampath.scene import BoxConfig, Part, Payload, box, pose_from_xyz_rpy


class WorkspaceConfig(Model):
    """The region where the tool may go: corners ``low`` < ``high`` (m, world, |x| <=
    1000)."""

    low: Vector3
    high: Vector3

    @pydantic.model_validator(mode="after")
    def _ordered(self) -> WorkspaceConfig:
        if not all(a < b for a, b in zip(self.low, self.high, strict=True)):
            raise ValueError(f"low {list(self.low)} must be below high {list(self.high)}")
        return self


class FrameConfig(Model):
    """A named frame at ``xyz`` (m, world) turned by ``rpy`` (rad)."""

    xyz: Vector3
    rpy: Angles3 = (0.0, 0.0, 0.0)


class Boxes(Model):
    """Named boxes (at least one), the workspace and named ``frames``."""

    boxes: Annotated[dict[str, BoxConfig], pydantic.Field(min_length=1)]
    workspace: WorkspaceConfig
    frames_: dict[str, FrameConfig] = pydantic.Field(default={}, alias="frames")

    @pydantic.model_validator(mode="after")
    def _frames_apart(self) -> Boxes:
        taken = {n for name in self.boxes for n in (name, f"{name}/top")} | {"world"}
        clash = sorted(taken & set(self.frames_))
        if clash:
            raise ValueError(f"frames: {clash[0]!r} is already a box's frame (or the world)")
        return self

    def parts(self, payload: Payload | None) -> tuple[Part, ...]:
        return tuple(
            Part(name, (box(-0.5 * np.array(b.size), 0.5 * np.array(b.size), b.pose()),))
            for name, b in self.boxes.items()
        )

    def solid_count(self) -> int:
        """One solid per box."""
        return len(self.boxes)

    def frames(self) -> dict[str, np.ndarray]:
        frames = {}
        for name, b in self.boxes.items():
            top = b.pose()
            top[:3, 3] += top[:3, 2] * 0.5 * b.size[2]
            frames |= {name: b.pose(), f"{name}/top": top}
        return frames | {n: pose_from_xyz_rpy(f.xyz, f.rpy) for n, f in self.frames_.items()}

    def inside(self, point: np.ndarray) -> bool:
        low, high = np.array(self.workspace.low), np.array(self.workspace.high)
        if not (np.all(point > low) and np.all(point < high)):
            return False
        for b in self.boxes.values():
            pose = b.pose()
            local = pose[:3, :3].T @ (point - pose[:3, 3])
            if np.all(np.abs(local) <= 0.5 * np.array(b.size)):
                return False
        return True
