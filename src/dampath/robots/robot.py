"""The robot model: Pinocchio kinematics, joint limits and collision shapes of the links.

Conventions (SI throughout):

- ``q`` is a vector of shape ``(n,)`` in the order of Pinocchio's configuration vector, in rad
  for revolute joints and m for prismatic ones.
- ``joint_numbers[k]`` is the paper's number of the joint stored at ``q[k]`` (for the KAEROT,
  arm joints 1..7 and the platform 8; for any other robot 1..n in configuration order). Joint
  number ``i`` owns the limit constraints of eq. (16): id ``2i-1`` (lower) and ``2i`` (upper).
- Two frames, named in every method: the robot's own *base* frame, and the *world* of a
  scene, where a placed robot (:meth:`Robot.placed`, as every solver holds one) has its base
  at ``base_pose``. ``fk_base`` and ``jacobian_base`` are in the base frame, for any robot;
  ``fk`` and ``jacobian`` are in the world, the frame of a solver's targets, and only a
  placed robot has them (an unplaced one has no world: RobotModelError).
- Poses are 4x4 homogeneous matrices of the tool frame (m). Jacobians are ``6 x n`` at the
  tool origin, aligned with the frame they are in, rows ``[linear (m/s); angular (rad/s)]``
  per unit joint velocity.
- ``velocity_limits`` (n,) rad/s or m/s: the model's (a URDF's ``<limit velocity>``; the
  KAEROT's estimates, docs/robot.md), finite and > 0; every solver keeps qdot within them.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import coal
import numpy as np
import pinocchio as pin

from dampath.errors import ConfigError, InputError, RobotModelError, as_pose, as_vector


@dataclass(frozen=True)
class JointBounds:
    """Joint position limits, arrays of shape ``(n,)`` in configuration order (rad or m)."""

    lower: np.ndarray
    upper: np.ndarray


class Robot:
    """A serial robot with 1-dof joints, a tool frame and collision shapes.

    Build one with :func:`dampath.robots.kaerot` or :meth:`Robot.from_urdf`.
    """

    def __init__(
        self,
        model: pin.Model,
        geometry: pin.GeometryModel,
        tool_frame: str,
        joint_numbers: Sequence[int] | None = None,
        name: str | None = None,
    ) -> None:
        _check_one_dof_joints(model)
        if model.nq == 0:
            raise RobotModelError(f"robot {model.name!r} has no joints to move")
        if not isinstance(tool_frame, str) or not tool_frame:
            raise RobotModelError(f"tool_frame must be a frame name, got {tool_frame!r}")
        if not model.existFrame(tool_frame):
            frames = ", ".join(f.name for f in model.frames)
            raise RobotModelError(
                f"tool_frame {tool_frame!r} is not a frame of the model: {frames}"
            )
        self.model = model
        self.data = model.createData()
        self.geometry = geometry
        self.name = name or model.name
        self.tool_frame = tool_frame
        self.tool_frame_id = model.getFrameId(tool_frame)
        if model.frames[self.tool_frame_id].parentJoint == 0:
            raise RobotModelError(
                f"tool_frame {tool_frame!r} is fixed to the base: no joint moves it"
            )
        self.n = model.nq
        numbers = list(range(1, self.n + 1)) if joint_numbers is None else list(joint_numbers)
        if sorted(numbers) != list(range(1, self.n + 1)):
            raise RobotModelError(
                f"joint_numbers must be a permutation of 1..{self.n}, got {numbers}"
            )
        self.joint_numbers = np.array(numbers, dtype=int)
        self.joint_names = [model.names[j] for j in range(1, model.njoints)]
        self.is_prismatic = np.array(
            [model.joints[j].shortname().startswith("JointModelP") for j in range(1, model.njoints)]
        )
        self.limits = JointBounds(model.lowerPositionLimit.copy(), model.upperPositionLimit.copy())
        lower, upper = self.limits.lower, self.limits.upper
        bad = np.flatnonzero(~(np.isfinite(lower) & np.isfinite(upper) & (lower < upper)))
        if bad.size:
            k = int(bad[0])
            raise RobotModelError(
                f"joint {self.joint_names[k]!r} needs finite position limits with lower < "
                f"upper, got [{lower[k]}, {upper[k]}]"
            )
        self.velocity_limits = np.array(model.velocityLimit, dtype=float)
        bad = np.flatnonzero(~(np.isfinite(self.velocity_limits) & (self.velocity_limits > 0)))
        if bad.size:
            k = int(bad[0])
            raise RobotModelError(
                f"joint {self.joint_names[k]!r} needs a finite velocity limit > 0 "
                f"{self.unit(k)}/s (a URDF's <limit velocity=...>), got "
                f"{self.velocity_limits[k]}"
            )
        #: The base's pose in the world (4x4, m), None for a robot not placed in one.
        self.base_pose: np.ndarray | None = None
        self._to_base = np.eye(4)  # the model's frame to the base frame
        self._origin = (model, geometry)  # the unplaced model, which placed() starts from
        self._lock = threading.Lock()  # fk and jacobian share self.data

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        tool_frame: str,
        package_dirs: Sequence[str | Path] = (),
        joint_numbers: Sequence[int] | None = None,
        name: str | None = None,
        cylinders_as_capsules: bool = False,
        locked_joints: Sequence[str] = (),
    ) -> Robot:
        """Load a fixed-base robot and its collision geometry from a URDF file.

        ``package_dirs`` are searched for ``package://`` meshes (default: the file's folder).
        With ``cylinders_as_capsules``, every collision cylinder becomes the capsule of the
        same radius and axis length, as :func:`dampath.robots.to_urdf` writes capsules.
        ``locked_joints`` are fixed at the middle of their range (a gripper's fingers, say);
        a mimic joint is accepted only when it and the joint it mimics are both locked.
        """
        if not isinstance(path, str | Path):
            raise RobotModelError(f"URDF path must be a file name, got {path!r}")
        path = Path(path)
        if not path.is_file():
            raise RobotModelError(f"URDF file {str(path)!r} does not exist")
        locked = list(locked_joints)
        check_urdf(path, locked)
        dirs = [str(d) for d in package_dirs] or [str(path.parent)]
        try:
            model = pin.buildModelFromUrdf(str(path))
            geometry = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION, package_dirs=dirs)
        except (RuntimeError, ValueError) as exc:
            raise RobotModelError(f"cannot load URDF {str(path)!r}: {exc}") from exc
        if locked:
            model, geometry = _lock(model, geometry, locked)
        if cylinders_as_capsules:
            for obj in geometry.geometryObjects:
                if isinstance(obj.geometry, coal.Cylinder):
                    obj.geometry = coal.Capsule(obj.geometry.radius, 2 * obj.geometry.halfLength)
        return cls(model, geometry, tool_frame, joint_numbers, name or model.name)

    def unit(self, k: int) -> str:
        """The unit of ``q[k]``: "m" for a prismatic joint, "rad" for a revolute one."""
        return "m" if self.is_prismatic[k] else "rad"

    def placed(self, base_pose: object) -> Robot:
        """A copy of this robot whose base stands at ``base_pose`` (4x4 rigid transform, m)
        in the world: its model, collision placements, ``fk`` and ``jacobian`` are in the
        world frame. A placed robot placed again stands at the new pose (not composed)."""
        pose = as_pose("base_pose", base_pose)
        origin, geometry_origin = self._origin
        base = pin.SE3(pose)
        model = origin.copy()
        for j in range(1, model.njoints):
            if model.parents[j] == 0:
                model.jointPlacements[j] = base * model.jointPlacements[j]
        geometry = geometry_origin.copy()
        for obj in geometry.geometryObjects:
            if obj.parentJoint == 0:
                obj.placement = base * obj.placement
        robot = Robot(model, geometry, self.tool_frame, self.joint_numbers, self.name)
        robot.base_pose, robot._to_base, robot._origin = pose, np.linalg.inv(pose), self._origin
        return robot

    def check_q(self, q: object) -> np.ndarray:
        """Return ``q`` as a finite vector of shape ``(n,)`` (rad and m; any real array,
        copied into dampath's layout when needed) or raise :class:`InputError`."""
        return as_vector("q", q, self.n)

    def check_within_limits(self, q: object, field: str) -> np.ndarray:
        """``q`` as a configuration of this robot inside its joint limits, or a ConfigError
        naming ``field`` and the first joint outside them."""
        try:
            values = as_vector(field, q, self.n)
        except InputError as exc:
            raise ConfigError(str(exc)) from None
        outside = np.flatnonzero((values < self.limits.lower) | (values > self.limits.upper))
        if outside.size:
            k = int(outside[0])
            raise ConfigError(
                f"{field}: {self.joint_names[k]} = {values[k]:.6g} is outside its limits "
                f"[{self.limits.lower[k]:.6g}, {self.limits.upper[k]:.6g}]"
            )
        return values

    def joint_index(self, number: int) -> int:
        """Position in ``q`` of the joint with the paper's number ``number`` (1..n)."""
        matches = np.flatnonzero(self.joint_numbers == number)
        if matches.size != 1:
            raise RobotModelError(f"joint number {number} is not in 1..{self.n}")
        return int(matches[0])

    def _model_pose(self, q: object, frame: str) -> np.ndarray:
        """4x4 pose of ``frame`` in the model's own frame (the world of a placed robot)."""
        if not self.model.existFrame(frame):
            raise RobotModelError(f"frame {frame!r} is not a frame of {self.name}")
        q = self.check_q(q)
        frame_id = self.model.getFrameId(frame)
        with self._lock:
            pin.forwardKinematics(self.model, self.data, q)
            return pin.updateFramePlacement(self.model, self.data, frame_id).homogeneous.copy()

    def _model_jacobian(self, q: object) -> np.ndarray:
        """The tool Jacobian (6, n) aligned with the model's own frame."""
        q = self.check_q(q)
        with self._lock:
            jac = pin.computeFrameJacobian(
                self.model, self.data, q, self.tool_frame_id, pin.LOCAL_WORLD_ALIGNED
            )
            return jac.reshape(6, self.n).copy()  # a one-dof model's comes as (6,)

    def _world(self, what: str) -> None:
        """RobotModelError for a world-frame query of a robot that stands in no world."""
        if self.base_pose is None:
            raise RobotModelError(
                f"{what} is in the world frame, and {self.name} is not placed in one: "
                f"{what}_base(q) gives it in the robot's base frame; a solver's ik.{what}(q) "
                "in the world frame of its targets"
            )

    def frame_pose_base(self, q: object, frame: str) -> np.ndarray:
        """4x4 pose of ``frame`` in the robot's base frame at ``q`` (m)."""
        return self._to_base @ self._model_pose(q, frame)

    def fk_base(self, q: object) -> np.ndarray:
        """4x4 pose of the tool frame in the robot's base frame at ``q`` (m)."""
        return self.frame_pose_base(q, self.tool_frame)

    def jacobian_base(self, q: object) -> np.ndarray:
        """Tool Jacobian (6, n) at the tool origin, aligned with the base frame, rows
        [linear (m/s); angular (rad/s)] per unit joint velocity."""
        jac = self._model_jacobian(q)
        rotation = self._to_base[:3, :3]
        return np.vstack([rotation @ jac[:3], rotation @ jac[3:]])

    def frame_pose(self, q: object, frame: str) -> np.ndarray:
        """4x4 pose of ``frame`` in the world at ``q`` (m); a placed robot only."""
        self._world("frame_pose")
        return self._model_pose(q, frame)

    def fk(self, q: object) -> np.ndarray:
        """4x4 pose of the tool frame in the world at ``q`` (m), the frame of a solver's
        ``target``; a placed robot only (:meth:`fk_base` for any)."""
        self._world("fk")
        return self._model_pose(q, self.tool_frame)

    def jacobian(self, q: object) -> np.ndarray:
        """Tool Jacobian (6, n) at the tool origin, world-aligned, rows [linear; angular];
        a placed robot only (:meth:`jacobian_base` for any)."""
        self._world("jacobian")
        return self._model_jacobian(q)

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """A configuration drawn uniformly inside the joint limits."""
        return rng.uniform(self.limits.lower, self.limits.upper)

    def neutral(self) -> np.ndarray:
        """The middle of the joint ranges."""
        return 0.5 * (self.limits.lower + self.limits.upper)

    def by_kind(self, revolute: float, prismatic: float) -> np.ndarray:
        """A value per joint (n,): ``revolute`` (rad, or its unit) for each revolute joint,
        ``prismatic`` (m) for each prismatic one."""
        return np.where(self.is_prismatic, prismatic, revolute)


#: The largest URDF file read (bytes).
MAX_URDF_BYTES = 20_000_000


def _lock(model: pin.Model, geometry: pin.GeometryModel, names: list[str]) -> tuple:
    """The model and geometry with the joints ``names`` fixed at the middle of their range."""
    missing = [n for n in names if not model.existJointName(n)]
    if missing:
        raise RobotModelError(f"locked_joints: no joint {missing[0]!r} in the URDF")
    middle = 0.5 * (model.lowerPositionLimit + model.upperPositionLimit)
    middle = np.where(np.isfinite(middle), middle, 0.0)
    return pin.buildReducedModel(model, geometry, [model.getJointId(n) for n in names], middle)


def check_urdf(path: Path, locked: Sequence[str] = ()) -> None:
    """Refuse what Pinocchio would load but dampath cannot control as written: a mimic joint
    that is not locked with the joint it mimics (Pinocchio would make it independent), a
    moving joint with a zero-length axis or limits that are not finite numbers with lower <
    upper (or a negative or non-finite velocity or effort), a link that is the child of two
    joints, a collision shape whose size is not finite and > 0, an origin that is not
    finite. Each error names the joint or link."""
    if path.stat().st_size > MAX_URDF_BYTES:
        raise RobotModelError(f"URDF {str(path)!r} is larger than {MAX_URDF_BYTES} bytes")
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as exc:
        raise RobotModelError(f"URDF {str(path)!r} is not valid XML: {exc}") from None
    parents: dict[str, str] = {}
    for joint in root.iter("joint"):
        name, kind = joint.get("name", "?"), joint.get("type", "")
        where = f"URDF joint {name!r}"
        mimic = joint.find("mimic")
        if mimic is not None and not (name in locked and mimic.get("joint") in locked):
            raise RobotModelError(
                f"{where} mimics {mimic.get('joint')!r}: mimic joints are not "
                f"supported unless both are locked (locked_joints)"
            )
        child = joint.find("child")
        link = None if child is None else child.get("link")
        if link in parents:
            raise RobotModelError(
                f"URDF link {link!r} is the child of two joints, {parents[link]!r} and {name!r}"
            )
        if link is not None:
            parents[link] = name
        _check_origin(joint, where)
        axis = joint.find("axis")
        if kind in ("revolute", "continuous", "prismatic") and axis is not None:
            xyz = _numbers(axis.get("xyz", "1 0 0"))
            if xyz.shape != (3,) or not np.isfinite(xyz).all() or np.linalg.norm(xyz) < 1e-9:
                raise RobotModelError(f"{where} has axis {axis.get('xyz')!r}: not a direction")
        limit = joint.find("limit")
        if kind in ("revolute", "prismatic") and limit is not None:
            _check_limit(limit, where)
    for link in root.iter("link"):
        for collision in link.findall("collision"):
            where = f"URDF link {link.get('name', '?')!r}"
            _check_origin(collision, f"{where}, its collision")
            for shape in collision.findall("geometry/*"):
                _check_shape(shape, where)


def _numbers(text: str | None) -> np.ndarray:
    """The numbers of a URDF attribute (``"0 0 1"``); an empty array when it holds another
    word."""
    try:
        return np.array([float(v) for v in (text or "").split()])
    except ValueError:
        return np.zeros(0)


def _check_origin(element: ElementTree.Element, where: str) -> None:
    """An ``<origin>`` must have finite ``xyz`` and ``rpy`` (three numbers each)."""
    origin = element.find("origin")
    for key in ("xyz", "rpy"):
        text = None if origin is None else origin.get(key)
        if text is not None:
            values = _numbers(text)
            if values.shape != (3,) or not np.isfinite(values).all():
                raise RobotModelError(f"{where} has origin {key}={text!r}: not 3 finite numbers")


def _check_limit(limit: ElementTree.Element, where: str) -> None:
    """A moving joint's ``<limit>``: finite lower < upper (0 when left out, as URDF says),
    a velocity and an effort that are finite and >= 0."""
    values = {}
    for key in ("lower", "upper", "velocity", "effort"):
        text = limit.get(key, "0" if key in ("lower", "upper") else None)
        if text is None:
            continue
        number = _numbers(text)
        if number.shape != (1,) or not np.isfinite(number[0]):
            raise RobotModelError(f"{where} has limit {key}={text!r}: not a finite number")
        values[key] = float(number[0])
        if key in ("velocity", "effort") and values[key] < 0.0:
            raise RobotModelError(f"{where} has limit {key}={text!r}: negative")
    if not values["lower"] < values["upper"]:
        raise RobotModelError(
            f"{where} has limits lower={values['lower']:g} >= upper={values['upper']:g}"
        )


#: The size attributes of each URDF collision shape: (attribute, numbers).
SHAPE_SIZES = {
    "box": (("size", 3),),
    "cylinder": (("radius", 1), ("length", 1)),
    "capsule": (("radius", 1), ("length", 1)),
    "sphere": (("radius", 1),),
    "mesh": (("scale", 3),),
}


def _check_shape(shape: ElementTree.Element, where: str) -> None:
    """A collision shape's sizes (m; a mesh's scale) must be finite numbers > 0."""
    for key, count in SHAPE_SIZES.get(shape.tag, ()):
        text = shape.get(key)
        if text is None and shape.tag == "mesh":
            continue  # a mesh's scale is 1 when left out
        values = _numbers(text)
        if values.shape != (count,) or not (np.isfinite(values).all() and (values > 0).all()):
            raise RobotModelError(
                f"{where} has a collision {shape.tag} of {key}={text!r}: "
                f"not {count} finite number{'s' * (count > 1)} > 0"
            )


def _check_one_dof_joints(model: pin.Model) -> None:
    """dampath handles fixed-base chains of 1-dof joints (nq == nv, one coordinate each)."""
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq != 1 or joint.nv != 1:
            raise RobotModelError(
                f"joint {model.names[j]!r} ({joint.shortname()}) has nq={joint.nq}, "
                f"nv={joint.nv}: only 1-dof revolute or prismatic joints are supported"
            )
