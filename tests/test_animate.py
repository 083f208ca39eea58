"""Pictures of a run: the meshes drawn, the frames by time, the warning colours, the GIF and
the viewer page (decoded here; opened in Chromium by test_viewer_browser.py), the one-line
errors of ``dampath animate``."""

from __future__ import annotations

import base64
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("meshcat", reason="the viewer extra (dampath[viewer]) is not installed")
umsgpack = pytest.importorskip("umsgpack")
Image = pytest.importorskip("PIL.Image")

import coal  # noqa: E402

from conftest import scenario_copy  # noqa: E402
from dampath.animate import Renderer  # noqa: E402
from dampath.cli import main  # noqa: E402
from dampath.errors import DampathError  # noqa: E402
from dampath.meshes import part_meshes, refine, shape_mesh  # noqa: E402
from dampath.recording import load_recording, warnings  # noqa: E402
from dampath.results import MARKER, PICTURES, entry, read_marker, result_folder  # noqa: E402
from dampath.scenario import Scenario  # noqa: E402
from dampath.style import JOINT_WARNING, PART_WARNING  # noqa: E402

FPS = 5.0


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The nozzle-dam scenario at 50 Hz, both methods, simulated with --animate."""
    folder = tmp_path_factory.mktemp("animate")
    config = scenario_copy(folder, rate_hz=50)
    out = folder / "run"
    main(
        ["simulate", config, "--method", "both", "--animate", "--fps", str(FPS)]
        + ["--out", str(out), "--quiet", "--no-figures"]
    )
    return out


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


def test_capsule_mesh_lies_on_the_capsule_surface():
    mesh = shape_mesh(coal.Capsule(0.05, 0.4), segments=24)
    v = mesh.vertices
    nearest_axis_z = np.clip(v[:, 2], -0.2, 0.2)
    distance = np.linalg.norm(v - np.c_[np.zeros((len(v), 2)), nearest_axis_z], axis=1)
    assert np.allclose(distance, 0.05, atol=1e-12)
    assert v[:, 2].min() == pytest.approx(-0.25) and v[:, 2].max() == pytest.approx(0.25)


def test_box_mesh_encloses_the_box_volume():
    mesh = shape_mesh(coal.Box(0.2, 0.4, 0.6))
    a, b, c = np.moveaxis(mesh.triangles(), 1, 0)
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0  # divergence theorem
    assert abs(volume) == pytest.approx(0.2 * 0.4 * 0.6)


def test_refine_keeps_the_surface_and_bounds_the_edges(rng):
    triangles = rng.uniform(-2.0, 2.0, (20, 3, 3))
    pieces = refine(triangles, 0.25)

    def area(t):
        return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)

    assert area(pieces).sum() == pytest.approx(area(triangles).sum(), rel=1e-12)
    edges = np.linalg.norm(pieces - np.roll(pieces, -1, axis=1), axis=2)
    assert edges.max() <= 0.25 and len(pieces) > 20


def test_scene_meshes_are_every_part_wound_outwards(scene):
    meshes = part_meshes(scene)
    assert list(meshes) == scene.part_names
    for part in scene.parts:
        centres = np.concatenate([np.tile(s.centre, (len(s.triangles), 1)) for s in part.solids])
        a, b, c = np.moveaxis(meshes[part.name].triangles(), 1, 0)
        outward = np.einsum("ij,ij->i", np.cross(b - a, c - a), (a + b + c) / 3 - centres)
        assert np.all(outward > 0.0), part.name


# -- frames by time ----------------------------------------------------------------------------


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


def test_frames_carry_the_tick_nearest_their_time(run):
    recording = load_recording(run, FPS)
    q = np.load(run / "trajectory.npz")["working_set_q"]
    track = recording.tracks[1]
    assert track.method == "working-set"
    assert np.array_equal(track.times, np.arange(40) / FPS)
    assert np.array_equal(track.q, q[np.rint(track.times / recording.scenario.dt).astype(int)])


# -- warnings ----------------------------------------------------------------------------------


def test_warnings_name_the_parts_with_distance_rows_and_the_joints_at_limits():
    parts = {"bowl", "tube_sheet"}
    joints = {"joint4": 5, "joint7": 8}
    names = ("carriage/tube_sheet", "link3/bowl~2", "joint4/max", "joint7/+v", "dam_segment/link2")
    assert warnings(names, parts, joints) == (frozenset({"tube_sheet", "bowl"}), frozenset({5}))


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


def decoded(page: str) -> tuple[dict, list[dict]]:
    marker = '<script id="dampath-data" type="application/json">'
    start = page.index(marker) + len(marker)
    data = json.loads(page[start : page.index("</script>", start)])
    return data, [umsgpack.unpackb(base64.b64decode(text)) for text in data["commands"]]


def test_viewer_page_is_self_contained_and_holds_every_part_and_body(run):
    page = (run / "viewer.html").read_text()
    assert (
        "<script src" not in page
        and "<link " not in page
        and "fetch(" not in page.split("<script>", 2)[2]
    )
    data, commands = decoded(page)
    recording = load_recording(run, FPS)
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    opacity = {}
    for c in commands:
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/scene/"):
            opacity[c["path"]] = c["object"]["materials"][0]["opacity"]
    for part in recording.scenario.scene.part_names:
        expected = 0.1 if part == "divider_plate" else 1.0  # the cut-away, seen through
        assert opacity[f"/meshcat/scene/{part}/normal"] == expected
    for method in ("qp", "working-set"):
        for body in recording.engine.body_objects():
            assert f"/meshcat/{method}/{body.name}/normal" in objects
    assert len(data["captions"]) == 2 and len(data["captions"][0]) == 40


def test_viewer_animation_moves_the_segment_as_forward_kinematics_does(run):
    _, commands = decoded((run / "viewer.html").read_text())
    recording = load_recording(run, FPS)
    scenario = recording.scenario
    robot = scenario.robot.placed(scenario.scene.base_pose)
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    clip = clips["/meshcat/qp/dam_segment"]
    assert clip["fps"] == FPS
    position = next(t for t in clip["tracks"] if t["name"] == ".position")
    q = np.load(run / "trajectory.npz")["qp_q"]
    for key in position["keys"][::7]:
        k = int(key["time"])
        pose = robot.fk(q[round(k / FPS / scenario.dt)]) @ scenario.scene.payload.placement
        assert np.allclose(key["value"], pose[:3, 3], atol=1e-9)


def test_viewer_shows_the_warning_copies_while_rows_are_active(run):
    _, commands = decoded((run / "viewer.html").read_text())
    recording = load_recording(run, FPS)
    track = recording.tracks[0]
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    keys = clips["/meshcat/scene/tube_sheet/warning"]["tracks"][0]["keys"]
    shown = np.zeros(len(track.times), dtype=bool)
    for key, after in zip(keys, keys[1:] + [None], strict=True):
        end = len(shown) if after is None else after["time"]
        shown[key["time"] : end] = key["value"]
    expected = [any("tube_sheet" in t.warned_parts[k] for t in recording.tracks) for k in range(40)]
    assert shown.tolist() == expected and any(expected) and not all(expected)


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

CHROMIUM = next(
    (path for name in ("chromium", "chromium-browser") if (path := shutil.which(name))), None
)
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="no Chromium to open viewer.html in (apt-get install chromium; .ci/run does)",
)
#: Chromium's traffic annotation of the resource loads a page makes ("blink_resource_loader").
PAGE_LOAD = 101845102


def open_in_chromium(page, folder) -> tuple[np.ndarray, list[str]]:
    """A 1000 x 700 screenshot of ``page`` after 3 s (virtual time), and the URLs the page
    asked the network for (from Chromium's net log). Name resolution is off: nothing leaves
    the machine."""
    shot, log = folder / "shot.png", folder / "net.json"
    command = [
        CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader", "--window-size=1000,700", "--hide-scrollbars",
        "--virtual-time-budget=3000", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--host-resolver-rules=MAP * ~NOTFOUND",
        f"--user-data-dir={folder / 'profile'}", f"--screenshot={shot}", f"--log-net-log={log}",
        page.as_uri(),
    ]  # fmt: skip
    subprocess.run(command, capture_output=True, timeout=180, check=False)
    assert shot.is_file(), "Chromium wrote no screenshot"
    events = json.loads(log.read_text())["events"]
    by_page = {
        e["source"]["id"]
        for e in events
        if e.get("params", {}).get("traffic_annotation") == PAGE_LOAD
    }
    urls = {
        e["params"]["url"]
        for e in events
        if "url" in e.get("params", {})
        and (e["source"]["id"] in by_page or e["params"]["url"].startswith(("ws:", "wss:")))
    }
    return np.asarray(Image.open(shot).convert("RGB")), sorted(urls)


def hsv(image: np.ndarray) -> np.ndarray:
    return np.asarray(Image.fromarray(image).convert("HSV"), dtype=float) / 255.0


@needs_chromium
def test_the_request_check_sees_a_page_that_asks_the_network(tmp_path):
    """The control of the next test: a page with one remote image is caught."""
    page = tmp_path / "probe.html"
    page.write_text('<html><body><img src="http://127.0.0.1:9/probe.png"></body></html>')
    _, urls = open_in_chromium(page, tmp_path)
    assert urls == ["http://127.0.0.1:9/probe.png"]


@needs_chromium
def test_viewer_draws_the_robot_and_the_scene_offline(run, tmp_path):
    image, urls = open_in_chromium(run / "viewer.html", tmp_path)
    assert urls == []
    assert image.std() > 20 and len(np.unique(image.reshape(-1, 3), axis=0)) > 200
    h, s, v = np.moveaxis(hsv(image), 2, 0)
    robot = (h > 15 / 360) & (h < 45 / 360) & (s > 0.25) & (v > 0.3)
    payload = (h > 50 / 360) & (h < 85 / 360) & (s > 0.4) & (v > 0.5)
    scene = (s < 0.15) & (v > 0.4)
    assert robot.sum() > 500, robot.sum()
    assert payload.sum() > 300, payload.sum()
    assert scene.mean() > 0.2, scene.mean()
