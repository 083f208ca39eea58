"""The channel head of a PWR steam generator: one plenum of the hemispherical bowl, as a scene
builder (``builder: channel_head`` in a scene file).

World frame {W} (m): origin at the centre of the hemispherical bowl, on the lower face of the
tube sheet; z up, towards the tube sheet; x into the working plenum, across the divider plate
(which lies in the y-z plane). Directions on the bowl are given by an azimuth about z from +x
and an elevation from the tube-sheet plane (negative: below it), both in rad.

Parts: ``bowl``, ``tube_sheet``, ``divider_plate``, ``manway``, ``nozzle``, ``nozzle_ring``,
``nozzle_cap`` (a plate across the nozzle's outer end, the safe end: it stands for the pipe
beyond, which is not modelled, so that nothing reaches there unchecked).
The concave inside of the bowl and of the bores is tiled by thick convex panels whose inner
faces are chords of the true surface: they stand in front of it by at most
``facet_tolerance``, never behind it, so the distances are conservative and exact to that
tolerance (see ``docs/scene.md``). Frames: ``manway`` and ``nozzle`` at the centre of each
bore's mouth.

Its size (over 400 lines): one plant's schema, its geometric checks and its tiling.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Annotated

import numpy as np
import pydantic

from dampath.config import Model, bounded
from dampath.scene import Part, Payload, Solid, box, prism

#: Panels reach this many times their step past their start (bowl cells: on both sides), so
#: that neighbours overlap and the tiling has no cracks.
OVERLAP = 1.05
#: Angular size of a bowl cell relative to its lat-long step (enlarged on both sides).
CELL_SPAN = 2 * OVERLAP - 1
#: The share of the facet tolerance's chord a bowl-side face uses (the rest: margin).
SIDE_MARGIN = 0.9
#: m: how far past a bore's mouth the collar of its wall reaches (it overlaps the wall).
COLLAR = 0.01
#: The nozzle cap: its thickness (m) and the corners of its polygon (circumscribing the wall).
CAP_THICKNESS, CAP_CORNERS = 0.05, 32

#: A length of the channel head (m), in (0, 10].
Length = bounded(0.0, 10.0, open_low=True)
Azimuth = bounded(-math.pi, math.pi)
Elevation = Annotated[float, pydantic.Field(gt=-math.pi / 2, lt=0.0, allow_inf_nan=False)]


class BowlConfig(Model):
    """The hemispherical bowl: ``inner_radius`` (m, in [0.3, 10]) and the thickness of its
    modelled wall panels (m, in (0, 10])."""

    inner_radius: bounded(0.3, 10.0)
    wall_thickness: Length


class PlateConfig(Model):
    """A plate's ``thickness`` (m, in (0, 10])."""

    thickness: Length


class TubeSheetConfig(PlateConfig):
    """The tube sheet: ``thickness`` (m) and ``tube_end_layer`` (m, in [0, 0.2]), the depth
    below its face of the layer that holds the tube ends and plugs standing proud of it
    (part ``tube_ends`` when > 0, over the working plenum)."""

    tube_end_layer: bounded(0.0, 0.2) = 0.0


class ConeConfig(Model):
    """A bore's frusto-conical portion at the bowl: ``mouth_diameter`` (m) where it meets
    the bowl, narrowing over ``length`` (m, along the axis) to the bore's diameter."""

    mouth_diameter: Length
    length: Length


