"""The 8-dof KAEROT: a 7-dof arm (Table 1, modified DH) on a 1-dof prismatic platform.

The chain, from the robot base frame {B} to the tool:

    {B} --platform (prismatic along ``platform_axis``, q8 in [0, 0.5] m)--> carriage
        --``mount`` (fixed)--> {0} --joints 1..7 (Table 1)--> {7} --``tool`` (fixed)--> tool

Each arm joint i sits at ``RotX(alpha_{i-1}) TransX(a_{i-1}) TransZ(d_i)`` from frame i-1 and
turns about its own z axis (Craig's modified DH). Pinocchio's configuration vector holds
``[q8 (platform), q1, ..., q7]``; ``Robot.joint_numbers`` is ``[8, 1, 2, ..., 7]``.

The platform axis, the mount, the tool frame and the link radii are not in the paper: the
defaults below are documented in ``docs/robot.md`` and all of them are arguments of
:func:`kaerot`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin

from dampath.errors import RobotModelError
from dampath.robots.robot import Robot

#: Table 1, one row per arm joint i = 1..7: (alpha_{i-1} [deg], a_{i-1} [mm], d_i [mm]).
DH_TABLE_MM_DEG = (
    (0.0, 0.0, 0.0),
    (90.0, 279.5, 0.0),
    (0.0, 689.3, 0.0),
    (0.0, 482.6, 0.0),
    (-90.0, 133.6, 0.0),
    (-90.0, 0.0, 375.0),
    (90.0, 0.0, 0.0),
)

#: Table 2, DH column: (min, max) of arm joints 1..7 in deg, then the platform in mm.
DH_LIMITS_DEG = (
    (-135.00, 135.00),
    (-156.68, 113.32),
    (-158.32, 111.68),
    (-90.00, 90.00),
    (-180.00, 0.00),
    (-180.00, 0.00),
    (0.00, 180.00),
)
PLATFORM_LIMITS_MM = (0.0, 500.0)

#: Table 2, KAEROT notation minus DH notation, per arm joint 1..7 (deg); the platform has none.
#: Read off both columns (min and max agree): theta_KAEROT = theta_DH + offset.
KAEROT_NOTATION_OFFSETS_DEG = (0.0, 9.5, -9.5, 0.0, 90.0, 90.0, -90.0)

#: Link names of the built model, in chain order (the platform's moving part is the carriage).
LINK_NAMES = ("carriage",) + tuple(f"link{i}" for i in range(1, 8))
JOINT_NAMES = ("platform",) + tuple(f"joint{i}" for i in range(1, 8))
JOINT_NUMBERS = (8, 1, 2, 3, 4, 5, 6, 7)


def per_link(*values: float) -> dict[str, float]:
    """One value per link, in chain order (``LINK_NAMES``: the carriage, then links 1..7)."""
    return dict(zip(LINK_NAMES, values, strict=True))


@dataclass(frozen=True)
class KaerotOptions:
    """The parts of the KAEROT that the paper does not give (SI units).

    - ``platform_axis``: unit direction of the prismatic platform in the base frame.
    - ``mount_xyz`` (m), ``mount_rpy`` (rad): pose of arm frame {0} on the carriage.
    - ``tool_xyz`` (m), ``tool_rpy`` (rad): pose of the tool (nozzle-dam grip point) in {7}.
    - ``link_radius`` (m): radius of the capsule around each link, an estimate.
    - ``gripper_size`` (m, x y z in the tool frame) and ``gripper_tip`` (m along tool z past
      the tool point): the box that encloses the gripper's open jaws, ESTIMATES. Its far
      face is the tip; link 7's capsule runs from {7} to the centre of its near face (the
      palm). With a plan's grip pad of 20 mm the tip stays 5 mm off the plate's face, so a
      plate just let go of, or about to be taken, is checked like any other part
      (``docs/robot.md``, "The gripper").
    - ``joint_speed`` (rad/s, joints 1..7) and ``platform_speed`` (m/s): the velocity
      limits, estimates (``docs/robot.md``, "Velocity limits").
    - ``link_mass`` (kg): each link's mass, uniform along its capsule's axis; ESTIMATES
      (``docs/robot.md``, "Loads").
    - ``joint_effort`` (N m, joints 1..7) and ``platform_effort`` (N): what each drive holds,
      Pinocchio's effort limits; ESTIMATES: the largest static torque over 20,000 random
      configurations holding the 26 kg centre segment, times 1.25, rounded up to 10
      (joint 1's axis is vertical: gravity puts no torque on it; 150 N m for its
      accelerations) (``docs/robot.md``, "Loads").
    """

    platform_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    mount_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mount_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tool_xyz: tuple[float, float, float] = (0.0, 0.0, 0.25)
    tool_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    link_radius: dict[str, float] = field(
        default_factory=lambda: per_link(0.10, 0.08, 0.07, 0.06, 0.05, 0.05, 0.05, 0.04)
    )
    gripper_size: tuple[float, float, float] = (0.07, 0.03, 0.10)
    gripper_tip: float = 0.015
    joint_speed: tuple[float, ...] = (1.5, 1.5, 1.5, 1.5, 2.0, 2.0, 2.0)
    platform_speed: float = 0.5
    link_mass: dict[str, float] = field(
        default_factory=lambda: per_link(20.0, 8.0, 10.0, 8.0, 5.0, 4.0, 3.0, 5.0)
    )
    joint_effort: tuple[float, ...] = (150.0, 1010.0, 550.0, 280.0, 210.0, 130.0, 80.0)
    platform_effort: float = 1100.0

    def __post_init__(self) -> None:
        for name in ("mount_xyz", "mount_rpy", "tool_xyz", "tool_rpy"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.isfinite(value).all():
                raise RobotModelError(f"{name} must be 3 finite numbers, got {getattr(self, name)}")
        size = np.asarray(self.gripper_size, dtype=float)
        if size.shape != (3,) or not np.all(np.isfinite(size) & (size > 0.0) & (size < 1.0)):
            raise RobotModelError(f"gripper_size must be 3 lengths in (0, 1) m, got {size}")
        if not -0.5 < self.gripper_tip < 0.5:
            raise RobotModelError(f"gripper_tip must be in (-0.5, 0.5) m, got {self.gripper_tip}")
        axis = np.asarray(self.platform_axis, dtype=float)
        if axis.shape != (3,) or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) < 1e-9:
            raise RobotModelError(f"platform_axis must be a non-zero 3-vector, got {axis}")
        for link, radius in self.link_radius.items():
            if link not in LINK_NAMES:
                raise RobotModelError(f"link_radius: unknown link {link!r}, expected {LINK_NAMES}")
            if not 0.0 < radius < 1.0:
                raise RobotModelError(f"link_radius.{link} must be in (0, 1) m, got {radius}")
        for link, mass in self.link_mass.items():
            if link not in LINK_NAMES or not 0.0 <= mass < 1000.0:
                raise RobotModelError(
                    f"link_mass.{link}: a link of {LINK_NAMES} and a mass in [0, 1000) kg, "
                    f"got {mass}"
                )
        efforts = self.effort_limits()
        if efforts.shape != (8,) or not np.all(np.isfinite(efforts) & (efforts > 0.0)):
            raise RobotModelError(
                f"joint_effort (7 values, N m) and platform_effort (N) must be finite and > 0, "
                f"got {self.joint_effort} and {self.platform_effort}"
            )
        speeds = np.asarray((self.platform_speed, *self.joint_speed), dtype=float)
        if speeds.shape != (8,) or not np.all(np.isfinite(speeds) & (speeds > 0.0)):
            raise RobotModelError(
                f"joint_speed (7 values, rad/s) and platform_speed (m/s) must be finite and "
                f"> 0, got {self.joint_speed} and {self.platform_speed}"
            )

    def effort_limits(self) -> np.ndarray:
        """The effort limits in configuration order ``[q8, q1..q7]`` (N, N m)."""
        return np.array((self.platform_effort, *self.joint_effort), dtype=float)

    def velocity_limits(self) -> np.ndarray:
        """The velocity limits in configuration order ``[q8, q1..q7]`` (m/s, rad/s)."""
        return np.array((self.platform_speed, *self.joint_speed), dtype=float)

    def unit_platform_axis(self) -> np.ndarray:
        axis = np.asarray(self.platform_axis, dtype=float)
        return axis / np.linalg.norm(axis)


def dh_placement(alpha: float, a: float, d: float) -> pin.SE3:
    """Modified-DH fixed part ``RotX(alpha) TransX(a) TransZ(d)`` (rad, m)."""
    rot = pin.utils.rotate("x", alpha)
    return pin.SE3(rot, np.array([a, 0.0, 0.0]) + rot @ np.array([0.0, 0.0, d]))


def dh_table_si() -> np.ndarray:
    """Table 1 in SI: array ``(7, 3)`` of (alpha_{i-1} [rad], a_{i-1} [m], d_i [m])."""
    table = np.array(DH_TABLE_MM_DEG)
    return np.column_stack([np.deg2rad(table[:, 0]), table[:, 1] / 1e3, table[:, 2] / 1e3])


def limits_si() -> tuple[np.ndarray, np.ndarray]:
    """Table 2 DH limits in configuration order ``[q8, q1..q7]`` (m, rad)."""
    arm = np.deg2rad(np.array(DH_LIMITS_DEG))
    platform = np.array(PLATFORM_LIMITS_MM) / 1e3
    table = np.vstack([platform, arm])
    return table[:, 0].copy(), table[:, 1].copy()


def kaerot_notation_offsets() -> np.ndarray:
    """``theta_KAEROT - theta_DH`` in configuration order (rad; 0 for the platform)."""
    return np.concatenate([[0.0], np.deg2rad(KAEROT_NOTATION_OFFSETS_DEG)])


def to_kaerot_notation(q: np.ndarray) -> np.ndarray:
    """Joint values in the robot's own notation (Table 2, left column) from DH values."""
    return np.asarray(q, dtype=float) + kaerot_notation_offsets()


