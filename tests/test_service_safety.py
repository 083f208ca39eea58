"""A service that no client can lock or impersonate (issue 21, section 4): sessions end with
their clients and a reconnecting client keeps its one session; the set-up apart from the
tick's timeout (the documentation's snippets run as written); the default address in a
directory only the user can write; SIGINT and SIGTERM end ``dampath serve`` cleanly at any
moment."""

from __future__ import annotations

import multiprocessing
import os
import random
import re
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from subprocess import PIPE

import numpy as np
import pytest

zmq = pytest.importorskip("zmq", reason="the service extra (dampath[service]) is not installed")

from conftest import CONFIGS  # noqa: E402
from dampath import ServiceError  # noqa: E402
from dampath import protocol as wire  # noqa: E402
from dampath.client import Client  # noqa: E402
from dampath.scenario import make_solver  # noqa: E402
from service_helpers import request, server_of, serving, start_serving  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
NOZZLE = CONFIGS / "nozzle_dam.yaml"
FREE = CONFIGS / "free_space.yaml"


def until(condition, seconds: float = 30.0) -> bool:
    """Whether ``condition()`` comes true within ``seconds`` (asked again and again)."""
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def raw(address: str, routing_id: bytes | None = None) -> zmq.Socket:
    """A bare DEALER connected to ``address``."""
    sock = zmq.Context.instance().socket(zmq.DEALER)
    sock.setsockopt(zmq.LINGER, 0)
    if routing_id is not None:
        sock.setsockopt(zmq.ROUTING_ID, routing_id)
    sock.connect(address)
    return sock


def ask(sock: zmq.Socket, payload: bytes) -> dict:
    sock.send_multipart([b"", payload])
    assert sock.poll(30_000), "no reply"
    return wire.unpack(sock.recv_multipart()[-1])


# -- sessions ----------------------------------------------------------------------------------


def _open_and_die(address: str) -> None:
    """A client that opens a session and is killed before the reply comes."""
    sock = raw(address)
    sock.send_multipart([b"", request("open")])
    os.kill(os.getpid(), signal.SIGKILL)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_fifty_short_lived_clients_never_lock_out_a_controller(free, address):
    """50 clients open a session and vanish (closed at once, after the reply, or killed);
    the sessions stay within max_clients, a controller still gets one, and the count of
    live sessions comes back to the one live client."""
    with serving(free, address, max_clients=4) as server, Client(address, timeout=10) as probe:
        context = multiprocessing.get_context("spawn")
        for k in range(50):
            if k % 17 == 5:
                victim = context.Process(target=_open_and_die, args=(address,))
                victim.start()
                victim.join(60)
                assert victim.exitcode == -signal.SIGKILL
                continue
            sock = raw(address)
            if k % 2:
                assert ask(sock, request("open"))["ok"] is True
            else:
                sock.send_multipart([b"", request("open")])  # gone before the reply
            sock.close(0)
            assert len(server.sessions) <= 4
        assert until(lambda: probe.info()["clients"] == 0)
        with Client(address, timeout=10) as controller:
            q = np.array(free.config.start.seed)
            assert controller.step(q, np.zeros(6), 1e-3).status == "solved"
            assert controller.opened == 1
            assert until(lambda: probe.info()["clients"] == 1)
        assert until(lambda: probe.info()["clients"] == 0)
        assert server.opened <= 51 and len(server.sessions) <= 4


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_client_that_reconnects_keeps_its_one_session(nozzle, address):
    """A tick that times out makes the client connect afresh, with its routing id: its next
    tick is answered by the same session (no second one, W carried), as in process."""
    start = np.array(nozzle.config.start.seed)
    xdot_d, target = nozzle.reference(0.0)
    local = make_solver(nozzle, "working-set")
    with serving(nozzle, address, "working-set") as server:
        client = Client(address, timeout=0.3)
        client.reset([2, 33])
        session = server.sessions[client.routing_id]
        release, real = threading.Event(), session.solver.step

        def slow(*args):
            release.wait(30)  # past the client's timeout
            return real(*args)

        session.solver.step = slow
        with pytest.raises(ServiceError, match="no reply") as caught:
            client.step(start, xdot_d, nozzle.dt, target)
        assert caught.value.code == "timeout"
        release.set()
        session.solver.step = real
        after = client.step(start, xdot_d, nozzle.dt, target)  # the session carried on
        local.reset([2, 33])
        local.step(start, xdot_d, nozzle.dt, target)  # what the late request did there
        here = local.step(start, xdot_d, nozzle.dt, target)
        assert np.array_equal(after.qdot, here.qdot) and after.active_names == here.active_names
        assert client.opened == 1 and server.opened == 1 and client.session == 1
        assert until(lambda: server.live() == 1 and len(server.sessions) == 1)
        client.close()