class BoreConfig(Model):
    """A cylindrical bore through the bowl wall; its axis passes through the bowl centre.

    ``bore_diameter`` (m), ``length`` (m, along the axis from the bowl's inner surface,
    taken at the bore's wall, to the outer end) and ``wall_thickness`` (m) in (0, 10];
    ``azimuth`` (rad, in [-pi, pi]) about z from +x and ``elevation`` (rad, in (-pi/2, 0))
    from the tube-sheet plane.
    """

    bore_diameter: Length
    length: Length
    azimuth: Azimuth
    elevation: Elevation
    wall_thickness: Length
    cone: ConeConfig | None = None

    @pydantic.model_validator(mode="after")
    def _cone_fits(self) -> BoreConfig:
        if self.cone is not None:
            if not self.cone.mouth_diameter > self.bore_diameter:
                raise ValueError(
                    f"cone.mouth_diameter {self.cone.mouth_diameter} m must exceed "
                    f"bore_diameter {self.bore_diameter} m"
                )
            if not self.cone.length < self.length:
                raise ValueError(
                    f"cone.length {self.cone.length} m must be less than length {self.length} m"
                )
        return self

    @property
    def mouth_radius(self) -> float:
        """Radius (m) of the bore where it meets the bowl (the cone's mouth, if any)."""
        return 0.5 * (self.cone.mouth_diameter if self.cone else self.bore_diameter)

    def radius_at(self, depth: float) -> float:
        """The bore's radius (m) at ``depth`` (m) along its axis from the mouth."""
        r = 0.5 * self.bore_diameter
        if self.cone is None or depth >= self.cone.length:
            return r
        return self.mouth_radius + (r - self.mouth_radius) * max(depth, 0.0) / self.cone.length


class RingConfig(Model):
    """The nozzle-dam seating ring, an annulus inside the nozzle bore: ``depth`` (m, in
    [0, 10]) of its seating face from the bore's mouth, radial ``width`` (m, less than the
    bore's radius) and axial ``thickness`` (m); the ring lies inside the bore, in its
    cylindrical portion."""

    depth: bounded(0.0, 10.0)
    width: Length
    thickness: Length


class NozzleConfig(BoreConfig):
    """A bore with the dam's seating ring inside it."""

    ring: RingConfig

    @pydantic.model_validator(mode="after")
    def _ring_inside_the_bore(self) -> NozzleConfig:
        if not self.ring.width < 0.5 * self.bore_diameter:
            raise ValueError(
                f"nozzle.ring.width {self.ring.width} m must be less than the bore's radius "
                f"({0.5 * self.bore_diameter} m)"
            )
        if not self.ring.depth + self.ring.thickness <= self.length:
            raise ValueError(
                f"nozzle.ring (depth {self.ring.depth} m + thickness {self.ring.thickness} m) "
                f"must lie inside the bore (length {self.length} m)"
            )
        if self.cone is not None and self.ring.depth < self.cone.length:
            raise ValueError(
                f"nozzle.ring.depth {self.ring.depth} m must put the seat in the cylindrical "
                f"portion, past the cone (cone.length {self.cone.length} m)"
            )
        return self


