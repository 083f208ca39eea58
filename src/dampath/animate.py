"""Pictures of a run: ``viewer.html`` (an interactive 3-D page, :mod:`dampath.viewer`) and
``animation.gif`` (with ``animation.mp4`` where imageio-ffmpeg is installed): frames of the
robot, the segment and the cut-away channel head, from the model's own geometry.

A frame is drawn by the painter's algorithm (triangles far to near, each filled with PIL),
shaded by a directional light; the scene's triangles are split to at most 0.25 m so that
sorting them by depth is right. Each frame gives the method, the time, the working set by
row names and the smallest clearance; a scene part is drawn red while a distance row on it
is active, a link magenta while its joint is at a position limit.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from dampath.meshes import body_poses, part_meshes, refine
from dampath.recording import Recording, Track, check_fps, load_recording
from dampath.results import PICTURES, result_folder
from dampath.state import TickState
from dampath.style import JOINT_WARNING, PART_COLOURS, PART_WARNING, PAYLOAD, ROBOT, caption

BACKGROUND = (250, 250, 250)
LIGHT = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
#: The opacity (0..255) of the parts a view draws translucent.
TRANSLUCENT = 40
#: m: the longest triangle edge drawn (larger ones are split).
LONGEST_EDGE = 0.25


@dataclass(frozen=True)
class Camera:
    """A pinhole camera at ``eye`` looking at ``target`` (m, world), z up; horizontal field
    of view ``fov`` (rad); images of ``size`` (width, height) pixels."""

    eye: np.ndarray
    target: np.ndarray
    size: tuple[int, int] = (800, 600)
    fov: float = np.radians(60.0)

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (..., 2), x right and y down, and depths (..., m) of world
        points (..., 3)."""
        forward = (self.target - self.eye) / np.linalg.norm(self.target - self.eye)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        relative = points - self.eye
        depth = relative @ forward
        focal = 0.5 * self.size[0] / np.tan(0.5 * self.fov)
        scale = focal / np.maximum(depth, 1e-6)
        u = 0.5 * self.size[0] + scale * (relative @ right)
        v = 0.5 * self.size[1] - scale * (relative @ up)
        return np.stack([u, v], axis=-1), depth


class Renderer:
    """Frames of a recording. The scene is projected once; per frame only the robot's
    bodies are placed and projected."""

    def __init__(self, recording: Recording, size: tuple[int, int] = (800, 600)) -> None:
        self.recording = recording
        view = recording.view
        self.camera = Camera(view.eye, view.target, size)
        parts = part_meshes(recording.scenario.scene)
        self.part_names = list(parts)
        pieces = [refine(facing(m.triangles(), view.eye), LONGEST_EDGE) for m in parts.values()]
        self.scene_part = np.concatenate([np.full(len(p), k) for k, p in enumerate(pieces)])
        triangles = np.concatenate(pieces)
        self.scene_xy, depth = self.camera.project(triangles)
        self.scene_depth = depth.mean(axis=1)
        self.scene_shade = _shade(triangles)
        alpha = [TRANSLUCENT if name in view.translucent else 255 for name in self.part_names]
        self.scene_alpha = np.array(alpha)[self.scene_part]
        self.objects = recording.engine.body_objects()
        self.bodies = [(b, refine(b.mesh.triangles(), LONGEST_EDGE)) for b in recording.bodies()]
        self.state = TickState(recording.engine.robot)
        self.font = ImageFont.load_default(size=15)

    def frame(self, track: Track, k: int) -> Image.Image:
        """The image of frame ``k`` of ``track``."""
        poses = body_poses(self.state, self.objects, track.q[k])
        triangles, colours = [], []
        for (body, local), pose in zip(self.bodies, poses, strict=True):
            colour = PAYLOAD if body.payload else ROBOT
            if not body.payload and body.joint in track.warned_joints[k]:
                colour = JOINT_WARNING
            triangles.append(local @ pose[:3, :3].T + pose[:3, 3])
            colours.append(np.tile(colour, (len(local), 1)))
        body_triangles = np.concatenate(triangles)
        xy, depth = self.camera.project(body_triangles)
        warned = track.warned_parts[k]
        base = np.array(
            [
                PART_WARNING if name in warned else PART_COLOURS[i % len(PART_COLOURS)]
                for i, name in enumerate(self.part_names)
            ]
        )
        scene = base[self.scene_part] * self.scene_shade[:, None]
        robot = np.concatenate(colours) * _shade(body_triangles)[:, None]
        fill = np.c_[
            np.concatenate([scene, robot]),
            np.concatenate([self.scene_alpha, np.full(len(robot), 255)]),
        ]
        all_xy = np.concatenate([self.scene_xy, xy])
        image = self._paint(all_xy, np.concatenate([self.scene_depth, depth.mean(axis=1)]), fill)
        self._caption(image, caption(track, k))
        return image

    def _paint(self, xy: np.ndarray, depth: np.ndarray, fill: np.ndarray) -> Image.Image:
        """Triangles ``xy`` (t, 3, 2) px at ``depth`` (t,) m, filled with ``fill`` (t, 4)
        RGBA: the opaque ones far to near, then the translucent ones over them all as one
        tinted window (a cut-away lies between the eye and what it shows)."""
        seen = depth > 0.05
        clear = seen & (fill[:, 3] < 255)
        opaque = np.flatnonzero(seen & ~clear)
        order = opaque[np.argsort(-depth[opaque], kind="stable")]
        image = Image.new("RGB", self.camera.size, BACKGROUND)
        draw = ImageDraw.Draw(image)
        for polygon, colour in zip(
            xy[order].reshape(-1, 6).tolist(), fill[order, :3].astype(int).tolist(), strict=True
        ):
            draw.polygon(polygon, fill=tuple(colour))
        if clear.any():
            mask = Image.new("L", self.camera.size, 0)
            window = ImageDraw.Draw(mask)
            for polygon in xy[clear].reshape(-1, 6).tolist():
                window.polygon(polygon, fill=TRANSLUCENT)
            tint = tuple(int(v) for v in fill[clear, :3].mean(axis=0))
            image = Image.composite(Image.new("RGB", self.camera.size, tint), image, mask)
        return image

    def _caption(self, image: Image.Image, lines: list[str]) -> None:
        draw = ImageDraw.Draw(image)
        width = max(draw.textlength(line, font=self.font) for line in lines)
        draw.rectangle((4, 4, 16 + width, 10 + 18 * len(lines)), fill=(255, 255, 255))
        for i, line in enumerate(lines):
            draw.text((10, 7 + 18 * i), line, fill=(20, 20, 20), font=self.font)


