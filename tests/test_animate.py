"""Pictures of a run: the frames drawn where forward kinematics puts the robot, the warning
colours, the GIF and MP4, the one-line errors of ``dampath animate`` (the meshes:
test_meshes.py; the frames read back: test_recording.py; the viewer page: test_viewer.py)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("meshcat", reason="the viewer extra (dampath[viewer]) is not installed")
umsgpack = pytest.importorskip("umsgpack")
Image = pytest.importorskip("PIL.Image")


from conftest import ANIMATE_FPS, scenario_copy  # noqa: E402
from dampath.animate import Renderer  # noqa: E402
from dampath.cli import main  # noqa: E402
from dampath.errors import DampathError  # noqa: E402
from dampath.recording import load_recording  # noqa: E402
from dampath.results import MARKER, PICTURES, entry, read_marker, result_folder  # noqa: E402
from dampath.scenario import Scenario  # noqa: E402
from dampath.style import JOINT_WARNING, PART_WARNING  # noqa: E402

FPS = ANIMATE_FPS


def look_at(eye: np.ndarray, target: np.ndarray, points: np.ndarray, size=(800, 600), fov=60.0):
    """Pixel (x right, y down) of world points seen by a pinhole camera, z up: written here
    again, apart from dampath.animate.Camera."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    focal = size[0] / 2 / np.tan(np.radians(fov) / 2)
    d = points - eye
    return np.stack(
        [
            size[0] / 2 + focal * (d @ right) / (d @ forward),
            size[1] / 2 - focal * (d @ up) / (d @ forward),
        ],
        axis=-1,
    )


def is_payload_yellow(rgb) -> bool:
    r, g, b = (int(v) for v in rgb)
    return r > 150 and g > 120 and b < 60 and r > g


# -- meshes ------------------------------------------------------------------------------------


# -- frames by time ----------------------------------------------------------------------------


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_gif_has_one_frame_per_fps_of_the_run_and_the_set_size(run):
    scenario = Scenario.from_yaml(json.loads((run / "summary.json").read_text())["scenario"])
    gif = Image.open(run / "animation.gif")
    assert gif.n_frames == round(scenario.path.duration * FPS) == 40
    assert gif.size == (800, 600)
    assert gif.info["duration"] == round(1000 / FPS)


def test_mp4_has_the_same_frames_where_ffmpeg_is_installed(run):
    from dampath.animate import has_mp4

    if not has_mp4():
        assert not (run / "animation.mp4").exists()
        pytest.skip("imageio-ffmpeg is not installed: no MP4 is written")
    import imageio_ffmpeg

    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(run / "animation.mp4"))
    assert frames == 40 and seconds == pytest.approx(40 / FPS, abs=0.05)
    assert Image.open(run / "frame.png").size == (800, 600)


def test_a_frame_shows_the_payload_where_the_forward_kinematics_puts_it_at_its_time(run):
    """Frame 20 (t = 4 s) has the segment's colour at the projection of its centre, which
    forward kinematics of the recorded q gives; at t = 0 the segment is elsewhere."""
    summary = json.loads((run / "summary.json").read_text())
    scenario = Scenario.from_yaml(summary["scenario"])
    robot = scenario.robot.placed(scenario.scene.base_pose)
    q = np.load(run / "trajectory.npz")["qp_q"]
    eye, target, _ = scenario.scene.builder.view()
    gif = Image.open(run / "animation.gif")
    k, t = 20, 4.0
    centre = (robot.fk(q[round(t / scenario.dt)]) @ scenario.scene.payload.placement)[:3, 3]
    x, y = np.rint(look_at(eye, target, centre)).astype(int)
    gif.seek(k)
    assert is_payload_yellow(np.asarray(gif.convert("RGB"))[y, x])
    gif.seek(0)
    assert not is_payload_yellow(np.asarray(gif.convert("RGB"))[y, x])


# -- warnings ----------------------------------------------------------------------------------


def count(image, colour, tolerance=40):
    """Pixels whose colour is a shade (0.45..1) of ``colour``."""
    pixels = np.asarray(image, dtype=float).reshape(-1, 3)
    base = np.asarray(colour, dtype=float)
    scale = pixels @ base / (base @ base)
    close = np.linalg.norm(pixels - scale[:, None] * base, axis=1) < tolerance
    return int(np.sum(close & (scale > 0.4)))


def test_warning_colours_follow_the_working_set(run):
    recording = load_recording(run, FPS)
    track = recording.tracks[0]
    renderer = Renderer(recording)
    at_limit = next(k for k, j in enumerate(track.warned_joints) if j)
    touching = next(k for k, p in enumerate(track.warned_parts) if p)
    quiet = next(k for k in range(len(track.times)) if not track.active[k])
    assert count(renderer.frame(track, at_limit), JOINT_WARNING) > 50
    assert count(renderer.frame(track, touching), PART_WARNING) > 500
    calm = renderer.frame(track, quiet)
    assert count(calm, PART_WARNING) < 20 and count(calm, JOINT_WARNING) < 20