class ChannelHead(Model):
    """The channel head's dimensions (m, rad), validated; a scene builder."""

    bowl: BowlConfig
    tube_sheet: TubeSheetConfig
    divider_plate: PlateConfig
    manway: BoreConfig
    nozzle: NozzleConfig
    #: m, in [0.0005, 0.05]: finer would tile the bowl into millions of panels
    facet_tolerance: bounded(0.0005, 0.05) = 0.003

    @pydantic.model_validator(mode="after")
    def _bores_fit_the_bowl(self) -> ChannelHead:
        for name in ("manway", "nozzle"):
            check_bore(self, name)
        check_bores_apart(self)
        return self

    def parts(self, payload: Payload | None) -> tuple[Part, ...]:
        """The obstacle parts in the world frame; the payload must pass the manway."""
        if payload is not None:
            need = payload.narrowest_section_diagonal()
            if self.manway.bore_diameter <= need:
                raise ValueError(
                    f"manway.bore_diameter {self.manway.bore_diameter} m is not larger than the "
                    f"payload's narrowest cross-section (diagonal {need:.4f} m)"
                )
        return build_parts(self)

    def solid_count(self) -> int:
        """The most convex solids :meth:`parts` makes (:func:`solid_count`)."""
        return solid_count(self)

    def frames(self) -> dict[str, np.ndarray]:
        """``manway`` and ``nozzle``: origin at the centre of the bore's mouth on the bowl,
        z along its axis outwards, x horizontal (``z_world x z``)."""
        frames = {}
        for name in ("manway", "nozzle"):
            bore: BoreConfig = getattr(self, name)
            pose = np.eye(4)
            pose[:3, :3] = bore_frame(bore)
            pose[:3, 3] = pose[:3, 2] * bore_mouth(self, bore)
            frames[name] = pose
        return frames

    def view(self) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
        """Where pictures look from (eye, target, m, world; translucent parts): from the
        other plenum, whose half of the bowl is not modelled, through the divider plate,
        towards the middle of the manway, the nozzle and the top of the bowl."""
        radius = self.bowl.inner_radius
        frames = self.frames()
        top = np.array([0.25 * radius, 0.0, -0.1 * radius])  # where a robot hangs
        target = (frames["manway"][:3, 3] + frames["nozzle"][:3, 3] + top) / 3.0
        eye = np.array([-0.95 * radius, target[1] - 0.4 * radius, -0.2 * radius])
        return eye, target, ("divider_plate",)

    def inside(self, point: np.ndarray) -> bool:
        """True when ``point`` (m, world) is in the channel head's free space: inside the
        working half of the bowl, or inside one of the bores."""
        radius, half = self.bowl.inner_radius, 0.5 * self.divider_plate.thickness
        if np.linalg.norm(point) < radius and point[2] < 0.0 and point[0] > half:
            return True
        for bore in (self.manway, self.nozzle):
            axis = bore_frame(bore)[:, 2]
            along = float(point @ axis)
            radial = float(np.linalg.norm(point - along * axis))
            depth = along - bore_mouth(self, bore)
            if radial < bore.radius_at(depth) and 0.0 < along < bore_outer_end(self, bore):
                return True
        return False


def check_bore(config: ChannelHead, name: str) -> None:
    """A bore must fit inside the bowl's working half and its wall must close the ring of
    bowl cells left out around its opening."""
    bore: BoreConfig = getattr(config, name)
    radius = config.bowl.inner_radius
    r = bore.mouth_radius
    if r + bore.wall_thickness >= 0.9 * radius:
        raise ValueError(
            f"{name}: bore_diameter {bore.bore_diameter} m with wall_thickness "
            f"{bore.wall_thickness} m does not fit a bowl of inner_radius {radius} m"
        )
    cell = CELL_SPAN * bowl_cell_step(config) / math.sqrt(2.0)
    need = radius * math.sin(cone_angle(config, r) + 2.0 * cell) - r
    if bore.wall_thickness < need:
        raise ValueError(
            f"{name}.wall_thickness {bore.wall_thickness} m must be at least {need:.3f} m to "
            f"close the bowl around the bore (facet_tolerance {config.facet_tolerance} m)"
        )
    rim = rim_directions(config, bore)
    x_min = radius * float(np.min(rim[:, 0]))
    z_max = radius * float(np.max(rim[:, 2]))
    if x_min <= 0.5 * config.divider_plate.thickness or z_max >= 0.0:
        raise ValueError(
            f"{name}: azimuth {bore.azimuth} rad, elevation {bore.elevation} rad puts its wall "
            f"across the divider plate or the tube sheet"
        )


def rim_directions(config: ChannelHead, bore: BoreConfig, count: int = 64) -> np.ndarray:
    """Unit directions (count, 3) of the outer rim of a bore's wall on the bowl."""
    angle = cone_angle(config, bore.mouth_radius + bore.wall_thickness)
    frame = bore_frame(bore)
    phi = np.linspace(0.0, 2 * math.pi, count, endpoint=False)
    local = np.column_stack(
        [
            math.sin(angle) * np.cos(phi),
            math.sin(angle) * np.sin(phi),
            np.full(count, math.cos(angle)),
        ]
    )
    return local @ frame.T


