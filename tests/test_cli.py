"""The command line: output of the robot commands and one-line errors with non-zero exit."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

import dampath
from conftest import CONFIGS, TAUGHT
from dampath.cli import main
from dampath.robots import to_urdf
from dampath.scenario import Scenario


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_robot_info_lists_joints_limits_in_both_notations_and_tool(capsys):
    code, out, _ = run_cli(capsys, "robot", "info", "kaerot")
    assert code == 0
    rows = {line.split()[2]: line for line in out.splitlines() if line.strip()[:1].isdigit()}
    assert set(rows) == {"platform", *[f"joint{i}" for i in range(1, 8)]}
    assert "-156.68 deg" in rows["joint2"] and "-147.18 deg" in rows["joint2"]
    assert "500.00 mm" in rows["platform"] and rows["platform"].split()[0] == "8"
    assert "tool frame 'tool'" in out and "[0.   0.   0.25] m" in out


def test_robot_urdf_prints_a_loadable_model(capsys, tmp_path):
    code, out, _ = run_cli(capsys, "robot", "urdf", "kaerot")
    assert code == 0
    path = tmp_path / "k.urdf"
    path.write_text(out)
    loaded = dampath.Robot.from_urdf(path, tool_frame="tool")
    q = dampath.kaerot().neutral()
    assert np.allclose(loaded.fk_base(q), dampath.kaerot().fk_base(q), atol=1e-12)


def test_urdf_robot_info_needs_tool_frame_and_reports_one_line(capsys, tmp_path):
    urdf = tmp_path / "k.urdf"
    urdf.write_text(to_urdf(dampath.kaerot()))
    code, out, err = run_cli(capsys, "robot", "info", str(urdf))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "needs --tool-frame" in err
    code, out, _ = run_cli(capsys, "robot", "info", str(urdf), "--tool-frame", "link7")
    assert code == 0 and "tool frame 'link7'" in out


def test_unknown_robot_is_one_line_error(capsys):
    code, out, err = run_cli(capsys, "robot", "info", "r2d2")
    assert code == 2 and out == ""
    assert (
        err
        == "dampath: error: robot 'r2d2' is neither a built-in robot (kaerot) nor a .urdf file\n"
    )


def test_console_script_reports_version():
    script = Path(sys.executable).with_name("dampath")
    done = subprocess.run([str(script), "--version"], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == f"dampath {dampath.__version__}"
    assert dampath.__version__ == "0.1.0"


def test_scene_check_prints_parts_and_home_clearance(capsys):
    code, out, _ = run_cli(capsys, "scene", "check", str(CONFIGS / "channel_head.yaml"))
    assert code == 0
    for part in ("bowl", "tube_sheet", "divider_plate", "manway", "nozzle", "nozzle_ring"):
        assert part in out
    assert "home pose free of collision: nearest pair" in out


def test_scene_check_invalid_file_is_one_line_and_non_zero(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    (tmp_path / "dam_segment.yaml").write_text((CONFIGS / "dam_segment.yaml").read_text())
    bad.write_text(
        (CONFIGS / "channel_head.yaml")
        .read_text()
        .replace("inner_radius: 1.65", "inner_radius: -1")
    )
    code, out, err = run_cli(capsys, "scene", "check", str(bad))
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "bowl.inner_radius" in err and "-1" in err


def test_scene_check_home_in_collision_exits_one(capsys, tmp_path):
    text = (CONFIGS / "channel_head.yaml").read_text()
    assert "base_xyz: [0.4, -0.1, -0.115]" in text
    text = text.replace("base_xyz: [0.4, -0.1, -0.115]", "base_xyz: [0.4, -0.1, -0.05]")
    (tmp_path / "scene.yaml").write_text(text)  # the carriage (r = 0.1 m) in the tube sheet
    (tmp_path / "dam_segment.yaml").write_text((CONFIGS / "dam_segment.yaml").read_text())
    code, out, _ = run_cli(capsys, "scene", "check", str(tmp_path / "scene.yaml"))
    assert code == 1 and "home pose IN COLLISION" in out


def test_unwritable_output_is_one_line(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    code, out, err = run_cli(
        capsys, "simulate", str(CONFIGS / "nozzle_dam.yaml"), "--out", str(blocker / "x"), "--quiet"
    )
    assert code == 2 and err.startswith("dampath: error:") and err.count("\n") == 1


def test_simulate_without_matplotlib_says_so_before_the_run(tmp_path):
    out = tmp_path / "out"
    code = (
        "import sys; sys.modules['matplotlib'] = None; from dampath.cli import main; "
        f"sys.exit(main(['simulate', {str(CONFIGS / 'nozzle_dam.yaml')!r}, '--out', "
        f"{str(out)!r}, '--quiet']))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "figures need matplotlib" in done.stderr and "--no-figures" in done.stderr
    assert not out.exists()


# --- options checked before anything runs ---------------------------------------------------

SCENARIO, JOB = str(CONFIGS / "nozzle_dam.yaml"), str(TAUGHT / "install_dam.yaml")


def bench_readme(tmp_path, kind: str) -> str:
    path = tmp_path / "README.md"
    if kind == "no section":
        path.write_text("# Benchmarks\n<!-- bench:end -->\n<!-- bench:begin -->\n")
    elif kind == "a folder":
        path.mkdir()
    elif kind == "not UTF-8":
        path.write_bytes(b"<!-- bench:begin -->\n\xff\n<!-- bench:end -->\n")
    return str(path)


OPTIONS = [
    (["simulate", SCENARIO, "--fps", "0"], "--fps must be a finite number"),
    (["simulate", SCENARIO, "--animate", "--fps", "nan"], "--fps must be a finite number"),
    (["simulate", SCENARIO, "--animate", "--fps", "1000"], "--fps must be between 1 and 120"),
    (["simulate", SCENARIO, "--via", "ipc:///tmp/none", "--timeout", "inf"], "--timeout"),
    (["simulate", SCENARIO, "--via", "ipc:///tmp/none", "--timeout", "nan"], "--timeout"),
    (["simulate", SCENARIO, "--via", "ipc:///tmp/none", "--timeout", "0"], "--timeout"),
    (["simulate", SCENARIO, "--via", "ipc:///tmp/none", "--timeout", "1e9"], "--timeout"),
    (["job", JOB, "--animate", "--fps", "0"], "--fps must be a finite number"),
    (["job", JOB, "--fps=-inf"], "--fps must be a finite number"),
    (["animate", "FOLDER", "--fps", "inf"], "--fps must be a finite number"),
    (
        ["bench", SCENARIO, "--ticks", "100000"],
        "--ticks 100000: the path of nozzle_dam.yaml has 8000",
    ),
    (["bench", SCENARIO, "--readme", "missing"], "is missing"),
    (["bench", SCENARIO, "--readme", "a folder"], "is not a file"),
    (["bench", SCENARIO, "--readme", "no section"], "has no section <!-- bench:begin -->"),
    (["bench", SCENARIO, "--readme", "not UTF-8"], "is not UTF-8 text"),
    (["robot", "info", "kaerot", "--tool-frame", "link7"], "--tool-frame is for a URDF robot"),
]


@pytest.mark.parametrize(
    ("argv", "message"), OPTIONS, ids=lambda v: " ".join(v) if isinstance(v, list) else None
)
def test_every_command_checks_its_options_before_it_runs(tmp_path, capsys, argv, message):
    """One line, exit 2, within seconds (the job and the bench take minutes), and no
    results folder: `job --animate --fps 0` once ran the whole job and lost its results."""
    argv = [tmp_path.as_posix() if a == "FOLDER" else a for a in argv]
    if argv[0] == "bench" and argv[2] == "--readme":
        argv[3] = bench_readme(tmp_path, argv[3])
    out = tmp_path / "out"
    if argv[0] in ("simulate", "job", "bench"):
        argv += ["--out", str(out), "--quiet"] if argv[0] != "bench" else ["--out", str(out)]
    start = time.perf_counter()
    code, stdout, err = run_cli(capsys, *argv)
    assert code == 2 and stdout == "" and err.count("\n") == 1, err
    assert message in err, err
    assert time.perf_counter() - start < 20.0 and not out.exists()


def test_a_readme_that_cannot_be_written_is_refused_before_the_bench(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text("<!-- bench:begin -->\n<!-- bench:end -->\n")
    readme.chmod(0o444)
    if os.access(readme, os.W_OK):  # root: make it immutable instead, where the system lets us
        made = subprocess.run(["chattr", "+i", str(readme)], capture_output=True, check=False)
        if made.returncode:
            pytest.skip("cannot make a file unwritable here (root, and no chattr +i)")
    try:
        code, _, err = run_cli(
            capsys, "bench", SCENARIO, "--readme", str(readme), "--out", str(tmp_path / "o")
        )
    finally:
        subprocess.run(["chattr", "-i", str(readme)], capture_output=True, check=False)
    assert code == 2 and "cannot be written" in err and err.count("\n") == 1, err


def test_scene_check_refuses_a_home_outside_the_joint_limits(capsys, tmp_path):
    """As simulate does (Robot.check_within_limits): joint 1's range is +-135 deg."""
    text = (CONFIGS / "channel_head.yaml").read_text()
    home = "home: [0.0, 0.94, 1.38, -1.25, -1.46, -1.07, -1.82, 1.25]"
    assert home in text
    (tmp_path / "scene.yaml").write_text(text.replace(home, home.replace("0.94", "3.0")))
    (tmp_path / "dam_segment.yaml").write_text((CONFIGS / "dam_segment.yaml").read_text())
    code, out, err = run_cli(capsys, "scene", "check", str(tmp_path / "scene.yaml"))
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "field 'robot.home': joint1 = 3 is outside its limits [-2.35619, 2.35619]" in err