def test_a_routing_id_that_comes_back_finds_its_session(free, address):
    with serving(free, address, grace=30.0) as server:
        first = raw(address, b"controller-7")
        assert ask(first, request("open"))["result"] == {"session": 1, "created": True}
        first.close(0)
        assert until(lambda: server.live() == 0)  # gone, its session kept for the grace
        again = raw(address, b"controller-7")
        assert ask(again, request("open", ident=8))["result"] == {"session": 1, "created": False}
        assert until(lambda: server.live() == 1)
        again.close(0)


def test_a_gone_clients_session_ends_after_the_grace_and_busy_only_when_all_are_live(free, address):
    with serving(free, address, max_clients=2, grace=0.2) as server:
        a, b, c = (raw(address) for _ in range(3))
        assert ask(a, request("open"))["ok"] and ask(b, request("open"))["ok"]
        reply = ask(c, request("open"))
        assert reply["error"]["code"] == "busy" and "--max-clients" in reply["error"]["message"]
        a.close(0)
        assert until(lambda: len(server.sessions) == 1)  # detached, then ended
        assert ask(c, request("open", ident=9))["result"]["created"] is True
        b.close(0)
        c.close(0)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_gone_clients_session_ends_while_another_keeps_the_server_busy(free, address):
    """A server never idle (requests come faster than its poll of 2 s) still ends the
    session of a client that went, once its grace is over."""
    with serving(free, address, poll=2.0, grace=0.2) as server:
        a, b = raw(address), raw(address)
        assert ask(a, request("open"))["ok"] and ask(b, request("open"))["ok"]
        a.close(0)
        busy = lambda: ask(b, request("info"))["ok"] and len(server.sessions) == 1  # noqa: E731
        assert until(busy)
        b.close(0)


def test_a_tick_without_a_session_is_refused_naming_open(free, address):
    with serving(free, address):
        sock = raw(address)
        reply = ask(sock, wire.step_request(7, np.zeros(8), np.zeros(6), 1e-3, None))
        assert reply["error"]["code"] == "no_session" and "'open'" in reply["error"]["message"]
        assert ask(sock, request("info"))["ok"] is True  # info and fk need no session
        sock.close(0)


def _open_and_hang(address: str, ready) -> None:
    sock = raw(address)
    ask(sock, request("open"))
    ready.set()
    threading.Event().wait(120)


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_a_client_that_hangs_is_let_go_by_the_heartbeat(free, address):
    """A client process stopped (SIGSTOP) answers no heartbeat: its connection is closed
    and its session ends."""
    context = multiprocessing.get_context("spawn")
    with serving(free, address, heartbeat=0.3, grace=0.1) as server:
        ready = context.Event()
        hung = context.Process(target=_open_and_hang, args=(address, ready))
        hung.start()
        try:
            assert ready.wait(60) and until(lambda: server.live() == 1)
            os.kill(hung.pid, signal.SIGSTOP)
            assert until(lambda: len(server.sessions) == 0)
        finally:
            hung.kill()
            hung.join(30)


# -- the documentation's snippets, as written --------------------------------------------------


def snippets(path: Path) -> list[str]:
    """The Python blocks of a markdown file that use ``dampath.Client``."""
    blocks = re.findall(r"```python\n(.*?)```", path.read_text(), re.S)
    return [block for block in blocks if "dampath.Client(" in block]


@pytest.fixture
def private_runtime(tmp_path, monkeypatch) -> Path:
    """$XDG_RUNTIME_DIR: a 0700 folder of this user's."""
    folder = tmp_path / "run"
    folder.mkdir(mode=0o700)
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(folder))
    return folder


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.parametrize("doc", ["README.md", "docs/service.md"])
def test_the_documentations_client_snippets_run_as_written(nozzle, private_runtime, doc):
    """Each snippet with ``dampath.Client(...)`` runs against ``dampath serve`` at the
    default address, its 10 ms tick timeout apart from the set-up (a solver built)."""
    blocks = snippets(ROOT / doc)
    assert blocks, f"{doc} shows no client"
    with serving(nozzle, None) as server:
        assert server.address == f"ipc://{private_runtime / 'dampath.ipc'}"
        for block in blocks:
            assert "timeout=0.01" in block
            exec(compile(block, doc, "exec"), {})  # noqa: S102 -- the documentation's own code
        assert server.errors == 0 and server.opened == len(blocks)