def facing(triangles: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """The triangles (t, 3, 3) of outward-wound faces that face ``eye`` (m, world)."""
    normal = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    return triangles[np.einsum("ij,ij->i", normal, eye - triangles[:, 0]) > 0.0]


def _shade(triangles: np.ndarray) -> np.ndarray:
    """Two-sided Lambert shading (t,) of triangles (t, 3, 3), between 0.45 and 1."""
    normal = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    length = np.linalg.norm(normal, axis=1)
    cosine = np.abs(normal @ LIGHT) / np.where(length > 0, length, 1.0)
    return 0.45 + 0.55 * cosine


def write_gif(renderer: Renderer, path: Path, mp4: Path | None) -> None:
    """animation.gif of the first track (the QP's, when the run has both methods) at the
    recording's fps; the same frames into ``mp4`` when given."""
    recording, track = renderer.recording, renderer.recording.tracks[0]
    video = _video(mp4, renderer.camera.size, recording.fps) if mp4 is not None else None

    def quantized() -> Iterator[Image.Image]:
        for k in range(len(track.times)):
            image = renderer.frame(track, k)
            if video is not None:
                video.send(image.tobytes())
            yield image.quantize(colors=128, dither=Image.Dither.NONE)

    images = quantized()
    first = next(images)
    duration = round(1000.0 / recording.fps)
    first.save(path, format="GIF", save_all=True, append_images=images, duration=duration, loop=0)
    if video is not None:
        video.close()


def _video(path: Path, size: tuple[int, int], fps: float):
    """An imageio-ffmpeg writer of RGB frames to an H.264 MP4 at ``path``."""
    import imageio_ffmpeg

    writer = imageio_ffmpeg.write_frames(
        str(path), size, fps=fps, macro_block_size=8, output_params=["-f", "mp4"]
    )
    writer.send(None)
    return writer


def has_mp4() -> bool:
    """Whether MP4 can be written (imageio-ffmpeg and its ffmpeg are installed)."""
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return False
    return True


def write_pictures(
    folder: Path, fps: float = 25.0, size: tuple[int, int] = (800, 600), into: Path | None = None
) -> list[Path]:
    """viewer.html, frame.png (the frame at mid-run), animation.gif and animation.mp4 (where
    imageio-ffmpeg is installed) of the run in ``folder``, frames at ``fps`` per second of
    the run, ``size`` pixels, written into ``into`` (default: ``folder``); the files
    written."""
    from dampath.viewer import page

    recording = load_recording(Path(folder), fps)
    into = Path(folder) if into is None else Path(into)
    names = [into / name for name in ("viewer.html", "frame.png", "animation.gif")]
    names[0].write_text(page(recording), encoding="utf-8")
    renderer = Renderer(recording, size)
    track = recording.tracks[0]
    renderer.frame(track, len(track.times) // 2).save(names[1], format="PNG")
    mp4 = into / "animation.mp4" if has_mp4() else None
    write_gif(renderer, names[2], mp4)
    return names if mp4 is None else [*names, mp4]


def animate(folder: Path, fps: float = 25.0, size: tuple[int, int] = (800, 600)) -> list[Path]:
    """``dampath animate``: the pictures of :func:`write_pictures` added to the results
    folder of a run (``dampath simulate``), committed with its manifest
    (:func:`dampath.results.result_folder`): an earlier picture stays as it was if anything
    fails; the files written."""
    folder = Path(folder)
    check_fps(fps)
    with result_folder(folder, "simulate", adds=PICTURES) as staging:
        written = write_pictures(folder, fps, size, into=staging)
    return [folder / path.name for path in written]


__all__ = ["Camera", "Renderer", "animate", "caption", "write_gif", "write_pictures"]