def check_bores_apart(config: ChannelHead) -> None:
    """The manway's and the nozzle's walls must not overlap on the bowl."""
    axes = [direction(b.azimuth, b.elevation) for b in (config.manway, config.nozzle)]
    between = math.acos(float(np.clip(axes[0] @ axes[1], -1.0, 1.0)))
    need = sum(
        cone_angle(config, b.mouth_radius + b.wall_thickness)
        for b in (config.manway, config.nozzle)
    )
    if between <= need:
        raise ValueError(
            f"manway and nozzle are {between:.3f} rad apart on the bowl; their walls need "
            f"{need:.3f} rad"
        )


def direction(azimuth: float, elevation: float) -> np.ndarray:
    """Unit vector at ``azimuth`` about z from +x and ``elevation`` from the x-y plane (rad)."""
    ce = math.cos(elevation)
    return np.array([ce * math.cos(azimuth), ce * math.sin(azimuth), math.sin(elevation)])


def bore_frame(bore: BoreConfig) -> np.ndarray:
    """3x3 rotation whose z is the bore axis, outwards from the bowl centre."""
    axis = direction(bore.azimuth, bore.elevation)
    x = np.cross([0.0, 0.0, 1.0], axis)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(axis, x), axis])


def facet_step(radius: float, tolerance: float) -> float:
    """Angular step (rad) of panels whose chord stands off a circle of ``radius`` by at most
    ``tolerance``: sagitta ``r (1 - cos(step / 2)) <= tolerance``."""
    return 2.0 * math.acos(max(-1.0, 1.0 - tolerance / radius))


def cone_angle(config: ChannelHead, rho: float) -> float:
    """Angle (rad) at the bowl centre between a bore axis and a point of the bowl surface
    at ``rho`` (m) from that axis."""
    return math.asin(min(1.0, rho / config.bowl.inner_radius))


def bowl_cell_step(config: ChannelHead) -> float:
    """Lat-long step (rad) of the bowl cells; a cell's angular half-diagonal is
    ``CELL_SPAN * step / sqrt(2)``, whose chord depth meets the tolerance."""
    return facet_step(config.bowl.inner_radius, config.facet_tolerance) / (
        CELL_SPAN * math.sqrt(2.0)
    )


def bore_mouth(config: ChannelHead, bore: BoreConfig) -> float:
    """Distance (m) from the bowl centre, along the axis, of a bore's mouth on the bowl
    (where its wall meets the bowl's inner surface)."""
    return math.sqrt(config.bowl.inner_radius**2 - bore.mouth_radius**2)


def bore_outer_end(config: ChannelHead, bore: BoreConfig) -> float:
    """Distance (m) from the bowl centre, along the axis, of a bore's outer end."""
    return bore_mouth(config, bore) + bore.length


def bowl_panels(config: ChannelHead) -> tuple[Solid, ...]:
    """Panels tiling the working half (x >= 0) of the bowl, with holes for the two bores.

    Tiles are lat-long cells enlarged by ``CELL_SPAN`` so that neighbours overlap; a cell's chord
    depth is ``R (1 - cos(a))`` with ``a`` its angular half-diagonal, kept below the
    tolerance. Cells that reach into a bore's opening are left out; the bore's wall panels
    cover the ring they leave (the configuration check makes the wall wide enough).
    """
    radius, wall = config.bowl.inner_radius, config.bowl.wall_thickness
    return tuple(prism(radius * cell, (radius + wall) * cell) for cell in bowl_cells(config))


