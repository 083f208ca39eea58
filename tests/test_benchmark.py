"""A smoke run of the benchmark code: a few ticks, every row, the files. No time is asserted
(times are for ``make bench``)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import CONFIGS, scenario_copy
from dampath.bench import harness, scaling, states
from dampath.bench.readme import replace_section
from dampath.cli import main
from dampath.distances.narrow_phase import cpp_chosen
from dampath.results import survey
from dampath.scenario import Scenario, make_solver


@pytest.fixture(scope="module")
def result():
    return harness.measure(Scenario.from_yaml(CONFIGS / "nozzle_dam.yaml"), 24, block=12)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_every_row_is_timed_on_every_state(result):
    names = [row["name"] for row in result["rows"]]
    assert "dampath QP (daqp)" in names and "dampath working set" in names
    assert "dampath QP (daqp), no obstacles" in names and names[-1] == harness.FLOOR
    for row in result["rows"]:
        assert row["median"] > 0 and row["p95"] >= row["median"] and row["p99"] >= row["p95"]
        assert row["vs_floor"] > 0
    qp = next(r for r in result["rows"] if r["name"] == "dampath QP (daqp)")
    assert set(qp["phases_us"]) >= set(harness.PHASES) | {"total"}
    assert result["versions"]["numpy"] and result["machine"]["cores"]


def test_table_and_markdown_hold_every_row(result, tmp_path):
    table, markdown = harness.table(result), harness.markdown(result)
    for row in result["rows"]:
        assert row["name"] in table and f"| {row['name']} |" in markdown
    readme = tmp_path / "README.md"
    readme.write_text("# B\n<!-- bench:begin -->\nold\n<!-- bench:end -->\ntail\n")
    replace_section(readme, markdown)
    text = readme.read_text()
    assert "old" not in text and text.endswith("<!-- bench:end -->\ntail\n")
    assert "| dampath QP (daqp) |" in text


def test_scaling_studies_and_plots(tmp_path):
    joints = scaling.scaling_joints([7, 9], 5)
    assert [p["dofs"] for p in joints] == [7, 9] and all(p["pairs"] > 0 for p in joints)
    chain = scaling.serial_chain(9)
    assert chain.n == 9 and np.isclose(chain.fk_base(np.zeros(9))[2, 3], 1.4)
    fake = {
        "scaling": {"pairs": [{"pairs": 10, "median_us": 1.0, "p99_us": 2.0}], "joints": joints}
    }
    written = scaling.plot_scaling(fake, tmp_path)
    assert [p.name for p in written] == ["scaling_pairs.png", "scaling_joints.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in written)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_bench_command_writes_its_files(tmp_path, capsys):
    out, readme = tmp_path / "results", tmp_path / "README.md"
    readme.write_text("<!-- bench:begin -->\n<!-- bench:end -->\n")
    args = ["bench", str(CONFIGS / "nozzle_dam.yaml"), "--ticks", "12", "--out", str(out)]
    assert main([*args, "--readme", str(readme), "--no-scaling"]) == 0
    assert "dampath QP (daqp)" in capsys.readouterr().out
    assert json.loads((out / "latest.json").read_text())["ticks"] == 12
    assert "| native floor |" in readme.read_text()
    assert main(["bench", "--ticks", "3", "--out", str(out), "--no-scaling"]) == 2


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_bench_never_writes_over_a_file_it_did_not_write(tmp_path, capsys):
    """``--out`` is a results folder of kind ``bench``: a user's ``latest.json`` there is
    refused before anything is timed, even with --force, and left as it was; a user's
    other file is refused without --force and kept with it; the repository's own
    ``benchmarks/results`` is one, and so is each folder inside it (``service/`` of
    bench_service.py, ``plan_variants/`` of plan_variants.py, ``plan_times/`` of
    bench_plan.py, where run)."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "latest.json").write_text("the user's")
    args = ["bench", str(CONFIGS / "nozzle_dam.yaml"), "--ticks", "12", "--no-scaling"]
    for force in ([], ["--force"]):
        assert main([*args, "--out", str(out), *force]) == 2
        assert "did not write" in capsys.readouterr().err
        assert sorted(p.name for p in out.iterdir()) == ["latest.json"]
        assert (out / "latest.json").read_text() == "the user's"
    (out / "latest.json").rename(out / "notes.txt")
    assert main([*args, "--out", str(out), "--force"]) == 0
    assert (out / "notes.txt").read_text() == "the user's"
    assert json.loads((out / "latest.json").read_text())["ticks"] == 12
    results = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
    found = survey(results)
    assert found.kind == "bench" and found.foreign == ()
    assert {"plan_variants", "service"} <= set(found.nested)
    assert set(found.nested) <= {"plan_times", "plan_variants", "service"}
    for name in found.nested:
        inside = survey(results / name)
        assert inside.kind == "bench" and inside.foreign == () and inside.nested == (), name


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.skipif(not cpp_chosen(), reason="the breakdown times the C++ narrow phase")
def test_breakdown_parts_replay_the_ticks_own_calls():
    """benchmarks/bench_breakdown.py times each part of the tick alone, replayed on copies
    of the tick's data: the replays must compute what the tick did (DAQP the tick's qdot,
    the Jacobians and the joint placements the state's), or their times are of something
    else; then every part is timed and the table holds every row."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import bench_breakdown

    scenario = Scenario.from_yaml(bench_breakdown.CONFIG)
    qp = make_solver(scenario, "qp", "daqp")
    parts = bench_breakdown.Parts(qp)
    for q, twist, pose in states.path_states(scenario, 40)[::8]:
        result = qp.step(q, twist, scenario.dt, target=pose)
        engine = qp.engine
        poses = qp.state.poses[engine._body_joint] @ engine._body_local
        calls = parts.calls(q, poses, engine.narrow.measured, result)
        x, _, flag = calls[bench_breakdown.NATIVE[3]]()
        assert flag == 1 and np.allclose(x, result.qdot, atol=1e-9)
        calls[bench_breakdown.NATIVE[0]]()
        assert np.array_equal(parts.data.J, qp.state.data.J)
        assert np.array_equal(calls[bench_breakdown.READS[0]](), qp.state.poses)
        distances = calls[bench_breakdown.NATIVE[1]]()
        assert distances.shape == engine.narrow.measured.shape and np.isfinite(distances).all()
    medians = bench_breakdown.measure(16, block=8)
    parts_timed = bench_breakdown.NATIVE + bench_breakdown.READS
    assert all(0 < medians[name] < medians[bench_breakdown.TICK] for name in parts_timed)
    table = bench_breakdown.markdown(medians, 16)
    assert all(f"| {name} |" in table for name in (*parts_timed, bench_breakdown.REST))


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_latest_json_says_the_ticks_measured(tmp_path):
    """Asked for more states than the path has (80 at 10 Hz), ``measure`` times the path's
    states and says so; ``dampath bench`` refuses such --ticks before anything runs
    (tests/test_cli.py::test_every_command_checks_its_options_before_it_runs)."""
    short = Scenario.from_yaml(scenario_copy(tmp_path, rate_hz=10))
    result = harness.measure(short, 200, block=40)
    assert short.ticks == 80 and result["ticks"] == 80
    assert f"tick, 80 consecutive states of {short.source}" in harness.table(result)