# -- the viewer page ---------------------------------------------------------------------------


# -- errors ------------------------------------------------------------------------------------


def one_line_error(capsys, *argv) -> str:
    code = main(list(argv))
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and err.startswith("dampath: error: "), err
    return err


def test_pictures_without_the_viewer_extra_are_one_line_before_the_run(
    tmp_path, capsys, monkeypatch
):
    monkeypatch.setitem(__import__("sys").modules, "dampath.animate", None)
    config = scenario_copy(tmp_path, rate_hz=50)
    err = one_line_error(capsys, "simulate", config, "--animate", "--out", str(tmp_path / "o"))
    assert "pip install 'dampath[viewer]'" in err and not (tmp_path / "o").exists()


def test_a_folder_without_a_run_is_one_line(tmp_path, capsys):
    err = one_line_error(capsys, "animate", str(tmp_path))
    assert "holds no run" in err


def test_a_run_from_another_scene_is_refused(run, tmp_path, capsys):
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    config = json.loads((copy / "summary.json").read_text())["scenario"]
    scene_file = Path(config).parent / "channel_head.yaml"
    original = scene_file.read_text()
    try:
        data = yaml.safe_load(original)
        data["geometry"]["bowl"]["inner_radius"] = 1.7
        scene_file.write_text(yaml.safe_dump(data))
        err = one_line_error(capsys, "animate", str(copy))
        assert "another scene or robot" in err
    finally:
        scene_file.write_text(original)
    with pytest.raises(DampathError, match="fps"):
        load_recording(copy, 0.0)


def test_a_picture_that_is_not_dampaths_is_one_line_and_leaves_the_files_as_they_were(
    run, tmp_path, capsys
):
    """viewer.html replaced by the user's (a folder, that even root cannot replace by a
    file): refused before anything is drawn, every file as it was, no staging left."""
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    before = {p.name: p.read_bytes() for p in copy.iterdir() if p.is_file()}
    (copy / "viewer.html").unlink()
    (copy / "viewer.html").mkdir()
    err = one_line_error(capsys, "animate", str(copy), "--fps", "2")
    assert "viewer.html there is not dampath's" in err
    after = {p.name: p.read_bytes() for p in copy.iterdir() if p.is_file()}
    assert after == {k: v for k, v in before.items() if k != "viewer.html"}
    assert sorted(p.name for p in copy.iterdir() if p.name.startswith(".")) == [MARKER]


def rewrite_arrays(folder: Path, change) -> None:
    path = folder / "trajectory.npz"
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    change(arrays)
    np.savez(path, **arrays)


def edit_text(folder: Path, name: str, change) -> None:
    path = folder / name
    path.write_bytes(change(path.read_bytes()))


def edit_summary(folder: Path, change) -> None:
    path = folder / "summary.json"
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


def set_key(data: dict, keys: tuple, value) -> None:
    for key in keys[:-1]:
        data = data[key]
    data[keys[-1]] = value


def single_array(folder: Path) -> None:
    with open(folder / "trajectory.npz", "wb") as handle:
        np.save(handle, np.zeros((401, 8)))