def bowl_cells(config: ChannelHead) -> Iterator[np.ndarray]:
    """The unit directions of the corners of each bowl cell kept (those that do not reach
    into a bore's opening), ring by ring from the pole up."""
    holes = [
        (direction(b.azimuth, b.elevation), cone_angle(config, b.mouth_radius))
        for b in (config.manway, config.nozzle)
    ]
    for el0, el1, count in bowl_rings(config):
        for j in range(count):
            az0, az1 = -math.pi / 2 + j * math.pi / count, -math.pi / 2 + (j + 1) * math.pi / count
            cell = _enlarged_cell(el0, el1, az0, az1)
            if not any(_cell_reaches(cell, axis, angle) for axis, angle in holes):
                yield cell


def bowl_rings(config: ChannelHead) -> list[tuple[float, float, int]]:
    """The bowl's rings of lat-long cells, from the pole up: their elevations (rad) and
    the number of cells in each (before the bores' openings are left out)."""
    step = bowl_cell_step(config)
    rings = math.ceil((math.pi / 2) / step)
    out = []
    for i in range(rings):
        el0 = -math.pi / 2 + i * (math.pi / 2) / rings
        el1 = -math.pi / 2 + (i + 1) * (math.pi / 2) / rings
        out.append((el0, el1, max(3, math.ceil(math.pi * math.cos(el1) / step))))
    return out


def _enlarged_cell(el0: float, el1: float, az0: float, az1: float) -> np.ndarray:
    """Unit directions of a lat-long cell's corners, enlarged by ``CELL_SPAN`` (pole cells: 3)."""
    d_el, d_az = (OVERLAP - 1) * (el1 - el0), (OVERLAP - 1) * (az1 - az0)
    lo, hi = max(-math.pi / 2, el0 - d_el), min(0.0, el1 + d_el)
    a0, a1 = az0 - d_az, az1 + d_az
    if lo <= -math.pi / 2 + 1e-12:
        return np.array([direction(0.0, -math.pi / 2), direction(a1, hi), direction(a0, hi)])
    return np.array([direction(a0, lo), direction(a1, lo), direction(a1, hi), direction(a0, hi)])


def _cell_reaches(cell: np.ndarray, axis: np.ndarray, half_angle: float) -> bool:
    """True when a cell may come within ``half_angle`` of ``axis``: its centre is closer
    than ``half_angle`` plus the cell's own angular radius."""
    centre = cell.mean(axis=0)
    centre /= np.linalg.norm(centre)
    cell_radius = max(math.acos(min(1.0, float(c @ centre))) for c in cell)
    return math.acos(min(1.0, float(centre @ axis))) < half_angle + cell_radius


def bore_panels(
    config: ChannelHead,
    bore: BoreConfig,
    rho: tuple[float, float],
    start: float | None,
    end: float,
) -> tuple[Solid, ...]:
    """Sector panels of an annulus around a bore axis.

    ``rho`` (m) is the radial span from the axis. Axially the panels run from ``start`` to
    ``end`` (m from the bowl centre along the axis): flat faces, except that a ``start`` of
    ``None`` follows the bowl's inner surface (where a bore wall meets the bowl).
    """
    sectors, layers = _annulus_tiling(config, rho, start is None)
    radius = config.bowl.inner_radius
    solids = []
    for layer in range(layers):
        r0 = rho[0] + (rho[1] - rho[0]) * layer / layers
        r1 = min(rho[1], rho[0] + (rho[1] - rho[0]) * (layer + OVERLAP) / layers)
        for phis in _sectors(sectors):
            corners = ((r0, phis[0]), (r1, phis[0]), (r1, phis[1]), (r0, phis[1]))
            ends = []
            for s_end in (start, end):
                ring = []
                for r, phi in corners:
                    s = math.sqrt(max(0.0, radius**2 - r**2)) if s_end is None else s_end
                    ring.append((r, phi, s))
                ends.append(ring)
            solids.append(_panel(bore, ends))
    return tuple(solids)


