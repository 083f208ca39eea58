"""Results folders (``dampath.results``): the marker and its manifest, the folders ``--out``
takes or refuses before the run, what ``--force`` does, ``--out .``, and every exit path of
a run leaving the folder as it was (docs/robustness.md, "The command line and its results";
docs/decisions.md, "Results folders")."""

from __future__ import annotations

import json
import os
import shutil
import signal
import time
from pathlib import Path

import pytest

import dampath
from conftest import scenario_copy
from dampath.cli import Terminated, main
from dampath.errors import ScenarioError
from dampath.results import (
    MARKER,
    STAGING,
    WRITES,
    Marker,
    entry,
    read_marker,
    result_folder,
    survey,
)


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> str:
    """The shipped scenario at 10 Hz: a run of 80 ticks, a few seconds (its tracking fails
    at that rate, exit 1, and its files are written all the same)."""
    return scenario_copy(tmp_path_factory.mktemp("quick"), rate_hz=10)


@pytest.fixture(scope="module")
def earlier(quick, tmp_path_factory) -> Path:
    """A folder holding an earlier run (figures included)."""
    out = tmp_path_factory.mktemp("earlier") / "run"
    assert main(["simulate", quick, "--out", str(out), "--quiet"]) in (0, 1)
    return out


def simulate(capsys, config: str, out: str, *options: str) -> tuple[int, str, float]:
    """``dampath simulate`` in this process: exit code, stderr, seconds taken."""
    start = time.perf_counter()
    code = main(["simulate", config, "--out", out, "--quiet", "--no-figures", *options])
    return code, capsys.readouterr().err, time.perf_counter() - start


def snapshot(folder: Path) -> dict[str, bytes | None]:
    """Every entry below ``folder`` (hidden ones too): a file's bytes, None for a folder."""
    return {
        str(p.relative_to(folder)): None if p.is_dir() else p.read_bytes()
        for p in sorted(folder.rglob("*"))
    }


def staged(folder: Path) -> list[Path]:
    return list(folder.rglob(f"{STAGING}*"))


def refused(code: int, err: str, seconds: float, *words: str) -> None:
    """Exit 2 with one line naming ``words``, before the run (a run takes seconds)."""
    assert code == 2 and err.count("\n") == 1 and err.startswith("dampath: error: "), err
    assert all(word in err for word in words), err
    assert seconds < 20.0


# --- the marker -----------------------------------------------------------------------------


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_run_writes_a_marker_that_lists_every_file_it_wrote(earlier):
    marker = read_marker(earlier)
    assert marker is not None and marker.kind == "simulate"
    assert marker.dampath == dampath.__version__
    files = {p.name for p in earlier.iterdir()} - {MARKER}
    assert set(marker.files) == files and files <= set(WRITES["simulate"])
    assert {"summary.json", "trajectory.npz", "trajectory.csv", "joints.png"} <= files
    for name, item in marker.files.items():
        assert item == entry(earlier / name)
    assert not staged(earlier)


def user_files(folder: Path) -> None:
    (folder / "notes.txt").write_text("mine")


def a_users_summary(folder: Path) -> None:
    (folder / "summary.json").write_text('{"ok": true}')  # what dampath once took for a run


def an_edited_summary(folder: Path) -> None:
    path = folder / "summary.json"
    path.write_text(path.read_text().replace('"ok"', '"OK"'))  # no longer what dampath wrote


def a_marker_that_lists_a_users_file(folder: Path) -> None:
    (folder / "notes.txt").write_text("mine")
    marker = json.loads((folder / MARKER).read_text())
    marker["files"]["notes.txt"] = {"bytes": 4, "sha256": "0" * 64}  # not its digest
    (folder / MARKER).write_text(json.dumps(marker))


