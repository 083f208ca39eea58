"""A run folder read back: frames by time carry the nearest tick, the warnings of a frame."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("meshcat", reason="the viewer extra (dampath[viewer]) is not installed")
umsgpack = pytest.importorskip("umsgpack")
Image = pytest.importorskip("PIL.Image")


from conftest import ANIMATE_FPS  # noqa: E402
from dampath.recording import load_recording, warnings  # noqa: E402

FPS = ANIMATE_FPS


def test_frames_carry_the_tick_nearest_their_time(run):
    recording = load_recording(run, FPS)
    q = np.load(run / "trajectory.npz")["working_set_q"]
    track = recording.tracks[1]
    assert track.method == "working-set"
    assert np.array_equal(track.times, np.arange(40) / FPS)
    assert np.array_equal(track.q, q[np.rint(track.times / recording.scenario.dt).astype(int)])


def test_warnings_name_the_parts_with_distance_rows_and_the_joints_at_limits():
    parts = {"bowl", "tube_sheet"}
    joints = {"joint4": 5, "joint7": 8}
    names = ("carriage/tube_sheet", "link3/bowl~2", "joint4/max", "joint7/+v", "dam_segment/link2")
    assert warnings(names, parts, joints) == (frozenset({"tube_sheet", "bowl"}), frozenset({5}))
