"""A small synthetic plant of boxes (builder ``boxes``): the Westinghouse preset's robot and
mount, its manway as a square slot through a wall, the plate passing only lengthwise, and
its nozzle as a square pocket with a ledge to seat on and a cap, all derived from the
preset's frames; no bowl. The planner knows no more of it than its boxes and two named
frames, so a plan in it shows the planner does not lean on the channel head.

Each wall of the slot and the pocket is a slab whose inner face lies at a known offset
from the axis: the independent clearance of a point is then a closed form
(``slot_margin``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from conftest import CONFIGS
from dampath.scenes import load_scene

PRESET = CONFIGS / "plants" / "westinghouse_51.yaml"
SLOT = 0.406  #: m, the slot's square side (the preset's manway bore)
SLOT_LENGTH = 0.35  #: m, the wall's thickness along the axis (the manway's length)
POCKET = 0.80  #: m, the pocket's square side (the 0.787 m bore's dam fits inside)
LEDGE = (0.33, 0.02, 0.025)  #: m: the ledge's face depth, thickness, width (the ring's)
POCKET_LENGTH = 0.70  #: m, mouth to cap (the nozzle's length)
WALL = 0.10  #: m, each slab's thickness


def _slabs(frame: np.ndarray, side: float, z0: float, z1: float, name: str) -> dict:
    """Four slabs around ``frame``'s z axis (4x4, world) from ``z0`` to ``z1`` (m), their
    inner faces ``side / 2`` from the axis: a square tube, as boxes (world xyz, rpy)."""
    boxes = {}
    half, length = side / 2, z1 - z0
    for k, (ux, uy) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1))):
        centre = np.array([ux, uy, 0.0]) * (half + WALL / 2) + [0.0, 0.0, (z0 + z1) / 2]
        along = half + WALL
        size = [WALL, 2 * along, length] if ux else [2 * along, WALL, length]
        boxes[f"{name}_{k}"] = _box(frame, centre, size)
    return boxes


def _box(frame: np.ndarray, centre: np.ndarray, size: list[float]) -> dict:
    world = frame[:3, :3] @ centre + frame[:3, 3]
    rpy = pin.rpy.matrixToRpy(frame[:3, :3])
    return {
        "size": [round(float(v), 9) for v in size],
        "xyz": world.round(9).tolist(),
        "rpy": np.round(rpy, 9).tolist(),
    }


def frames() -> tuple[np.ndarray, np.ndarray]:
    """The preset's manway and nozzle frames (4x4, world)."""
    plant = load_scene(PRESET)
    return plant.frame("manway"), plant.frame("nozzle")


def write_slot_plant(path: Path) -> Path:
    """The synthetic plant's scene file, written at ``path``."""
    preset = yaml.safe_load(PRESET.read_text())
    manway, nozzle = frames()
    boxes = {"tube_sheet": {"size": [4.0, 4.0, 0.2], "xyz": [0.0, 0.0, 0.1]}}
    boxes |= _slabs(manway, SLOT, 0.0, SLOT_LENGTH, "slot")
    boxes |= _slabs(nozzle, POCKET, 0.0, POCKET_LENGTH, "pocket")
    depth, thick, width = LEDGE
    boxes |= _slabs(nozzle, POCKET - 2 * width, depth, depth + thick, "ledge")
    boxes["cap"] = _box(
        nozzle,
        np.array([0.0, 0.0, POCKET_LENGTH + WALL / 2]),
        [POCKET + 2 * WALL, POCKET + 2 * WALL, WALL],
    )
    named = {}
    for name, frame in (("slot", manway), ("pocket", nozzle)):
        named[name] = {
            "xyz": frame[:3, 3].round(9).tolist(),
            "rpy": np.round(pin.rpy.matrixToRpy(frame[:3, :3]), 9).tolist(),
        }
    scene = {
        "builder": "boxes",
        "robot": preset["robot"],
        "geometry": {
            "workspace": {"low": [-2.5, -2.5, -2.5], "high": [2.5, 2.5, 0.0]},
            "boxes": boxes,
            "frames": named,
        },
    }
    path.write_text(yaml.safe_dump(scene, sort_keys=False))
    return path


def slot_margin(frame: np.ndarray, points: np.ndarray, side: float, z0: float, z1: float) -> float:
    """The least distance (m) from the inner faces of a square tube of ``side`` about
    ``frame``'s z, between ``z0`` and ``z1``, to the ``points`` (n, 3, world) within that
    length; negative for one outside the square (inside a slab). +inf if none is there."""
    local = (points - frame[:3, 3]) @ frame[:3, :3]
    inside = (local[:, 2] > z0) & (local[:, 2] < z1)
    if not inside.any():
        return float("inf")
    return float((side / 2 - np.abs(local[inside, :2])).min())