def a_marker_that_is_not_dampaths(folder: Path) -> None:
    (folder / MARKER).write_text('{"dampath": "9", "kind": "simulate", "files": {"../x": 1}}')


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize(
    ("damage", "named"),
    [
        (user_files, "notes.txt"),
        (a_users_summary, "summary.json"),
        (an_edited_summary, "summary.json"),
        (a_marker_that_lists_a_users_file, "notes.txt"),
        (a_marker_that_is_not_dampaths, MARKER),
    ],
    ids=lambda v: getattr(v, "__name__", v),
)
def test_a_folder_that_holds_what_dampath_did_not_write_is_refused_and_left_as_it_was(
    quick, earlier, tmp_path, capsys, damage, named
):
    """Without --force a folder is refused before the run, with one line naming the file,
    unless it holds only dampath's own files, as the manifest has them."""
    out = tmp_path / "out"
    if damage in (user_files, a_users_summary):
        out.mkdir()
    else:
        shutil.copytree(earlier, out)
    damage(out)
    before = snapshot(out)
    refused(*simulate(capsys, quick, str(out)), named, "--force")
    assert snapshot(out) == before


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_force_writes_beside_the_users_files_and_never_over_them(quick, tmp_path, capsys):
    out = tmp_path / "out"
    (out / "data").mkdir(parents=True)
    (out / "data" / "x.csv").write_text("1,2\n")
    (out / "notes.txt").write_text("mine")
    code, _, _ = simulate(capsys, quick, str(out), "--force")
    assert code in (0, 1)
    assert (out / "notes.txt").read_text() == "mine" and (out / "data" / "x.csv").exists()
    marker = read_marker(out)
    assert set(marker.files) == {"summary.json", "trajectory.npz", "trajectory.csv"}
    refused(*simulate(capsys, quick, str(out)), "notes.txt", "--force")  # still the user's
    (out / "summary.json").write_text("my summary")  # a name dampath writes, now the user's
    before = snapshot(out)
    refused(*simulate(capsys, quick, str(out), "--force"), "summary.json", "never replaces")
    assert snapshot(out) == before


def test_a_rerun_replaces_dampaths_files_and_keeps_results_folders_inside(
    quick, earlier, tmp_path, capsys
):
    """The earlier run's files that the new run does not write (figures) go; a results
    folder inside (make demo's results/install_dam) stays as it was, without --force."""
    out = tmp_path / "out"
    shutil.copytree(earlier, out)
    shutil.copytree(earlier, out / "install_dam")
    inside = snapshot(out / "install_dam")
    code, err, _ = simulate(capsys, quick, str(out))
    assert code in (0, 1), err
    assert not (out / "joints.png").exists()  # dampath's, not written again (--no-figures)
    assert snapshot(out / "install_dam") == inside
    assert set(read_marker(out).files) == {"summary.json", "trajectory.npz", "trajectory.csv"}
    assert not staged(out)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_out_dot_and_its_parents_work_or_are_refused_before_the_run(
    quick, tmp_path, capsys, monkeypatch
):
    here = tmp_path / "here"
    (here / "sub").mkdir(parents=True)
    monkeypatch.chdir(here / "sub")
    code, err, _ = simulate(capsys, quick, ".")
    assert code in (0, 1), err
    assert read_marker(Path.cwd()).kind == "simulate" and Path.cwd() == here / "sub"
    (here / "notes.txt").write_text("mine")
    before = snapshot(here)
    refused(*simulate(capsys, quick, ".."), "notes.txt", "--force")  # sub/ is a run
    monkeypatch.chdir(here)
    refused(*simulate(capsys, quick, "."), "notes.txt")
    assert snapshot(here) == before
    code, err, _ = simulate(capsys, quick, ".", "--force")
    assert code in (0, 1), err
    assert (here / "notes.txt").read_text() == "mine" and read_marker(here / "sub") is not None
    assert os.getcwd() == str(here) and not staged(here)


# --- every exit path ------------------------------------------------------------------------

EXITS = [
    ScenarioError("the run failed"),
    OSError(28, "No space left on device"),
    KeyboardInterrupt(),
    Terminated(),
]


