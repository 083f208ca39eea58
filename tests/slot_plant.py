"""A small synthetic plant of boxes (builder ``boxes``) and a one-plate job in it: the
Westinghouse preset's robot and mount; its manway as a square slot through a wall, which
the 0.75 x 0.25 x 0.03 m plate passes only lengthwise; its nozzle as a square collar with a
ledge to seat the plate on and a cap behind, all placed on the preset's frames; no bowl.
The planner knows no more of it than its boxes and two named frames, so a plan in it shows
that the planner does not lean on the channel head.

Each wall of the slot is a slab whose inner face lies at a known offset from the axis: the
independent clearance of a point in it is then a closed form (``slot_margin``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from conftest import CONFIGS
from dampath.dam import ALUMINIUM, DamSegment
from dampath.plan import GripConfig, grip_payload
from dampath.scenes import load_scene

PRESET = CONFIGS / "plants" / "westinghouse_51.yaml"
SLOT = 0.406  #: m, the slot's square side (the preset's manway bore)
SLOT_LENGTH = 0.35  #: m, the wall's thickness along the axis (the manway's length)
POCKET = 0.80  #: m, the collar's square side (the plate fits inside at any roll)
LEDGE = (0.33, 0.02, 0.05)  #: m: the ledge's face depth, thickness, width
POCKET_FROM, POCKET_LENGTH = 0.20, 0.45  #: m along the axis: the collar, then its cap
WALL = 0.10  #: m, each slab's thickness
PLATE = (0.75, 0.25, 0.03)  #: m: the plate's length, width, thickness
STANDOFF = 0.002  #: m, the seated plate's face before the ledge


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


def write_slot_plant(path: Path, shift: float = 0.0) -> Path:
    """The synthetic plant's scene file, written at ``path``; its robot's base ``shift``
    (m) along the world's x from the preset's."""
    preset = yaml.safe_load(PRESET.read_text())
    preset["robot"]["base_xyz"][0] = round(preset["robot"]["base_xyz"][0] + shift, 9)
    manway, nozzle = frames()
    boxes = {"tube_sheet": {"size": [4.0, 4.0, 0.2], "xyz": [0.0, 0.0, 0.1]}}
    boxes |= _slabs(manway, SLOT, 0.0, SLOT_LENGTH, "slot")
    boxes |= _slabs(nozzle, POCKET, POCKET_FROM, POCKET_LENGTH, "pocket")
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


def write_plate_plan(folder: Path, ik: Path, seed: int = 0, shift: float = 0.0) -> Path:
    """The plant, the plate's payload files (grips b and a, as a cut plate's) and a
    PLAN.yaml for the one-plate job, at 200 Hz, written in ``folder``: the plan's path.
    With a ``shift`` (m), the plant's mount is that far along x from the preset's and the
    plan's only mount move (``mount.x``) takes it back."""
    write_slot_plant(folder / "plant.yaml", shift)
    length, width, thickness = PLATE
    corners = [[-length / 2, -width / 2], [length / 2, -width / 2]]
    corners += [[length / 2, width / 2], [-length / 2, width / 2]]
    mass = length * width * thickness * ALUMINIUM
    plate = DamSegment("plate", np.array(corners), thickness, 0.0, mass)
    for grip in ("b", "a"):
        payload = grip_payload(plate, grip, GripConfig())
        (folder / f"plate_{grip}.yaml").write_text(yaml.safe_dump(payload.model_dump(mode="json")))
    depth = LEDGE[0] - STANDOFF - thickness / 2
    plan = {
        "robot": "kaerot",
        "scene": "plant.yaml",
        "ik": str(ik),
        "rate_hz": 200,
        "dam": {
            "segments": {
                "plate": {
                    "payloads": ["plate_b.yaml", "plate_a.yaml"],
                    "xyz": [0.0, 0.0, depth],
                    "rpy": [float(np.pi / 2), 0.0, 0.0],
                }
            }
        },
        "handover": {"frame": "slot", "bore_diameter": SLOT},
        "seat": {"frame": "pocket", "depth": LEDGE[0]},
        "search": {"seed": seed},
    }
    if shift:
        plan["mount"] = {"x": [-shift]}
    path = folder / "plan.yaml"
    path.write_text(yaml.safe_dump(plan, sort_keys=False))
    return path
