"""Results folders: what dampath writes into an ``out`` folder (and ``dampath animate``
into a run's folder), and the one way it writes there.

A results folder holds dampath's files and a marker, ``.dampath-results.json``: the dampath
version, the kind of run (``simulate``, ``job``, ``bench`` or ``plan``) and the manifest, each file
dampath wrote with its size (bytes) and SHA-256. A file is dampath's when the manifest names
it and it is still what dampath wrote (a regular file of that size and digest); anything
else in the folder is the user's, and dampath never replaces or deletes it.

:func:`result_folder` stages files in a hidden folder inside the results folder and moves
them in by rename once the block ends (the commit): a marker naming the earlier run's files
and the new ones is renamed in first, then the files, the earlier run's files that this run
did not write are removed, and the new marker is renamed in last (a commit that fails is
marked as it ended). A folder without a valid marker is never taken for a run.
SIGINT and SIGTERM are ignored during the commit (milliseconds: the run is complete) and
during the clean-up of a failed run, which removes the staging folder and any folder made
for the run, so that the results folder is left as it was.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import stat
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import pydantic

from dampath.config import Model
from dampath.errors import ScenarioError

#: The marker of a results folder.
MARKER = ".dampath-results.json"
#: The prefix of a staging folder inside a results folder.
STAGING = ".dampath-staging-"
#: The largest marker read (bytes).
MAX_MARKER_BYTES = 1_000_000
#: The pictures of a run (``simulate --animate``, ``dampath animate``).
PICTURES = ("viewer.html", "frame.png", "animation.gif", "animation.mp4")
#: What each kind of run may write into its folder: a file of one of these names that is
#: not dampath's is refused before the run, even with ``force``.
WRITES = {
    "simulate": (
        "trajectory.csv",
        "trajectory.npz",
        "summary.json",
        "joints.png",
        "working_set.png",
        "clearance.png",
        *PICTURES,
    ),
    "job": ("summary.json", "trajectory.npz", "viewer.html"),
    "bench": ("latest.json", "scaling_pairs.png", "scaling_joints.png", "service.json"),
    "plan": ("install.yaml", "remove.yaml", "plan.json", "report.md"),  # and its payloads:
    # a plan names them (``writes``, ``plan_files.plan_files``)
}

FileName = Annotated[str, pydantic.Field(min_length=1, max_length=255, pattern=r"^[^/\\\x00]+$")]


class Entry(Model):
    """A file of the manifest: its size (bytes) and SHA-256 (hex)."""

    bytes: Annotated[int, pydantic.Field(ge=0)]
    sha256: Annotated[str, pydantic.Field(pattern=r"^[0-9a-f]{64}$")]


class Marker(Model):
    """``.dampath-results.json``: the version of dampath that wrote the folder, the kind of
    run and the manifest of the files it wrote there."""

    dampath: Annotated[str, pydantic.Field(min_length=1, max_length=64)]
    kind: Literal["simulate", "job", "bench", "plan"]
    files: dict[FileName, Entry]

    @pydantic.model_validator(mode="after")
    def _plain_names(self) -> Marker:
        for name in self.files:
            if name in (".", "..", MARKER) or name.startswith(STAGING):
                raise ValueError(f"the manifest names {name!r}")
        return self


@dataclass(frozen=True)
class Survey:
    """What a folder holds by dampath's account: ``kind`` of its run (None: no valid
    marker), ``owned`` the manifest's files still as dampath wrote them, ``nested`` the
    sub-folders that are results folders themselves (left as they are), ``foreign`` every
    other entry (names, sorted)."""

    path: Path
    kind: str | None
    owned: dict[str, Entry]
    nested: tuple[str, ...]
    foreign: tuple[str, ...]


def entry(path: Path) -> Entry:
    """The manifest entry of the regular file at ``path``."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return Entry(bytes=path.stat().st_size, sha256=digest.hexdigest())


