"""The ``dampath`` command line. The only module that knows about argv and exit codes.

Any :class:`dampath.DampathError` is printed as one line on stderr with exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np

import dampath
from dampath.distances import DistanceEngine
from dampath.errors import DampathError, RobotModelError
from dampath.robots import Robot, kaerot, to_kaerot_notation, to_urdf
from dampath.scene import Scene

BUILTIN_ROBOTS = {"kaerot": kaerot}


def load_robot(spec: str, tool_frame: str | None) -> Robot:
    """A built-in robot by name, or a URDF file path (which then needs ``tool_frame``)."""
    if spec in BUILTIN_ROBOTS:
        return BUILTIN_ROBOTS[spec]()
    if spec.endswith(".urdf"):
        if tool_frame is None:
            raise RobotModelError(f"robot {spec!r}: a URDF robot needs --tool-frame")
        return Robot.from_urdf(spec, tool_frame=tool_frame)
    names = ", ".join(BUILTIN_ROBOTS)
    raise RobotModelError(f"robot {spec!r} is neither a built-in robot ({names}) nor a .urdf file")


def _value_text(value: float, prismatic: bool) -> str:
    return f"{value * 1e3:9.2f} mm" if prismatic else f"{np.rad2deg(value):9.2f} deg"


def robot_info(robot: Robot) -> str:
    """A readable description: joints, limits in both notations, the tool frame."""
    lines = [f"robot {robot.name}: {robot.n} joints, tool frame {robot.tool_frame!r}", ""]
    kaerot_notation = robot.name == "kaerot"
    header = f"{'no.':>4} {'q idx':>5}  {'name':<10} {'type':<10} {'min (DH)':>13} {'max (DH)':>13}"
    if kaerot_notation:
        header += f" {'min (KAEROT)':>13} {'max (KAEROT)':>13}"
    lines.append(header)
    low_k = to_kaerot_notation(robot.limits.lower) if kaerot_notation else None
    high_k = to_kaerot_notation(robot.limits.upper) if kaerot_notation else None
    for k in np.argsort(robot.joint_numbers):
        prismatic = bool(robot.is_prismatic[k])
        row = (
            f"{robot.joint_numbers[k]:>4} {k:>5}  {robot.joint_names[k]:<10} "
            f"{'prismatic' if prismatic else 'revolute':<10} "
            f"{_value_text(robot.limits.lower[k], prismatic):>13} "
            f"{_value_text(robot.limits.upper[k], prismatic):>13}"
        )
        if low_k is not None and high_k is not None:
            row += (
                f" {_value_text(low_k[k], prismatic):>13} {_value_text(high_k[k], prismatic):>13}"
            )
        lines.append(row)
    tool = robot.model.frames[robot.tool_frame_id]
    parent = robot.model.names[tool.parentJoint]
    xyz = np.array2string(tool.placement.translation, precision=4, suppress_small=True)
    lines += ["", f"tool frame {robot.tool_frame!r}: in the frame of joint {parent!r}, at {xyz} m"]
    pose = robot.fk(robot.neutral())
    at_mid = np.array2string(pose[:3, 3], precision=4, suppress_small=True)
    lines.append(f"tool position at mid-range configuration: {at_mid} m (base frame)")
    return "\n".join(lines)


def scene_check(path: str, robot_spec: str) -> tuple[str, bool]:
    """A report of a scene file: its parts and the home pose's clearances; and whether the
    home pose is free of collision."""
    scene = Scene.from_yaml(path)
    robot = load_robot(robot_spec, None).placed(scene.base_pose)
    engine = DistanceEngine(robot, scene, exact_within=np.inf)
    home = scene.home(robot.n)
    report = engine.compute(home)
    lines = [f"scene {path}: {len(scene.parts)} parts", f"  {'part':<14} {'convex solids':>13}"]
    lines += [f"  {part.name:<14} {len(part.solids):>13}" for part in scene.parts]
    base = np.array2string(scene.base_pose[:3, 3], precision=3, suppress_small=True)
    size = " x ".join(f"{v:.3f}" for v in scene.payload.size)
    lines += [
        f"robot {robot.name} base at {base} m (world); payload {scene.payload.name} {size} m",
        f"home pose clearance (m), {len(engine.names)} monitored pairs:",
    ]
    for part, (pair, distance) in report.per_part(p.name for p in scene.parts).items():
        lines.append(f"  {part:<14} {distance:9.4f}  ({pair})")
    pair, distance = report.minimum()
    free = distance > 0.0
    verdict = "free of collision" if free else "IN COLLISION"
    lines.append(f"home pose {verdict}: nearest pair {pair} at {distance:.4f} m")
    return "\n".join(lines), free


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dampath", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"dampath {dampath.__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    robot = commands.add_parser("robot", help="inspect a robot model")
    robot_commands = robot.add_subparsers(dest="robot_command", required=True)
    for name, text in (("info", "joints, limits and tool frame"), ("urdf", "print as URDF")):
        sub = robot_commands.add_parser(name, help=text)
        sub.add_argument("robot", help="kaerot, or a path to a .urdf file")
        sub.add_argument("--tool-frame", help="tool frame name (URDF robots)")
    scene = commands.add_parser("scene", help="inspect a scene file")
    scene_commands = scene.add_subparsers(dest="scene_command", required=True)
    check = scene_commands.add_parser("check", help="validate; print parts and home clearance")
    check.add_argument("path", help="scene YAML file, e.g. configs/channel_head.yaml")
    check.add_argument("--robot", default="kaerot", help="built-in robot (default: kaerot)")
    return parser


def run(args: argparse.Namespace) -> tuple[str, int]:
    """Execute the parsed command; return what it prints and the exit code."""
    if args.command == "robot":
        robot = load_robot(args.robot, args.tool_frame)
        text = robot_info(robot) if args.robot_command == "info" else to_urdf(robot).rstrip()
        return text, 0
    if args.command == "scene":
        text, free = scene_check(args.path, args.robot)
        return text, 0 if free else 1
    raise AssertionError(f"unhandled command {args.command}")  # argparse rejects others


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        text, code = run(args)
    except DampathError as exc:
        print(f"dampath: error: {exc}", file=sys.stderr)
        return 2
    print(text)
    return code


if __name__ == "__main__":
    sys.exit(main())