@pytest.mark.parametrize("exit_", EXITS, ids=lambda e: type(e).__name__)
@pytest.mark.parametrize("where", ["new", "earlier"])
def test_every_exit_path_leaves_the_folder_as_it_was(tmp_path, exit_, where):
    """An error, Ctrl-C or SIGTERM (the CLI's ``Terminated``) in the run: no staging folder
    left, a folder made for the run (and its parents) removed, an earlier run untouched."""
    out = tmp_path / "a" / "b" / "out"
    if where == "earlier":
        with result_folder(out, "job") as staging:
            (staging / "summary.json").write_text("{}")
    before = snapshot(tmp_path)
    with pytest.raises(type(exit_)), result_folder(out, "job") as staging:
        (staging / "summary.json").write_text('{"new": 1}')
        raise exit_
    assert snapshot(tmp_path) == before
    assert where == "earlier" or not (tmp_path / "a").exists()


def test_a_signal_during_the_commit_does_not_stop_it(tmp_path, monkeypatch):
    """SIGINT and SIGTERM sent while the files are renamed in: the commit completes, then
    the handlers are as they were (a handler of the test's own, whatever this process
    started with: a shell's background job starts with SIGINT ignored)."""
    real = os.replace
    sent, caught = [], []

    def replace(a, b):
        if not sent:
            sent.extend([signal.SIGINT, signal.SIGTERM])
            for number in sent:
                os.kill(os.getpid(), number)
        real(a, b)

    def handler(number, frame):
        caught.append(number)

    numbers = (signal.SIGINT, signal.SIGTERM)
    before = {number: signal.signal(number, handler) for number in numbers}
    try:
        monkeypatch.setattr(os, "replace", replace)
        out = tmp_path / "out"
        with result_folder(out, "job") as staging:
            for name in WRITES["job"]:
                (staging / name).write_text(name)
        assert sent and set(read_marker(out).files) == set(WRITES["job"])
        assert all(signal.getsignal(number) is handler for number in numbers)
        assert caught == []  # ignored while the files were renamed in
    finally:
        for number, previous in before.items():
            signal.signal(number, previous)


@pytest.mark.parametrize("fails", [0, 1, 2])
def test_a_commit_that_fails_is_marked_as_it_ended(tmp_path, monkeypatch, fails):
    """A rename that fails in the commit (the ``fails``-th file's): every file in the
    folder is still dampath's, the earlier run's or this one's, by the marker (a re-run
    may replace them all, no --force needed), and nothing else is there."""
    out = tmp_path / "out"
    with result_folder(out, "job") as staging:
        for name in WRITES["job"]:
            (staging / name).write_text(f"earlier {name}")
    real, files = os.replace, []

    def replace(a, b):
        if Path(b).name != MARKER:
            files.append(Path(b).name)
            if len(files) == fails + 1:
                raise OSError(5, "Input/output error")
        real(a, b)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError), result_folder(out, "job") as staging:
        for name in WRITES["job"]:
            (staging / name).write_text(f"new {name}")
    monkeypatch.setattr(os, "replace", real)
    found = survey(out)
    assert found.kind == "job" and found.foreign == ()
    texts = {name: (out / name).read_text() for name in WRITES["job"]}
    assert sum(t.startswith("new") for t in texts.values()) == fails
    with result_folder(out, "job") as staging:  # taken for a run: replaced whole
        (staging / "summary.json").write_text("{}")
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "summary.json"]


def test_a_file_that_appears_during_the_run_is_never_replaced(tmp_path):
    out = tmp_path / "out"
    appeared = pytest.raises(ScenarioError, match="appeared there during the run")
    with appeared, result_folder(out, "job") as staging:
        (staging / "summary.json").write_text("dampath's")
        (out / "summary.json").write_text("the user's")
    assert (out / "summary.json").read_text() == "the user's"
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


def test_a_marker_names_plain_files_only():
    item = {"bytes": 1, "sha256": "a" * 64}
    for name in ("../x", "a/b", ".", "..", MARKER, f"{STAGING}x"):
        with pytest.raises(ValueError):
            Marker.model_validate({"dampath": "0.1.0", "kind": "job", "files": {name: item}})