def read_marker(folder: Path) -> Marker | None:
    """The folder's marker, or None when there is none or it is not what dampath writes."""
    path = folder / MARKER
    try:
        if not stat.S_ISREG(path.lstat().st_mode) or path.stat().st_size > MAX_MARKER_BYTES:
            return None
        return Marker.model_validate(json.loads(path.read_text(encoding="utf-8")))
    except (OSError, ValueError, pydantic.ValidationError):
        return None


def _is_regular(path: Path) -> bool:
    try:
        return stat.S_ISREG(path.lstat().st_mode)
    except OSError:
        return False


def survey(folder: Path) -> Survey:
    """What ``folder`` (an existing folder) holds; see :class:`Survey`."""
    marker = read_marker(folder)
    listed = {} if marker is None else marker.files
    owned = {
        name: item
        for name, item in listed.items()
        if _is_regular(folder / name) and entry(folder / name) == item
    }
    nested, foreign = [], []
    for path in sorted(folder.iterdir()):
        if path.name in owned or (path.name == MARKER and marker is not None):
            continue
        is_folder = path.is_dir() and not path.is_symlink()
        (nested if is_folder and read_marker(path) else foreign).append(path.name)
    return Survey(
        folder, None if marker is None else marker.kind, owned, tuple(nested), tuple(foreign)
    )


def _names(names: tuple[str, ...] | list[str], limit: int = 4) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f" and {len(names) - limit} more" if len(names) > limit else "")


#: How the messages name ``out`` and ``force``; a caller that calls them otherwise passes its
#: own names (the CLI: ``--out``, ``--force``).
NAMES = {"out": "out", "force": "force=True"}


def check_out(
    out: Path,
    kind: str,
    force: bool = False,
    adds: tuple[str, ...] | None = None,
    names: dict[str, str] = NAMES,
    writes: tuple[str, ...] | None = None,
) -> Survey | None:
    """Whether a run of ``kind`` may write into ``out``: a new or empty folder, or one that
    holds only a dampath run (and results folders of its own), or, with ``force``, any
    folder; with ``adds`` (the names of the files to add), a results folder of ``kind``,
    whatever else it holds. Either way no file of a name to be written (``writes``; default
    ``WRITES[kind]``) may be the user's. None for a new folder; a ScenarioError otherwise,
    naming the parameters by ``names``."""
    where = f"{names['out']} {str(out)!r}"
    if adds is not None:
        found = survey(out) if out.is_dir() else None
        if found is None or found.kind != kind:
            raise ScenarioError(f"{str(out)!r} holds no run of dampath {kind} (no valid {MARKER})")
    elif not out.exists():
        if out.is_symlink():
            raise ScenarioError(f"{where} is a link to nothing")
        return None
    elif not out.is_dir():
        raise ScenarioError(f"{where} is a file, not a folder")
    else:
        try:
            found = survey(out)
        except OSError as exc:
            raise ScenarioError(f"{where} cannot be read: {exc.strerror}") from None
        if found.foreign and not force:
            raise ScenarioError(
                f"{where} holds files dampath did not write ({_names(found.foreign)}): "
                f"choose another folder, or pass {names['force']} to write beside them"
            )
    written = adds if adds is not None else writes if writes is not None else WRITES[kind]
    clash = sorted(set(found.foreign) & {*written, MARKER})
    if clash:
        raise ScenarioError(
            f"{str(out)!r}: {_names(clash)} there {'is' if len(clash) == 1 else 'are'} "
            f"not dampath's (or changed since), and dampath never replaces a file it did not "
            f"write, even with {names['force']}: move it, or choose another folder"
        )
    return found


