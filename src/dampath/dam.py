"""A nozzle dam cut from its nozzle: the segments' plates, their masses, where each is seated,
and whether each passes the manway (docs/plants.md, "The dam").

The dam is a disc of the bore's diameter less twice the seal's gap, cut by ``segments - 1``
parallel chords into strips; a joint gap is left on each side of every chord. The two outer
pieces are D-shaped (a chord and an arc), the inner ones strips whose ends are arcs. Every
plate has its frame in its mid-plane: x along its length (the chord), z across it (for a D,
from the chord towards its arc; for a strip, from its centre line), y its normal; the
outline is (x, z) corners, m, in order.

Seated at a roll ``roll`` (rad) about the nozzle's axis, every plate lies in the plane at
the seat's depth, its frame at ``offset`` (m) from the axis along (cos, sin)(roll - 90 deg)
in the nozzle's frame (z the axis, into the nozzle; a negative offset lies on the far
side), turned by rpy (90 deg, 0, roll); the far D is the near one's plate, turned half a
turn further (roll + 180 deg). The seat's depth is derived from the plant's ring: the
plate's face rests ``standoff`` (m) before the ring's face (the gripper's compliance takes
the last of it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dampath.errors import ConfigError
from dampath.scene import polygon_area_centroid

#: Aluminium's density, kg/m^3: the 6061 alloy's 2.7 g/cm^3 (0.0975 lb/in^3), as
#: material-properties.org, "What is Density of Aluminium Alloys - 6061 Alloy", gives it. That
#: the dam is of 6061 is an ESTIMATE (docs/plants.md, The dam).
ALUMINIUM = 2700.0


@dataclass(frozen=True)
class DamSegment:
    """One plate of the dam: its ``name``, ``outline`` (k, 2) of (x, z) corners (m), its
    ``thickness`` (m), the ``offset`` (m) of its frame from the nozzle's axis when seated
    (signed: negative on the far side), its ``mass`` (kg), whether it is ``turned`` half a
    turn when seated (the far D, the near one's plate), and its ``width`` (m, its extent
    along z, the side it passes the manway by together with its thickness)."""

    name: str
    outline: np.ndarray
    thickness: float
    offset: float
    mass: float
    turned: bool = False

    @property
    def width(self) -> float:
        return float(np.ptp(self.outline[:, 1]))

    @property
    def length(self) -> float:
        return float(np.ptp(self.outline[:, 0]))

    def seat(self, roll: float, depth: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The seated frame (xyz m, rpy rad) in the nozzle's frame at ``roll`` (rad) about
        its axis, the plate's mid-plane at ``depth`` (m from the mouth)."""
        turn = roll + (math.pi if self.turned else 0.0)
        away = roll - math.pi / 2
        xyz = (self.offset * math.cos(away), self.offset * math.sin(away), depth)
        return xyz, (math.pi / 2, 0.0, math.atan2(math.sin(turn), math.cos(turn)))


def seat_depth(ring_depth: float, thickness: float, standoff: float = 0.002) -> float:
    """The seated plate's mid-plane depth (m from the mouth): its face ``standoff`` (m)
    before the ring's face at ``ring_depth`` (m)."""
    return ring_depth - standoff - thickness / 2