def _annulus_tiling(
    config: ChannelHead, rho: tuple[float, float], on_bowl: bool
) -> tuple[int, int]:
    """Sectors and radial layers of the panels of an annulus ``rho`` (m) so that no face
    stands off its true surface by more than the facet tolerance: the bore's cylinder at
    ``rho[0]`` (sagitta of a sector's chord) and, ``on_bowl``, the sphere under the
    annulus' bowl-side face, whose triangles (sides: a layer's radial span, tilted with
    the sphere, and a sector's arc) must have a circumradius at most ``sqrt(2 R tol -
    tol^2)``, the radius of a cap of depth tol."""
    tol, radius = config.facet_tolerance, config.bowl.inner_radius
    sectors = math.ceil(OVERLAP * 2 * math.pi / facet_step(rho[0], tol))
    if not on_bowl:
        return sectors, 1
    side = SIDE_MARGIN * math.sqrt(2.0 * (2.0 * radius * tol - tol**2))  # a right triangle's legs
    tilt = math.cos(math.asin(min(1.0, rho[1] / radius)))
    sectors = max(sectors, math.ceil(OVERLAP * 2 * math.pi * rho[1] / side))
    layers = max(1, math.ceil(OVERLAP * (rho[1] - rho[0]) / (side * tilt)))
    return sectors, layers


def _sectors(count: int) -> list[tuple[float, float]]:
    """Angular spans (rad) of ``count`` sectors around an axis, each enlarged by OVERLAP."""
    return [(2 * math.pi * k / count, 2 * math.pi * (k + OVERLAP) / count) for k in range(count)]


def _panel(bore: BoreConfig, ends: list[list[tuple[float, float, float]]]) -> Solid:
    """The prism between two rings of (r, phi, s) points in the bore's frame."""
    frame = bore_frame(bore)
    rings = [
        np.array([frame @ np.array([r * math.cos(p), r * math.sin(p), s]) for r, p, s in ring])
        for ring in ends
    ]
    return prism(rings[0], rings[1])


def frustum_panels(
    config: ChannelHead, bore: BoreConfig, near: tuple[float, float], far: tuple[float, float]
) -> tuple[Solid, ...]:
    """Sector panels of a bore's wall between ``near`` and ``far``, each (s, r): the
    distance (m) from the bowl centre along the axis and the bore's radius (m) there; the
    inner faces are chords of the cone (or cylinder) between them, the wall
    ``wall_thickness`` thick."""
    sectors = _frustum_sectors(config, near, far)
    t = bore.wall_thickness
    solids = []
    for phis in _sectors(sectors):
        ends = []
        for s, r in (near, far):
            ends.append(
                [(r, phis[0], s), (r + t, phis[0], s), (r + t, phis[1], s), (r, phis[1], s)]
            )
        solids.append(_panel(bore, ends))
    return tuple(solids)


def _frustum_sectors(
    config: ChannelHead, near: tuple[float, float], far: tuple[float, float]
) -> int:
    """The sector panels of a bore wall's portion between ``near`` and ``far`` (s, r, m)."""
    return math.ceil(
        OVERLAP * 2 * math.pi / facet_step(max(near[1], far[1]), config.facet_tolerance)
    )


def solid_count(config: ChannelHead) -> int:
    """How many convex solids the channel head's parts have, from the tiling alone (no
    solid is made): what a scene's budget is checked against before anything is built."""
    count = sum(1 for _ in bowl_cells(config)) + 2  # and the tube sheet and divider plate
    count += int(config.tube_sheet.tube_end_layer > 0.0)
    for bore in (config.manway, config.nozzle):
        r = bore.mouth_radius
        sectors, layers = _annulus_tiling(config, (r, r + bore.wall_thickness), True)
        stations = _stations(config, bore)
        walls = zip(stations, stations[1:], strict=False)
        count += sectors * layers + sum(_frustum_sectors(config, a, b) for a, b in walls)
    r_nozzle, ring = 0.5 * config.nozzle.bore_diameter, config.nozzle.ring
    sectors, _ = _annulus_tiling(config, (r_nozzle - ring.width, r_nozzle + 0.01), False)
    return count + sectors + 1  # and the cap