def from_kaerot_notation(q_kaerot: np.ndarray) -> np.ndarray:
    """DH joint values from the robot's own notation."""
    return np.asarray(q_kaerot, dtype=float) - kaerot_notation_offsets()


def kaerot(options: KaerotOptions | None = None) -> Robot:
    """Build the KAEROT as a :class:`Robot` from Tables 1 and 2 (SI units)."""
    options = options or KaerotOptions()
    model = build_model(options)
    return Robot(model, build_geometry(model, options), "tool", JOINT_NUMBERS, "kaerot")


def build_model(options: KaerotOptions) -> pin.Model:
    """The Pinocchio kinematic model; frames ``carriage``, ``link1..7`` and ``tool``."""
    model = pin.Model()
    model.name = "kaerot"
    lower, upper = limits_si()
    speed, effort = options.velocity_limits(), options.effort_limits()
    platform = pin.JointModelPrismaticUnaligned(options.unit_platform_axis())
    joint_models = [platform] + [pin.JointModelRZ() for _ in range(7)]
    mount = pin.SE3(pin.rpy.rpyToMatrix(*options.mount_rpy), np.array(options.mount_xyz))
    placements = [pin.SE3.Identity()]
    for k, (alpha, a, d) in enumerate(dh_table_si()):
        placement = dh_placement(alpha, a, d)
        placements.append(mount * placement if k == 0 else placement)
    parent, previous_frame = 0, 0
    for k, (joint_model, placement) in enumerate(zip(joint_models, placements, strict=True)):
        parent = model.addJoint(
            parent,
            joint_model,
            placement,
            JOINT_NAMES[k],
            np.array([effort[k]]),  # N or N m: what the drive holds (the loads' check)
            np.array([speed[k]]),  # velocity limit, m/s or rad/s
            np.array([lower[k]]),
            np.array([upper[k]]),
        )
        joint_frame = model.addJointFrame(parent, previous_frame)
        previous_frame = model.addBodyFrame(LINK_NAMES[k], parent, pin.SE3.Identity(), joint_frame)
    tool = pin.SE3(pin.rpy.rpyToMatrix(*options.tool_rpy), np.array(options.tool_xyz))
    flange = model.getFrameId("link7")
    model.addFrame(pin.Frame("tool", parent, flange, tool, pin.FrameType.OP_FRAME))
    for k, (link, (p0, p1)) in enumerate(link_segments(model, options).items()):
        inertia = rod_inertia(options.link_mass.get(link, 0.0), p0, p1)
        model.appendBodyToJoint(k + 1, inertia, pin.SE3.Identity())
    return model