def test_a_short_tick_timeout_still_fails_fast_once_set_up(free, address):
    """Once set up, a silent server is a timeout after the tick's timeout, not the set-up's."""
    release = threading.Event()
    with serving(free, address) as server:
        client = Client(address, timeout=0.05, connect_timeout=60)
        q = np.array(free.config.start.seed)
        client.step(q, np.zeros(6), 1e-3)
        session = next(iter(server.sessions.values()))
        session.solver.step = lambda *a: release.wait(60)
        begun = time.monotonic()
        with pytest.raises(ServiceError, match="within 0.05 s") as caught:
            client.step(q, np.zeros(6), 1e-3)
        assert caught.value.code == "timeout" and time.monotonic() - begun < 30
        release.set()
        client.close()


# -- the default address -----------------------------------------------------------------------


def test_the_default_address_is_in_the_users_runtime_dir(private_runtime):
    assert wire.default_address() == f"ipc://{private_runtime / 'dampath.ipc'}"


def test_without_a_runtime_dir_dampath_makes_its_own_0700_dir(tmp_path, monkeypatch):
    monkeypatch.delenv("XDG_RUNTIME_DIR", raising=False)
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    old = os.umask(0)  # whatever the umask, the folder is 0700
    try:
        address = wire.default_address()
    finally:
        os.umask(old)
    folder = tmp_path / f"dampath-{os.getuid()}"
    assert address == f"ipc://{folder / 'dampath.ipc'}"
    assert folder.stat().st_mode & 0o777 == 0o700 and folder.stat().st_uid == os.getuid()
    assert wire.default_address() == address  # found again, checked again


def _wrong_mode(folder: Path) -> None:
    folder.mkdir(mode=0o755)
    folder.chmod(0o755)


def _wrong_owner(folder: Path) -> None:
    if os.getuid() != 0:
        pytest.skip("only root can give a folder to another user")
    folder.mkdir(mode=0o700)
    os.chown(folder, 12345, -1)


def _symlink(folder: Path) -> None:
    target = folder.parent / "elsewhere"
    target.mkdir(mode=0o700)
    folder.symlink_to(target)


def _a_file(folder: Path) -> None:
    folder.write_text("")


@pytest.mark.parametrize(
    ("spoil", "message"),
    [
        (_wrong_mode, "has mode 0755, not 0700"),
        (_wrong_owner, "belongs to uid 12345"),
        (_symlink, "is a symlink"),
        (_a_file, "is not a directory"),
    ],
)
@pytest.mark.parametrize("where", ["fallback", "runtime"])
def test_a_folder_another_user_could_write_is_refused(
    tmp_path, monkeypatch, nozzle, where, spoil, message
):
    folder = tmp_path / (f"dampath-{os.getuid()}" if where == "fallback" else "run")
    spoil(folder)
    if where == "fallback":
        monkeypatch.delenv("XDG_RUNTIME_DIR", raising=False)
        monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    else:
        monkeypatch.setenv("XDG_RUNTIME_DIR", str(folder))
    with pytest.raises(ServiceError, match=message) as caught:
        wire.default_address()
    text = str(caught.value)
    assert str(folder) in text and "\n" not in text and len(text) <= 240
    with pytest.raises(ServiceError, match=message):
        server_of(nozzle, "qp", None)
    with pytest.raises(ServiceError, match=message):
        Client()
    assert not (folder / "dampath.ipc").exists()


@pytest.mark.parametrize("kind", ["file", "link", "folder"])
def test_serve_never_replaces_what_is_not_a_socket_at_its_address(tmp_path, free, kind):
    """ZeroMQ unlinks whatever is at an ipc path it binds: a user's file there (or a link,
    or a folder) is refused naming the path, and is left as it was; a stale socket is
    taken."""
    notes = tmp_path / "notes.txt"
    notes.write_text("precious")
    path = tmp_path / "at.ipc"
    if kind == "file":
        path = notes
    elif kind == "link":
        path.symlink_to(notes)
    else:
        path.mkdir()
    with pytest.raises(ServiceError, match="is not a socket") as caught:
        server_of(free, "qp", f"ipc://{path}")
    assert str(path) in str(caught.value)
    assert notes.read_text() == "precious" and (path.exists() or path.is_symlink())
    stale = tmp_path / "stale.ipc"
    with server_of(free, "qp", f"ipc://{stale}"):
        pass  # binds and, closing, removes its socket
    import socket as sockets

    left = sockets.socket(sockets.AF_UNIX)
    left.bind(str(stale))  # a socket nobody listens on, as a server that died leaves
    left.close()
    with server_of(free, "qp", f"ipc://{stale}"):
        assert stale.exists()
    assert not stale.exists()


# -- shutdown ----------------------------------------------------------------------------------

