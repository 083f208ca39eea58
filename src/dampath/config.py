"""Loading YAML into typed, validated configuration objects.

Every configuration model derives from :class:`Model`, which forbids unknown keys and freezes
the object. :func:`load_yaml` turns any validation failure into one :class:`ConfigError` line
that names the field (dotted path) and the offending value.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, TypeVar

import pydantic
import yaml

from dampath.errors import ConfigError, short

T = TypeVar("T", bound="Model")


class Model(pydantic.BaseModel):
    """Base of the configuration models: unknown keys are errors, objects are immutable."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True)


#: Bounds of what a configuration file may hold: bytes, nesting depth, and values after
#: YAML aliases are expanded (an alias bomb is refused, not expanded).
MAX_BYTES = 1_000_000
MAX_DEPTH = 32
MAX_VALUES = 100_000


class BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses documents nested deeper than ``MAX_DEPTH`` and
    mappings that repeat a key (PyYAML would keep the last one without a word)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        keys = [self.construct_object(key, deep=True) for key, _ in node.value]
        for index, key in enumerate(keys):
            if isinstance(key, str | int | float | bool) and key in keys[:index]:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} repeated", node.value[index][0].start_mark
                )
        return super().construct_mapping(node, deep)

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node:
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.YAMLError(f"nested deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def as_path(path: object) -> Path:
    """``path`` as a Path, or a ConfigError when it is no file name."""
    if not isinstance(path, str | Path):
        raise ConfigError(f"a configuration file name is needed, got {short(path)}")
    return Path(path)


def read_yaml(path: str | Path) -> dict[str, Any]:
    """The mapping at the top of a YAML file (UTF-8, at most ``MAX_BYTES``, ``MAX_DEPTH``
    levels and ``MAX_VALUES`` values with aliases expanded), or a ConfigError naming it."""
    path = as_path(path)
    try:
        with open(path, "rb") as handle:
            raw = handle.read(MAX_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read {str(path)!r}: {exc.strerror}") from exc
    if len(raw) > MAX_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_BYTES} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{path}: not UTF-8 text (byte {exc.start} is {raw[exc.start]:#04x})"
        ) from None
    try:
        data = yaml.load(text, Loader=BoundedLoader)  # noqa: S506 (a safe loader)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top, got {type(data).__name__}")
    count_values(data, str(path))
    return data


def count_values(data: object, source: str) -> None:
    """Refuse data that holds more than ``MAX_VALUES`` values once its aliases are
    expanded (counted without expanding them)."""
    seen: dict[int, int] = {}

    def size(node: object) -> int:
        if id(node) in seen:
            return seen[id(node)]
        children = (
            node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()
        )
        total = 1
        for child in children:
            total += size(child)
            if total > MAX_VALUES:
                raise ConfigError(
                    f"{source}: more than {MAX_VALUES} values (YAML aliases expanded)"
                )
        seen[id(node)] = total
        return total

    size(data)


def validate(cls: type[T], data: dict[str, Any], source: str, prefix: str = "") -> T:
    """``cls`` built from ``data``; a failure becomes one ConfigError line. ``prefix`` is
    the dotted path of ``data`` in its file (for a section validated on its own)."""
    try:
        return cls.model_validate(data)
    except pydantic.ValidationError as exc:
        raise ConfigError(f"{source}: {describe(exc, prefix)}") from None


def describe(exc: pydantic.ValidationError, prefix: str = "") -> str:
    """The first validation error as 'field a.b: message (got value)', the value quoted
    short; a check across fields (a model validator) names its fields in its message."""
    error = exc.errors(include_url=False)[0]
    field = ".".join([prefix] * bool(prefix) + [str(part) for part in error["loc"]])
    if error["type"] == "extra_forbidden":
        return f"unknown field {field!r}"
    if error["type"] == "missing":
        return f"missing field {field!r}"
    message = error["msg"].removeprefix("Value error, ")
    if isinstance(error["input"], dict | list):  # a section: its message says what is wrong
        return f"field {field!r}: {message}" if field else message
    return f"field {field!r}: {message} (got {short(error['input'])})"


def load(cls: type[T], path: str | Path) -> T:
    """``cls`` validated from the YAML file at ``path``."""
    return validate(cls, read_yaml(path), str(path))


def bounded(low: float, high: float, *, open_low: bool = False) -> Any:
    """A finite float in [low, high] (or (low, high] with ``open_low``): every numeric field
    of a configuration file is finite and within a physical range, given in its docstring."""
    lower = {"gt": low} if open_low else {"ge": low}
    return Annotated[float, pydantic.Field(**lower, le=high, allow_inf_nan=False)]


Positive = Annotated[float, pydantic.Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, pydantic.Field(ge=0.0, allow_inf_nan=False)]
Gain = bounded(0.0, 1.0, open_low=True)
#: A coordinate of a position (m) or of a configuration (rad, m) in a file: |x| <= 1000.
Coordinate = bounded(-1000.0, 1000.0)
#: An angle (rad) in a file, of a roll-pitch-yaw or a direction: |a| <= 10 rad.
Angle = bounded(-10.0, 10.0)
Vector3 = tuple[Coordinate, Coordinate, Coordinate]
Angles3 = tuple[Angle, Angle, Angle]


class WeightConfig(Model):
    """The weight matrix M of eqs. (12)-(13), diagonal: ``qdot^T M qdot`` is dimensionless.

    ``revolute`` in s^2/rad^2, ``prismatic`` in s^2/m^2, each in (0, 1e6]; ``per_joint``
    (configuration order) overrides both when given.
    """

    revolute: bounded(0.0, 1e6, open_low=True) = 1.0
    prismatic: bounded(0.0, 1e6, open_low=True) = 1.0
    per_joint: tuple[bounded(0.0, 1e6, open_low=True), ...] | None = None


class PotentialPoint(Model):
    """A point of the arm for the potential of eq. (17): ``xyz`` (m, each |x| <= 1000) in
    frame ``frame``."""

    frame: str
    xyz: Vector3 = (0.0, 0.0, 0.0)


class ObjectiveConfig(Model):
    """H of eq. (17) and its gain: ``k_h`` (1/s, in [0, 1000], scales grad H in the QP's
    linear term), the weight of 1/sqrt(det(J J^T)) (in [0, 1e6]), and ``potential_weight``
    c (m^2, in [0, 1]) of c / |P - P_dam|^2."""

    k_h: bounded(0.0, 1000.0) = 5.0
    manipulability_weight: bounded(0.0, 1e6) = 1.0
    potential_weight: bounded(0.0, 1.0) = 1e-4
    potential_points: tuple[PotentialPoint, ...] = (
        PotentialPoint(frame="link3"),
        PotentialPoint(frame="link4"),
        PotentialPoint(frame="link5"),
    )


class TaskConfig(Model):
    """Closed-loop task ``J qdot = xdot_d + gain * e`` with ``gain`` in [0, 1e4] 1/s.

    A ``target`` farther than ``max_position_error`` (m, in (0, 10]) or
    ``max_orientation_error`` (rad, in (0, pi]) from the tool's pose at q is refused: it is
    a target in another frame (the robot's base frame, say) or a jump, never one the tick
    should chase at ``gain`` times that error. The defaults leave room for a tool held back
    by an obstacle while its target goes on (docs/qp.md, "Targets")."""

    gain: bounded(0.0, 1e4) = 10.0
    max_position_error: bounded(0.0, 10.0, open_low=True) = 0.5
    max_orientation_error: bounded(0.0, math.pi, open_low=True) = 1.0


class JointLimitConfig(Model):
    """Eq. (16) on the predicted pose with a ``gain`` in (0, 1]: a tick may close at most
    that fraction of the gap to a limit.

    Velocity limits are always held: the robot model's (``Robot.velocity_limits``), or the
    lower ``velocity`` given here (rad/s or m/s, each in (0, 100], configuration order; a
    value above the model's is refused: a file may tighten a safeguard, never loosen it).

    A q outside its joint limits by at most ``recovery_band_rad`` (revolute, in [0, 0.5]
    rad) or ``recovery_band_m`` (prismatic, in [0, 0.1] m) gets a *recovery* tick: the row
    of the limit it is past asks for a return at ``recovery_speed`` times the joint's
    velocity limit (in (0, 1]), and the status says ``recovering``. Farther out, the tick
    is refused (InputError naming the joint): the robot is not where its limits say it can
    be.

    ``margin_rad`` (revolute, in [0, 0.2] rad) and ``margin_m`` (prismatic, in [0, 0.05] m)
    keep every joint that far inside its limits: the rows of eq. (16) stand at the limits
    less the margin, and a joint inside the margin is brought back out of it as from past a
    limit (at ``recovery_speed`` times its velocity limit at most, the task relaxed if it
    must), its status not ``recovering``: the hard limits stay what the checks, the
    recovery band and that status are measured from."""

    gain: Gain = 0.5
    margin_rad: bounded(0.0, 0.2) = 0.0
    margin_m: bounded(0.0, 0.05) = 0.0
    velocity: tuple[bounded(0.0, 100.0, open_low=True), ...] | None = None
    recovery_band_rad: bounded(0.0, 0.5) = 0.05
    recovery_band_m: bounded(0.0, 0.1) = 0.01
    recovery_speed: Gain = 0.5


class DistanceConfig(Model):
    """Velocity dampers ``d + dt dd/dq qdot >= d_s`` with a ``gain`` in (0, 1].

    ``safety_distance`` d_s in [0, 1] m. Every monitored pair that could be within
    ``detection_distance`` (more than d_s, at most 5 m) gets rows. Every solid within
    ``seam_band`` ([0, 0.1] m) of a monitored pair's nearest one also gets a damper: at a
    seam between two panels the nearest one changes, and a neighbour that is not held could
    come closer than d_s in one tick; the band must exceed the largest change of a distance
    in one tick (dt times the fastest point speed). ``coherence_margin`` (m, more than twice
    the band, at most 1 m) is how much nearer than the rest a pair's tracked solids must be,
    and how far a far pair must be beyond the detection distance, for the engine to skip
    them (``docs/scene.md``, "Temporal coherence")."""

    safety_distance: bounded(0.0, 1.0) = 0.02
    detection_distance: bounded(0.0, 5.0, open_low=True) = 0.10
    seam_band: bounded(0.0, 0.1) = 0.005
    coherence_margin: bounded(0.0, 1.0, open_low=True) = 0.02
    gain: Gain = 0.5

    @pydantic.model_validator(mode="after")
    def _consistent(self) -> DistanceConfig:
        if not self.coherence_margin > 2.0 * self.seam_band:
            raise ValueError(
                f"distances.coherence_margin {self.coherence_margin} m must exceed twice the "
                f"seam_band ({self.seam_band} m)"
            )
        if not self.detection_distance > self.safety_distance:
            raise ValueError(
                f"distances.detection_distance {self.detection_distance} m must exceed the "
                f"safety_distance ({self.safety_distance} m)"
            )
        return self


class SolverConfig(Model):
    """The QP backend: any installed qpsolvers backend (daqp by default; proxqp and osqp
    with the ``solvers`` extra, quadprog with the ``quadprog`` extra); the tolerance of the
    reported active set ((0, 0.01]: |z| and |mu| at or below it count as zero), the weight
    of the task's slack when it is relaxed ((0, 1e12]), and the working-set method's limit
    of BASIC solves in one tick (1 to 10000)."""

    name: str = "daqp"
    active_tolerance: bounded(0.0, 0.01, open_low=True) = 1e-7
    slack_weight: bounded(0.0, 1e12, open_low=True) = 1e6
    max_iterations: Annotated[int, pydantic.Field(ge=1, le=10_000)] = 50


class IKConfig(Model):
    """Everything a tick needs besides the robot and the scene (SI units)."""

    weights: WeightConfig = WeightConfig()
    objective: ObjectiveConfig = ObjectiveConfig()
    task: TaskConfig = TaskConfig()
    joint_limits: JointLimitConfig = JointLimitConfig()
    distances: DistanceConfig = DistanceConfig()
    solver: SolverConfig = SolverConfig()

    @classmethod
    def from_yaml(cls, path: str | Path) -> IKConfig:
        return load(cls, path)