def cut_dam(
    bore_diameter: float,
    segments: int = 3,
    *,
    seal_gap: float = 0.005,
    joint_gap: float = 0.003,
    thickness: float = 0.05,
    density: float = ALUMINIUM,
    chords: tuple[float, ...] | None = None,
    arc_points: int = 17,
) -> list[DamSegment]:
    """The dam of a bore of ``bore_diameter`` (m) in ``segments`` (2 to 9) plates, from the
    far side's D to the near side's: the disc of ``bore_diameter - 2 seal_gap`` cut at
    ``chords`` (m from the centre, increasing; default equal strips across the diameter),
    ``joint_gap`` (m) of each chord's side left open, ``thickness`` (m) plates of
    ``density`` (kg/m^3). A D's arc has ``arc_points`` corners, a strip's end about half as
    many. Names: ``side_1`` (far D), ``strip_<k>`` (inner, from the far side), ``side_2``;
    with three segments the strip is ``centre``. The joint at a chord is left open on the
    strip's side (a D keeps its chord), or half on each side between two of a kind."""
    if not 2 <= segments <= 9:
        raise ConfigError(f"field 'segments' must be 2 to 9, got {segments}")
    r = bore_diameter / 2 - seal_gap
    if not (bore_diameter > 0 and seal_gap >= 0 and r > 0 and joint_gap >= 0 and thickness > 0):
        raise ConfigError(
            f"field 'bore_diameter' {bore_diameter} m, 'seal_gap' {seal_gap} m, 'joint_gap' "
            f"{joint_gap} m, 'thickness' {thickness} m: need a disc left (bore > 2 seal_gap)"
        )
    if chords is None:
        chords = tuple(-r + 2 * r * k / segments for k in range(1, segments))
    cuts = np.asarray(chords, dtype=float)
    if cuts.size != segments - 1 or np.any(np.diff(cuts) <= 2 * joint_gap):
        raise ConfigError(
            f"field 'chords' {list(chords)}: {segments - 1} increasing offsets (m), each more "
            f"than twice joint_gap ({joint_gap} m) from the next"
        )
    if np.any(np.abs(cuts) + joint_gap >= r):
        raise ConfigError(f"field 'chords' {list(chords)}: every chord inside the disc ({r} m)")
    shares = []  # (below, above): what each chord's two pieces give up to its joint (m)
    for k in range(segments - 1):
        below_is_d, above_is_d = k == 0, k + 1 == segments - 1
        below = joint_gap / 2  # two of a kind: half each
        if below_is_d != above_is_d:  # a D and a strip: the strip gives the whole joint
            below = 0.0 if below_is_d else joint_gap
        shares.append((below, joint_gap - below))
    pieces = []
    for k in range(segments):
        low = -r if k == 0 else cuts[k - 1] + shares[k - 1][1]
        high = r if k == segments - 1 else cuts[k] - shares[k][0]
        if k == 0:  # the far D, turned half a turn: its chord |high| from the axis
            name, offset, outline = "side_1", high, _d_outline(r, -high, arc_points)
        elif k == segments - 1:
            name, offset, outline = "side_2", low, _d_outline(r, low, arc_points)
        else:
            name = "centre" if segments == 3 else f"strip_{k}"
            offset = (low + high) / 2
            outline = _strip_outline(r, low, high, max(3, arc_points // 2 - 1))
        mass = polygon_area_centroid(outline)[0] * thickness * density
        piece = DamSegment(name, outline, thickness, float(offset), float(mass), k == 0)
        pieces.append(piece)
    return pieces


def _d_outline(r: float, chord: float, points: int) -> np.ndarray:
    """A D: the part of the disc of radius ``r`` beyond a chord ``chord`` (m, >= 0) from
    its centre, in the D's own frame (its chord on z = 0, its arc towards +z)."""
    start = math.asin(chord / r)
    angles = np.linspace(start, math.pi - start, points)
    return np.column_stack([r * np.cos(angles), r * np.sin(angles) - abs(chord)])


def _strip_outline(r: float, low: float, high: float, points: int) -> np.ndarray:
    """A strip between the lines at ``low`` and ``high`` (m), its ends on the circle; its
    frame at the strip's centre line."""
    middle = (low + high) / 2
    z = np.linspace(low, high, points)
    x = np.sqrt(r * r - z * z)
    right = np.column_stack([x, z - middle])
    left = np.column_stack([-x[::-1], z[::-1] - middle])
    return np.vstack([right, left])


def manway_fit(segment: DamSegment, manway_diameter: float, clearance: float) -> str | None:
    """Why ``segment`` cannot pass a manway of ``manway_diameter`` (m) lengthwise keeping
    ``clearance`` (m, the carry's d_s) all round, or None when it can (``section_fit`` of
    its width by its thickness)."""
    section = (segment.width, segment.thickness)
    return section_fit(segment.name, section, manway_diameter, clearance)


def section_fit(
    name: str, section: tuple[float, float], manway_diameter: float, clearance: float
) -> str | None:
    """Why a piece ``name`` of cross-section ``section`` (m, its two sides) cannot pass a
    manway of ``manway_diameter`` (m) lengthwise keeping ``clearance`` (m) all round, or
    None when it can: the section's diagonal plus twice the
    clearance must be at most the bore."""
    diagonal = math.hypot(*section)
    if diagonal + 2 * clearance <= manway_diameter:
        return None
    return (
        f"{name}: its cross-section ({section[0]:.3f} x {section[1]:.3f} m, "
        f"diagonal {diagonal:.3f} m) plus twice d_s ({clearance:g} m) does not pass the "
        f"manway's {manway_diameter:.3f} m bore"
    )
