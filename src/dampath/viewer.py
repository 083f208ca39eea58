"""``viewer.html``: a run in 3-D, one self-contained page that opens offline.

The page holds meshcat's viewer (its ``main.min.js``, inlined) and meshcat commands, each
the base64 text of its msgpack bytes, decoded in the page (no request is made): the scene's
parts (the view's cut-away translucent), every method's robot (the working set's drawn translucent
over the QP's), and one animation at the recording's fps that meshcat's controls play,
pause and scrub (the Animations panel). A part has a red copy shown while a distance row on
it is active, a link a magenta copy shown while its joint is at a position limit. A caption
gives, per method, the time, the working set and the smallest clearance of the frame shown.
A job's segments are drawn apart from the robot, on the tool or at their seats as the
stages hold them, hidden before they are taken and after they are handed over. World
frame, m; meshcat's grid and axes are hidden.
"""

from __future__ import annotations

import base64
import json
from pathlib import Path

import meshcat
import meshcat.animation as animation
import meshcat.commands as commands
import meshcat.geometry as geometry
import numpy as np
import umsgpack
from meshcat.path import Path as MeshcatPath

from dampath.meshes import Mesh, body_poses, part_meshes
from dampath.recording import Recording, Track, load_job_recording
from dampath.state import TickState
from dampath.style import JOINT_WARNING, PART_COLOURS, PART_WARNING, PAYLOAD, ROBOT, caption

#: The working set's robot: colour and opacity (drawn over the QP's).
GHOST, GHOST_OPACITY = (60, 140, 230), 0.35
#: The opacity of the parts a view draws translucent (the channel head's divider plate).
CUT_AWAY_OPACITY = 0.1


def page(recording: Recording) -> str:
    """The HTML text of the viewer for ``recording``."""
    blobs = [_encode(command) for command in _commands(recording)]
    view = recording.view
    captions = [[caption(track, k) for k in range(len(track.times))] for track in recording.tracks]
    script = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    data = {"commands": blobs, "captions": captions, "fps": recording.fps}
    data |= {"eye": view.eye.tolist(), "target": view.target.tolist()}
    return (
        TEMPLATE.replace("{{title}}", f"dampath: {recording.scenario.source.name}")
        .replace("{{meshcat}}", script.read_text(encoding="utf-8"))
        .replace("{{data}}", json.dumps(data).replace("</", "<\\/"))
    )


def job_page(folder: Path, fps: float) -> str:
    """viewer.html of the job folder ``folder`` (:func:`page` of its recording at ``fps``)."""
    return page(load_job_recording(folder, fps))


def _encode(command: dict) -> str:
    return base64.b64encode(umsgpack.packb(command)).decode("ascii")


def _path(*names: str) -> MeshcatPath:
    return MeshcatPath(("meshcat", *names))


def _object(
    mesh: Mesh, colour: tuple[int, int, int], path: MeshcatPath, opacity: float = 1.0
) -> dict:
    shape = geometry.TriangularMeshGeometry(mesh.vertices, mesh.faces)
    hex_colour = (colour[0] << 16) | (colour[1] << 8) | colour[2]
    material = geometry.MeshLambertMaterial(
        color=hex_colour, opacity=opacity, transparent=opacity < 1.0
    )
    return commands.SetObject(shape, material, path).lower()


def _commands(recording: Recording) -> list[dict]:
    """Grid and axes off, the scene, the robots, the animation (in that order)."""
    out = [
        commands.SetProperty("visible", False, MeshcatPath(("Grid",))).lower(),
        commands.SetProperty("visible", False, MeshcatPath(("Axes",))).lower(),
    ]
    clips: dict[MeshcatPath, animation.AnimationClip] = {}
    warned = set().union(*(w for t in recording.tracks for w in t.warned_parts))
    frames = range(len(recording.tracks[0].times))
    for i, (name, mesh) in enumerate(part_meshes(recording.scenario.scene).items()):
        opacity = CUT_AWAY_OPACITY if name in recording.view.translucent else 1.0
        colour = PART_COLOURS[i % len(PART_COLOURS)]
        out.append(_object(mesh, colour, _path("scene", name, "normal"), opacity))
        if name in warned:
            out.append(_object(mesh, PART_WARNING, _path("scene", name, "warning"), opacity))
            shown = [any(name in t.warned_parts[k] for t in recording.tracks) for k in frames]
            _visibility(clips, _path("scene", name), shown, recording.fps)
    for index, track in enumerate(recording.tracks):
        out += _robot(recording, track, index == 0, clips)
    for piece in recording.pieces:
        out.append(_object(piece.mesh, PAYLOAD, _path("pieces", piece.name)))
        clip = clips.setdefault(
            _path("pieces", piece.name), animation.AnimationClip(fps=recording.fps)
        )
        for k, (pose, shown) in enumerate(zip(piece.poses, piece.shown, strict=True)):
            clip.set_property(k, "position", "vector3", animation.js_position(pose))
            clip.set_property(k, "quaternion", "quaternion", animation.js_quaternion(pose))
            clip.set_property(k, "visible", "bool", bool(shown))
    out.append(commands.SetAnimation(animation.Animation(clips, recording.fps), play=True).lower())
    return out