#: When a try signals: at the loading line, at a moment drawn within the loading and the
#: first solver's build, at the ready line, or while requests are being answered.
MOMENTS = ("loading", "within loading", "ready", "answering")
SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _signal_once(path: Path, sent: signal.Signals, moment: str, delay: float) -> str | None:
    """Start ``dampath serve``, signal it at ``moment``; what went wrong, or None."""
    address = f"ipc://{path}"
    process = start_serving(NOZZLE, address)
    busy = threading.Event()
    done = threading.Event()

    def steady_client() -> None:
        with Client(address, timeout=5, connect_timeout=60) as client:
            q = client.server["home"]
            while not done.is_set():
                try:
                    client.step(q, np.zeros(6), 1e-3)
                except ServiceError:
                    return
                busy.set()

    worker = None
    if moment == "within loading":
        time.sleep(delay)  # a moment drawn at random: none is awaited, every one must do
    elif moment in ("ready", "answering"):
        line = process.stdout.readline()
        if "ready at" not in line:
            process.kill()
            return f"not ready: {line!r}"
        if moment == "answering":
            worker = threading.Thread(target=steady_client, daemon=True)
            worker.start()
            busy.wait(60)
    process.send_signal(sent)
    out, err = process.communicate(timeout=120)
    done.set()
    if worker is not None:
        worker.join(30)
    last = out.strip().splitlines()[-1] if out.strip() else ""
    faults = []
    if process.returncode != 0:
        faults.append(f"exit {process.returncode}")
    if not last.startswith(f"dampath serve: stopped by {sent.name} "):
        faults.append(f"last line {last!r}")
    if err:
        faults.append(f"stderr {err!r}")
    if path.exists():
        faults.append("the ipc file is left")
    return f"{sent.name} at {moment} ({delay:.2f} s): {', '.join(faults)}" if faults else None


@pytest.mark.slow  # over 1.5 s: not in make test-fast
def test_serve_always_stops_on_a_signal_with_its_line_exit_0_and_no_noise(tmp_path):
    """16 tries, four at a time: SIGINT and SIGTERM at each moment, twice. Every one ends
    with the closing line, exit code 0, nothing on stderr and the ipc file removed."""
    rng = random.Random(21)
    moments = [(sent, moment) for _ in range(2) for sent in SIGNALS for moment in MOMENTS]
    tries = [  # each its own address
        (tmp_path / f"{k}.ipc", sent, moment, rng.uniform(0.0, 1.5))
        for k, (sent, moment) in enumerate(moments)
    ]
    with ThreadPoolExecutor(4) as pool:
        faults = list(pool.map(lambda args: _signal_once(*args), tries))
    assert [f for f in faults if f] == []


def _catches_sigterm(pid: int) -> bool:
    """Whether process ``pid`` has its own SIGTERM handler (Linux: /proc's SigCgt mask)."""
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith("SigCgt:"):
                    return bool(int(line.split()[1], 16) >> (signal.SIGTERM - 1) & 1)
    except FileNotFoundError:  # the process has gone
        return True
    return False


@pytest.mark.slow  # over 1.5 s: not in make test-fast
@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads /proc's SigCgt")
@pytest.mark.parametrize("sent", SIGNALS, ids=lambda s: s.name)
@pytest.mark.parametrize("command", ["serve", "simulate"])
def test_a_signal_while_the_library_loads_ends_the_command_as_later(tmp_path, command, sent):
    """The ``dampath`` command (``python -m dampath``, the console script's entry) notes
    SIGINT and SIGTERM before the library loads: signalled the moment its handler is set
    (about a second before the library is in), ``serve`` still ends with its closing line
    and exit 0, and another command with its one line and 130 or 143, never a traceback or
    death by the signal."""
    args = {
        "serve": ["serve", str(NOZZLE), "--bind", f"ipc://{tmp_path / 'a.ipc'}"],
        "simulate": ["simulate", str(NOZZLE), "--no-figures", "--out", str(tmp_path / "run")],
    }[command]
    process = subprocess.Popen(
        [sys.executable, "-m", "dampath", *args], stdout=PIPE, stderr=PIPE, text=True
    )
    while not _catches_sigterm(process.pid):  # the launcher's handlers: SIGINT, then SIGTERM
        pass
    process.send_signal(sent)
    out, err = process.communicate(timeout=120)
    if command == "serve":
        assert process.returncode == 0, (out, err)
        assert (
            out.strip().splitlines()[-1] == f"dampath serve: stopped by {sent.name} before serving"
        )
        assert err == ""
    else:
        want = {signal.SIGINT: (130, "interrupted"), signal.SIGTERM: (143, "terminated")}[sent]
        assert process.returncode == want[0]
        assert err == f"dampath: {want[1]}; no results written\n"
        assert not (tmp_path / "run").exists()