@pytest.mark.parametrize("xyz", [[0.0, 0.0, -0.3], [0.0, 0.0, -0.25]])
def test_a_payload_that_overlaps_the_arm_is_refused_with_the_pair_and_the_depth(
    capsys, tmp_path, xyz
):
    """A segment held 0.3 m back along the tool's z, or centred on the wrist, lies in link 5
    (and the wrist's sphere, link 6): pairs no tick watches (link 5 touches it at every
    configuration, link 6 is on the joint before the tool's). dampath once reported such a
    scene free of collision, and ran it."""
    body = "link5"
    payload = yaml.safe_load((CONFIGS / "dam_segment.yaml").read_text())
    payload["xyz"] = xyz
    (tmp_path / "dam_segment.yaml").write_text(yaml.safe_dump(payload))
    for name in ("channel_head.yaml", "ik.yaml", "nozzle_dam.yaml"):
        (tmp_path / name).write_text((CONFIGS / name).read_text())
    code, out, err = run_cli(capsys, "scene", "check", str(tmp_path / "channel_head.yaml"))
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "at robot.home: the payload 'dam_segment' held at the tool is" in err
    assert f"deep in {body} (dam_segment/{body})" in err
    with pytest.raises(dampath.ConfigError, match=rf"at start.seed: .* m deep in {body}"):
        Scenario.from_yaml(tmp_path / "nozzle_dam.yaml")