def _robot(recording: Recording, track: Track, first: bool, clips) -> list[dict]:
    """A method's bodies (the first method's solid, the others translucent), their motion
    and their joint-limit copies."""
    out = []
    objects = recording.engine.body_objects()
    state = TickState(recording.engine.robot)
    poses = np.array([body_poses(state, objects, q) for q in track.q])  # (F, B, 4, 4)
    for b, body in enumerate(recording.bodies()):
        colour = PAYLOAD if body.payload else ROBOT
        colour, opacity = (colour, 1.0) if first else (GHOST, GHOST_OPACITY)
        root = _path(track.method, body.name)
        out.append(_object(body.mesh, colour, _path(track.method, body.name, "normal"), opacity))
        clip = clips.setdefault(root, animation.AnimationClip(fps=recording.fps))
        for k, pose in enumerate(poses[:, b]):
            clip.set_property(k, "position", "vector3", animation.js_position(pose))
            clip.set_property(k, "quaternion", "quaternion", animation.js_quaternion(pose))
        at_limit = [not body.payload and body.joint in j for j in track.warned_joints]
        if any(at_limit):
            out.append(
                _object(
                    body.mesh, JOINT_WARNING, _path(track.method, body.name, "warning"), opacity
                )
            )
            _visibility(clips, root, at_limit, recording.fps)
    return out


def _visibility(clips, root: MeshcatPath, warned: list[bool], fps: float) -> None:
    """Show ``root/warning`` at the frames ``warned`` and ``root/normal`` at the others."""
    for child, shown in (("normal", [not w for w in warned]), ("warning", warned)):
        clip = clips.setdefault(root.append(child), animation.AnimationClip(fps=fps))
        for k, value in enumerate(shown):
            if k == 0 or value != shown[k - 1] or k == len(shown) - 1:
                clip.set_property(k, "visible", "bool", bool(value))


TEMPLATE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{{title}}</title>
<style>
  body { margin: 0; }
  #meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
  #caption { position: absolute; left: 8px; top: 8px; padding: 6px 10px;
             background: rgba(255, 255, 255, 0.85); font: 13px sans-serif; white-space: pre; }
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="caption"></div>
<script>{{meshcat}}</script>
<script id="dampath-data" type="application/json">{{data}}</script>
<script>
const data = JSON.parse(document.getElementById("dampath-data").textContent);
const viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
for (const text of data.commands) {
  const bytes = Uint8Array.from(atob(text), (c) => c.charCodeAt(0));
  viewer.handle_command_bytearray(bytes);
}
// The camera at the eye, orbiting the target. meshcat turns its scene so that three.js's
// y is up, and undoes the turn above its camera: the camera's frame is three.js's world,
// where a point (x, y, z) of the scene is (x, z, -y).
const yUp = ([x, y, z]) => [x, z, -y];
viewer.camera.position.set(...yUp(data.eye));
viewer.controls.target.set(...yUp(data.target));
viewer.controls.update();
viewer.set_dirty();
const captionBox = document.getElementById("caption");
function showCaption() {
  const actions = viewer.animator.actions;
  const time = actions.length ? actions[0].time : 0;
  const k = Math.min(Math.floor(time * data.fps + 1e-6), data.captions[0].length - 1);
  captionBox.textContent = data.captions.map((lines) => lines[k].join("\\n")).join("\\n\\n");
  requestAnimationFrame(showCaption);
}
showCaption();
</script>
</body>
</html>
"""
