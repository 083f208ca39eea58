"""How dampath draws a run, shared by its pictures (the 3-D page of :mod:`dampath.viewer`
and the frames of :mod:`dampath.animate`): the colours and the caption of a frame."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dampath.recording import Track

#: Colours (RGB, 0..255): the scene's parts in turn, the robot, the payload, the warnings.
PART_COLOURS = (
    (165, 172, 182),
    (120, 128, 140),
    (150, 170, 195),
    (185, 175, 150),
    (140, 140, 175),
    (160, 185, 165),
)
ROBOT, PAYLOAD = (240, 120, 20), (250, 215, 0)
PART_WARNING, JOINT_WARNING = (220, 30, 30), (200, 40, 200)


def caption(track: Track, k: int) -> list[str]:
    """The lines written on frame ``k``: method and time, working set, smallest clearance."""
    rows = ", ".join(track.active[k]) or "empty"
    clearance = f"{1e3 * track.clearance[k]:.1f} mm"
    if track.clearance[k] >= track.detection:
        clearance = f"over {1e3 * track.detection:.0f} mm (the detection distance)"
    return [
        f"{track.method}   t = {track.times[k]:5.2f} s",
        f"working set: {rows}",
        f"smallest clearance: {clearance}",
    ]
