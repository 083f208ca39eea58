"""Scene builders and the loading of scene files.

A scene file (YAML, SI units) says where the robot stands, what it carries, and which
builder makes the obstacles from its ``geometry`` section::

    builder: channel_head        # a name in BUILDERS
    robot: {base_xyz: [...], base_rpy: [...], home: [...]}
    payload: dam_segment.yaml    # optional; a mapping or a file next to this one
    geometry: {...}              # the builder's own fields

A builder is a configuration model (validated from ``geometry``) with three methods:
``parts(payload) -> tuple[Part, ...]``, ``frames() -> dict[str, 4x4]`` and
``inside(point) -> bool``; optionally ``view() -> (eye, target, translucent parts)``,
where pictures look from (:mod:`dampath.recording`), and ``solid_count() -> int``, how many
convex solids ``parts`` would make, computed without making them. :func:`register_builder`
adds one.

A scene holds at most ``max_solids`` convex solids (a top-level field of the scene file,
default ``MAX_SOLIDS``): the distance engine's build grows with the cube of the count
(docs/scene.md, "Scene size"). The count is checked before the parts are built when the
builder gives ``solid_count``, and once they are built in any case.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Annotated, Any, Protocol

import numpy as np
import pydantic

from dampath.config import Model, as_path, read_yaml, validate
from dampath.errors import ConfigError
from dampath.scene import (
    MountConfig,
    Part,
    Payload,
    PayloadConfig,
    PlacementConfig,
    Scene,
    pose_from_xyz_rpy,
)
from dampath.scenes.boxes import Boxes
from dampath.scenes.channel_head import ChannelHead


class SceneBuilder(Protocol):
    """What a builder gives a scene (all in the world frame, m)."""

    def parts(self, payload: Payload | None) -> tuple[Part, ...]: ...

    def frames(self) -> dict[str, np.ndarray]: ...

    def inside(self, point: np.ndarray) -> bool: ...


#: The default budget of a scene's convex solids, and the most a scene file may raise it to.
MAX_SOLIDS = 2000
MAX_SOLIDS_LIMIT = 100_000

#: Builder name -> configuration model.
BUILDERS: dict[str, type[Model]] = {"channel_head": ChannelHead, "boxes": Boxes}


def register_builder(name: str, model: type[Model]) -> None:
    """Make ``builder: name`` in scene files use ``model`` (a :class:`SceneBuilder`)."""
    BUILDERS[name] = model


class SceneFile(Model):
    """The generic part of a scene file; ``geometry`` is validated by the builder."""

    builder: str
    robot: PlacementConfig
    payload: PayloadConfig | None = None
    geometry: dict[str, Any] = {}
    max_solids: Annotated[int, pydantic.Field(ge=1, le=MAX_SOLIDS_LIMIT)] = MAX_SOLIDS


def check_budget(count: int, budget: int, path: Path) -> None:
    """A scene of ``count`` convex solids must keep to its ``budget`` (``max_solids``)."""
    if count > budget:
        raise ConfigError(
            f"{path}: the scene would have {count} convex solids, more than max_solids "
            f"{budget}: raise max_solids in the scene file, or tile it coarser (the distance "
            f"engine's build grows with the cube of the count, docs/scene.md)"
        )


def load_scene(path: str | Path, data: dict | None = None) -> Scene:
    """The scene of a YAML file (or ``data``, that file's content changed: its errors name
    the file), validated; errors are one :class:`ConfigError` line."""
    path = as_path(path)
    data = read_yaml(path) if data is None else copy.deepcopy(data)
    if isinstance(data.get("payload"), str):
        data["payload"] = read_yaml(path.parent / data["payload"])
    spec = validate(SceneFile, data, str(path))
    if spec.builder not in BUILDERS:
        known = ", ".join(BUILDERS)
        raise ConfigError(
            f"{path}: field 'builder': unknown scene builder {spec.builder!r} (known: {known})"
        )
    builder: Any = validate(BUILDERS[spec.builder], spec.geometry, str(path), "geometry")
    payload = spec.payload.to_payload() if spec.payload is not None else None
    if hasattr(builder, "solid_count"):
        check_budget(builder.solid_count(), spec.max_solids, path)
    try:
        parts = builder.parts(payload)
    except ValueError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    placement = spec.robot
    base_pose = pose_from_xyz_rpy(placement.base_xyz, placement.base_rpy)
    if placement.mount is not None:
        parts = (*parts, placement.mount.part(base_pose))
    check_budget(sum(len(part.solids) for part in parts), spec.max_solids, path)
    return Scene(
        parts=parts,
        base_pose=base_pose,
        frames=builder.frames(),
        payload=payload,
        home_q=None if placement.home is None else np.array(placement.home),
        free_space=builder.inside,
        builder=builder,
        **_anchor(placement.mount, base_pose),
    )


def _anchor(mount: MountConfig | None, base_pose: np.ndarray) -> dict:
    """The scene's ``anchor`` (world) and ``anchor_moment`` from the mount's, if given."""
    if mount is None or mount.anchor is None:
        return {}
    point = base_pose[:3, :3] @ np.array(mount.anchor) + base_pose[:3, 3]
    return {"anchor": point, "anchor_moment": mount.anchor_moment}


__all__ = [
    "BUILDERS",
    "MAX_SOLIDS",
    "Boxes",
    "ChannelHead",
    "SceneBuilder",
    "load_scene",
    "register_builder",
]