def rod_inertia(mass: float, p0: np.ndarray, p1: np.ndarray) -> pin.Inertia:
    """A uniform thin rod of ``mass`` (kg) from ``p0`` to ``p1`` (m, joint frame)."""
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    rotation = np.eye(3)
    if length > 1e-9:
        rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis).matrix()
    local = np.diag([mass * length**2 / 12, mass * length**2 / 12, 0.0])
    return pin.Inertia(mass, 0.5 * (p0 + p1), rotation @ local @ rotation.T)


def link_segments(model: pin.Model, options: KaerotOptions) -> dict[str, tuple[np.ndarray, ...]]:
    """Per link, the two end points (m, in the link's own joint frame) of its capsule axis.

    A link runs from its joint origin to the origin of the next joint; the last link (7)
    runs to the tool point. The carriage carries the vertical column up to arm frame {0}.
    """
    segments: dict[str, tuple[np.ndarray, ...]] = {}
    for k, link in enumerate(LINK_NAMES):
        joint_id = k + 1
        if joint_id < model.njoints - 1:
            end = model.jointPlacements[joint_id + 1].translation
        else:
            end = np.array(options.tool_xyz)
        segments[link] = (np.zeros(3), np.array(end, dtype=float))
    return segments


def capsule_between(
    p0: np.ndarray, p1: np.ndarray, radius: float
) -> tuple[coal.ShapeBase, pin.SE3]:
    """The coal capsule of ``radius`` (m) whose axis joins ``p0`` and ``p1``, and its placement.

    Coal's capsule lies along its local z axis, centred at its origin; when the two points
    coincide the capsule degenerates into a sphere, which is what is returned then.
    """
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    centre = 0.5 * (p0 + p1)
    if length < 1e-9:
        return coal.Sphere(radius), pin.SE3(np.eye(3), centre)
    rot = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis).matrix()
    return coal.Capsule(radius, length), pin.SE3(rot, centre)