def build_parts(config: ChannelHead) -> tuple[Part, ...]:
    """All obstacle parts of the channel head in the world frame."""
    radius, wall = config.bowl.inner_radius, config.bowl.wall_thickness
    span = radius + wall
    half_divider = 0.5 * config.divider_plate.thickness
    manway, nozzle, ring = config.manway, config.nozzle, config.nozzle.ring
    r_nozzle = 0.5 * nozzle.bore_diameter
    seat = bore_mouth(config, nozzle) + ring.depth  # the ring's bowl-side (seating) face
    sheet = config.tube_sheet
    parts = [
        Part("bowl", bowl_panels(config)),
        Part(
            "tube_sheet",
            (box(np.array([-span, -span, 0.0]), np.array([span, span, sheet.thickness])),),
        ),
    ]
    if sheet.tube_end_layer > 0.0:
        layer = box(
            np.array([half_divider, -span, -sheet.tube_end_layer]), np.array([span, span, 0.0])
        )
        parts.append(Part("tube_ends", (layer,)))
    return (
        *parts,
        Part(
            "divider_plate",
            (box(np.array([-half_divider, -span, -span]), np.array([half_divider, span, 0.0])),),
        ),
        Part("manway", bore_wall(config, manway)),
        Part("nozzle", bore_wall(config, nozzle)),
        Part(
            "nozzle_ring",
            bore_panels(
                config,
                nozzle,
                (r_nozzle - ring.width, r_nozzle + 0.01),
                seat,
                seat + ring.thickness,
            ),
        ),
        Part("nozzle_cap", (nozzle_cap(config),)),
    )


def nozzle_cap(config: ChannelHead) -> Solid:
    """A plate ``CAP_THICKNESS`` m thick across the nozzle's outer end (its bowl-side face
    on the end), wide enough to cover the bore and its wall: the pipe beyond the safe end
    is space the model does not hold, so it is closed (a conservative stand-in)."""
    nozzle = config.nozzle
    frame, end = bore_frame(nozzle), bore_outer_end(config, nozzle)
    radius = (0.5 * nozzle.bore_diameter + nozzle.wall_thickness) / math.cos(math.pi / CAP_CORNERS)
    angles = np.linspace(0.0, 2 * math.pi, CAP_CORNERS, endpoint=False)
    ring = radius * (np.outer(np.cos(angles), frame[:, 0]) + np.outer(np.sin(angles), frame[:, 1]))
    return prism(ring + end * frame[:, 2], ring + (end + CAP_THICKNESS) * frame[:, 2])


def bore_wall(config: ChannelHead, bore: BoreConfig) -> tuple[Solid, ...]:
    """The wall around a bore: a collar where it meets the bowl (its face on the bowl's
    surface, reaching ``COLLAR`` m past the mouth), then the conical portion, if any, and
    the cylindrical one, to the bore's flat outer end."""
    mouth, r_mouth = bore_mouth(config, bore), bore.mouth_radius
    collar = bore_panels(
        config, bore, (r_mouth, r_mouth + bore.wall_thickness), None, mouth + COLLAR
    )
    stations = _stations(config, bore)
    walls = [
        frustum_panels(config, bore, a, b) for a, b in zip(stations, stations[1:], strict=False)
    ]
    return collar + sum(walls, ())


def _stations(config: ChannelHead, bore: BoreConfig) -> list[tuple[float, float]]:
    """Where a bore's wall changes, from its mouth to its outer end: (s, r), the distance
    (m) from the bowl centre along the axis and the bore's radius (m) there."""
    mouth, r = bore_mouth(config, bore), 0.5 * bore.bore_diameter
    stations = [(mouth, bore.mouth_radius)]
    if bore.cone is not None:
        stations.append((mouth + bore.cone.length, r))
    stations.append((bore_outer_end(config, bore), r))
    return stations