DAMAGES = {
    "an empty npz": (
        lambda f: (f / "trajectory.npz").write_bytes(b""),
        "trajectory.npz",
        "not an archive",
    ),
    "a truncated npz": (
        lambda f: edit_text(f, "trajectory.npz", lambda b: b[: len(b) // 2]),
        "trajectory.npz",
        "not an archive",
    ),
    "text for an npz": (
        lambda f: (f / "trajectory.npz").write_text("q"),
        "trajectory.npz",
        "not an archive",
    ),
    "one array, no archive": (single_array, "trajectory.npz", "a single array"),
    "a key missing": (
        lambda f: rewrite_arrays(f, lambda a: a.pop("qp_q")),
        "trajectory.npz",
        "no array 'qp_q'",
    ),
    "NaN in q": (
        lambda f: rewrite_arrays(f, lambda a: a["working_set_q"].__setitem__((5, 2), np.nan)),
        "trajectory.npz",
        "working_set_q holds nan at entry 42",
    ),
    "a 3-row q": (
        lambda f: rewrite_arrays(f, lambda a: a.__setitem__("qp_q", a["qp_q"][:3])),
        "trajectory.npz",
        "qp_q has shape (3, 8), not (401, 8)",
    ),
    "q as strings": (
        lambda f: rewrite_arrays(f, lambda a: a.__setitem__("qp_q", a["qp_q"].astype(str))),
        "trajectory.npz",
        "not numbers",
    ),
    "pickled objects": (
        lambda f: rewrite_arrays(f, lambda a: a.__setitem__("qp_q", a["qp_q"].astype(object))),
        "trajectory.npz",
        "not an archive",
    ),
    "NaN in a clearance": (
        lambda f: rewrite_arrays(f, lambda a: a["qp_clearance"].__setitem__(0, np.nan)),
        "trajectory.npz",
        "qp_clearance holds nan",
    ),
    "a csv not UTF-8": (
        lambda f: edit_text(f, "trajectory.csv", lambda b: b"\xff" + b),
        "trajectory.csv",
        "not a trajectory",
    ),
    "a csv column missing": (
        lambda f: edit_text(f, "trajectory.csv", lambda b: b.replace(b"active_names", b"names", 1)),
        "trajectory.csv",
        "no column 'active_names'",
    ),
    "a csv row cut short": (
        lambda f: edit_text(f, "trajectory.csv", lambda b: b[: b.rstrip().rindex(b",")]),
        "trajectory.csv",
        "line 801 is not a row",
    ),
    "csv rows missing": (
        lambda f: edit_text(f, "trajectory.csv", lambda b: b"".join(b.splitlines(True)[:-10])),
        "trajectory.csv",
        "390 ticks of working-set, not the run's 400",
    ),
    "a csv row of no method": (
        lambda f: edit_text(f, "trajectory.csv", lambda b: b.replace(b"\nqp,", b"\nxx,", 1)),
        "trajectory.csv",
        "line 2 is not a row of qp or working-set",
    ),
    "a summary not JSON": (
        lambda f: (f / "summary.json").write_text("{"),
        "summary.json",
        "not a summary dampath writes",
    ),
    "a summary that is a list": (
        lambda f: (f / "summary.json").write_text("[]"),
        "summary.json",
        "a list, not an object",
    ),
    "a summary field missing": (
        lambda f: edit_summary(f, lambda d: d.pop("scene_digest")),
        "summary.json",
        "missing field 'scene_digest'",
    ),
    "ticks as a string": (
        lambda f: edit_summary(f, lambda d: set_key(d, ("ticks",), "400")),
        "summary.json",
        "field 'ticks'",
    ),
    "NaN in a summary": (
        lambda f: edit_text(
            f, "summary.json", lambda b: b.replace(b'"ticks": 400', b'"ticks": NaN')
        ),
        "summary.json",
        "NaN is not a JSON number",
    ),
    "a method dampath has not": (
        lambda f: edit_summary(f, lambda d: set_key(d, ("methods", "magic"), {"ticks": 400})),
        "summary.json",
        "field 'methods.magic.[key]'",
    ),
    "a start clearance of null": (
        lambda f: edit_summary(f, lambda d: set_key(d, ("start", "clearance_m"), None)),
        "summary.json",
        "clearance_m is null",
    ),
}


@pytest.mark.parametrize("case", sorted(DAMAGES))
def test_a_damaged_run_folder_is_one_clean_error_per_case(run, tmp_path, capsys, case):
    """Each damage: one line naming the file and what is wrong, exit 2, nothing drawn, the
    folder as it was (no picture of a NaN, 3-row or string trajectory)."""
    damage, name, words = DAMAGES[case]
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    damage(copy)
    before = {p.name: p.read_bytes() for p in copy.iterdir()}
    err = one_line_error(capsys, "animate", str(copy), "--fps", "2")
    assert name in err and words in err, err
    assert {p.name: p.read_bytes() for p in copy.iterdir()} == before


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_animate_adds_its_pictures_to_the_manifest_and_leaves_other_files(run, tmp_path, capsys):
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    (copy / "notes.txt").write_text("mine")
    listed = read_marker(copy).files
    assert set(PICTURES) <= set(listed)  # simulate --animate: its pictures entered it too
    assert main(["animate", str(copy), "--fps", "2"]) == 0
    marker = read_marker(copy)
    assert set(marker.files) == set(listed) and (copy / "notes.txt").read_text() == "mine"
    for name, item in marker.files.items():
        assert item == entry(copy / name)
        assert name in PICTURES or item == listed[name]  # the run's files as they were
    assert marker.files["animation.gif"] != listed["animation.gif"]  # 2 fps, not 5
    assert Image.open(copy / "animation.gif").n_frames == 16  # 8 s at 2 frames per second


def test_a_folder_of_another_kind_of_run_is_refused(tmp_path, capsys):
    with result_folder(tmp_path / "job", "job") as staging:
        (staging / "summary.json").write_text("{}")
    err = one_line_error(capsys, "animate", str(tmp_path / "job"))
    assert "holds no run of dampath simulate" in err


# -- in a real browser -------------------------------------------------------------------------