def gripper_box(options: KaerotOptions) -> tuple[coal.Box, pin.SE3, np.ndarray]:
    """The gripper's box, its placement in {7}, and the palm (3,): the centre of its near
    face in {7} (m), where link 7's capsule ends."""
    tool = pin.SE3(pin.rpy.rpyToMatrix(*options.tool_rpy), np.array(options.tool_xyz))
    size = np.asarray(options.gripper_size, dtype=float)
    centre = tool.act(np.array([0.0, 0.0, options.gripper_tip - 0.5 * size[2]]))
    palm = tool.act(np.array([0.0, 0.0, options.gripper_tip - size[2]]))
    return coal.Box(*size), pin.SE3(tool.rotation, centre), palm


def build_geometry(model: pin.Model, options: KaerotOptions) -> pin.GeometryModel:
    """Collision capsules, one per link, sized from the link lengths (radii are estimates),
    link 7's ending at the palm, and the gripper's box on joint 7 (``gripper``)."""
    geometry = pin.GeometryModel()
    jaws, jaws_placement, palm = gripper_box(options)
    for k, (link, (p0, p1)) in enumerate(link_segments(model, options).items()):
        end = palm if link == LINK_NAMES[-1] else p1
        shape, placement = capsule_between(p0, end, options.link_radius[link])
        frame = model.getFrameId(link)
        geometry.addGeometryObject(pin.GeometryObject(link, k + 1, frame, placement, shape))
    flange = model.getFrameId(LINK_NAMES[-1])
    geometry.addGeometryObject(
        pin.GeometryObject("gripper", len(LINK_NAMES), flange, jaws_placement, jaws)
    )
    return geometry