@contextmanager
def _signals_ignored() -> Iterator[None]:
    """SIGINT and SIGTERM ignored in the block (from the main thread; elsewhere Python
    takes signals in the main thread only, so nothing to do)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _make(out: Path) -> list[Path]:
    """Make ``out`` and its missing parents; the folders made, outermost first."""
    missing = [p for p in (out, *out.parents) if not p.exists()][::-1]
    for path in missing:
        path.mkdir()
    return missing


@contextmanager
def result_folder(
    out: Path,
    kind: str,
    force: bool = False,
    adds: tuple[str, ...] | None = None,
    names: dict[str, str] = NAMES,
    writes: tuple[str, ...] | None = None,
) -> Iterator[Path]:
    """A staging folder to write a run of ``kind`` into, committed to ``out`` when the block
    ends normally (see the module docstring); on any error or interrupt before the commit
    ``out`` is left as it was (a commit that fails, as a rename can, is marked as it
    ended). Refused before the block (:func:`check_out`, then a folder that cannot be
    written) unless ``out`` can take the run. With ``adds`` (``dampath animate``: the names
    it may write), ``out`` must be a results folder of ``kind``; its files stay, and the
    staged ones join them. ``writes``: the names the run may write, when not
    ``WRITES[kind]`` (a plan's payload files are named for its segments)."""
    out = Path(out)
    check_out(out, kind, force, adds, names, writes)
    created: list[Path] = []
    staging: Path | None = None
    try:
        with _signals_ignored():
            try:
                created = _make(out)
                staging = Path(tempfile.mkdtemp(prefix=STAGING, dir=out))
                staging.chmod(0o755)  # mkdtemp makes a folder only its owner can enter
            except OSError as exc:
                raise ScenarioError(
                    f"{names['out']} {str(out)!r} cannot be written: {exc.strerror}"
                ) from None
        yield staging
        with _signals_ignored():
            _commit(out, staging, kind, adds is not None)
    except BaseException:
        with _signals_ignored():
            if staging is not None:
                shutil.rmtree(staging, ignore_errors=True)
            for path in reversed(created):
                try:
                    path.rmdir()  # only when empty: never what holds results
                except OSError:
                    break
        raise


def _commit(out: Path, staging: Path, kind: str, add: bool) -> None:
    """Move the staged files into ``out`` and write its marker (see the module docstring);
    a staged file whose name is taken by a file that is not dampath's stops the commit
    before anything is changed."""
    found = survey(out)
    staged = sorted(p.name for p in staging.iterdir())
    taken = [
        name
        for name in (*staged, MARKER)
        if ((out / name).exists() or (out / name).is_symlink())
        and name not in found.owned
        and not (name == MARKER and found.kind is not None)
    ]
    if taken:
        raise ScenarioError(
            f"{str(out)!r}: {_names(taken)} appeared there during the run and "
            f"{'is' if len(taken) == 1 else 'are'} not dampath's; nothing was written"
        )
    new = {name: entry(staging / name) for name in staged}
    files = {**found.owned, **new} if add else new
    # Meanwhile the marker names the earlier run's files and the new ones (the new one's
    # entry where both have a name): a commit killed midway leaves the new files already
    # in and the earlier ones of other names dampath's; one that fails is marked as it
    # ended (_as_found).
    _mark(out, staging, kind, {**found.owned, **new})
    try:
        for name in staged:
            os.replace(staging / name, out / name)
        if not add:
            for name in set(found.owned) - set(staged):
                (out / name).unlink(missing_ok=True)  # the earlier run's, not rewritten
    except OSError:
        _mark(out, staging, kind, _as_found(out, found.owned, new))
        raise
    _mark(out, staging, kind, files)
    staging.rmdir()


def _mark(out: Path, staging: Path, kind: str, files: dict[str, Entry]) -> None:
    """Write ``out``'s marker naming ``files``, by rename (staged in ``staging``)."""
    import dampath  # the version, read once the package is whole

    marker = Marker(dampath=dampath.__version__, kind=kind, files=files)
    (staging / MARKER).write_text(marker.model_dump_json(indent=2) + "\n", encoding="utf-8")
    os.replace(staging / MARKER, out / MARKER)


def _as_found(out: Path, old: dict[str, Entry], new: dict[str, Entry]) -> dict[str, Entry]:
    """The files of ``out`` that are as the earlier run (``old``) or this one (``new``)
    wrote them, with their entries."""
    found = {}
    for name in {*old, *new}:
        if _is_regular(out / name):
            now = entry(out / name)
            if now in (old.get(name), new.get(name)):
                found[name] = now
    return found


__all__ = [
    "MARKER",
    "PICTURES",
    "WRITES",
    "Marker",
    "Survey",
    "check_out",
    "result_folder",
    "survey",
]
