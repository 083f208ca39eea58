"""viewer.html: a self-contained page holding every part and body, the segment moved as forward
kinematics does, the warning copies while rows are active; opened in Chromium, offline."""

from __future__ import annotations

import base64
import json
import shutil
import subprocess

import numpy as np
import pytest

pytest.importorskip("meshcat", reason="the viewer extra (dampath[viewer]) is not installed")
umsgpack = pytest.importorskip("umsgpack")
Image = pytest.importorskip("PIL.Image")


from conftest import ANIMATE_FPS  # noqa: E402
from dampath.recording import load_recording  # noqa: E402

FPS = ANIMATE_FPS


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


@pytest.mark.slow  # over 1.5 s: not in make test-fast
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
