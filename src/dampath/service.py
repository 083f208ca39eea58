"""The IK service (``dampath serve``): one tick per request, for a controller in another
process. ZeroMQ ROUTER socket, messages of :mod:`dampath.protocol`, docs/service.md.

A robot, a scene and IK settings are given once. A connection's ``open`` gives
it a session: its own solver, so that the working set W, DAQP's warm start and the
distance engine's state belong to one client and two controllers never share them. A
session belongs to the client's routing id: a client that reconnects with the same id
(``dampath.Client`` does) finds its session again. It ends when its connection does (the
socket monitor's events, and ZeroMQ heartbeats for a peer that hangs), after ``grace``
seconds in which the client may come back, or at once when a new session needs its room.
At most ``max_clients`` sessions live at once.

Requests are answered one at a time, in order of arrival. A reply to a client that has gone
is dropped by ZeroMQ; nothing waits for it. Whatever a request holds, it gets a reply: a
malformed one an error naming the problem, a tick that raises an error reply with the
error's type and message, and the server goes on.

Its size (over 400 lines): the sessions' lives (the socket monitor's connections, the
fds each message carries, the grace) and the handlers share one server's state; binding
and CURVE are the rest.
"""

from __future__ import annotations

import gc
import ipaddress
import os
import socket
import stat
import struct
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import zmq

import dampath
from dampath import errors, protocol
from dampath.config import IKConfig
from dampath.errors import DampathError, InputError, ServiceError, as_positive
from dampath.methods import fingerprint, make
from dampath.protocol import ProtocolError, array, from_array
from dampath.realtime import gc_paused
from dampath.robots.robot import Robot
from dampath.scene import Scene
from dampath.solver import IKSolver

#: Bytes: ZeroMQ drops a connection that sends a larger message, unread.
HARD_LIMIT = 16 << 20
#: The most ids a ``reset`` takes.
MAX_IDS = protocol.MAX_ELEMENTS
#: Seconds between two looks for sessions whose grace is over, while requests come in.
EXPIRE_EVERY = 0.1
#: The socket monitor's events the server follows: a connection made, a connection ended.
EVENTS = zmq.EVENT_ACCEPTED | zmq.EVENT_DISCONNECTED
#: A monitor event's first frame: the event (uint16) and its value, here the fd (uint32).
EVENT = struct.Struct("=HI")


#: What the messages call the server's options; ``dampath serve`` passes its flags.
NAMES = {
    "max_clients": "max_clients",
    "allow_remote": "allow_remote",
    "keys": "keys",
    "keygen": "dampath.service.keygen(DIR)",
}


@dataclass(slots=True)
class Session:
    """One client's solver, its number (the n-th session this server opened), its
    requests, and since when (``time.monotonic``, s) it has had no connection (None:
    connected)."""

    solver: IKSolver
    number: int
    requests: int = 0
    detached: float | None = None


class Server:
    """The service of ``robot`` in ``scene`` with IK settings ``config``, ``method`` ("qp"
    or "working-set") and QP backend ``backend`` (default: the config's), bound to
    ``address`` (default: :func:`dampath.protocol.default_address`). ``name`` says what it
    serves (``info``'s ``scenario``: ``dampath serve`` gives the scenario file's name) and
    ``rate_hz`` the control rate it is meant for (``info``'s ``rate_hz`` and ``dt``).

    ``address`` is ``ipc://PATH`` or ``tcp://HOST:PORT``; HOST must be a loopback address
    unless ``allow_remote``, which needs ``keys``: a folder of :func:`keygen`, whose
    server key pair is used and whose ``authorized/`` public keys may connect (CURVE).
    ``max_clients`` sessions at once; a session outlives its connection by ``grace`` s; a
    peer that answers no ZeroMQ heartbeat for ``heartbeat`` s (pings every third of it)
    is disconnected. ``names``: what the messages call the options (the CLI: its flags).
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        config: IKConfig,
        method: str = "qp",
        backend: str | None = None,
        address: str | None = None,
        *,
        name: str = "",
        rate_hz: float = 1000.0,
        allow_remote: bool = False,
        keys: Path | None = None,
        max_clients: int = 8,
        grace: float = 5.0,
        heartbeat: float = 3.0,
        names: dict[str, str] = NAMES,
    ) -> None:
        self.address = address or protocol.default_address()
        self.names = names
        check_address(self.address, allow_remote, keys, names)
        rate_hz = as_positive("rate_hz", rate_hz, "Hz")
        if max_clients < 1:
            raise ServiceError(f"max_clients must be at least 1, got {max_clients}")
        self.robot, self.scene, self.config = robot, scene, config
        self.method, self.backend = method, backend
        self.max_clients, self.grace = max_clients, grace
        self.prototype = make(robot, scene, config, method, backend)  # checks both
        self.n = robot.n  # joints
        self.info = describe(
            self.prototype, scene, name, fingerprint(robot, scene, config), rate_hz
        )
        self.sessions: dict[bytes, Session] = {}  # by the client's routing id
        self.connections: dict[int, bytes | None] = {}  # fd -> the routing id it carries
        self.heard_on: dict[bytes, int] = {}  # routing id -> the fd it was last heard on
        self.opened = self.requests = self.errors = self.dropped = 0
        self._bound, self._authenticator, self.monitor = False, None, None
        self._created: bytes | None = None  # the peer whose session the request made
        self._expiry = 0.0  # time.monotonic() of the next look for ended sessions
        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.ROUTER)
        try:
            self.socket.setsockopt(zmq.LINGER, 0)
            self.socket.setsockopt(zmq.MAXMSGSIZE, HARD_LIMIT)
            self.socket.setsockopt(zmq.ROUTER_HANDOVER, 1)  # a reconnecting id takes its own
            self.socket.setsockopt(zmq.HEARTBEAT_IVL, max(1, round(heartbeat * 1000 / 3)))
            self.socket.setsockopt(zmq.HEARTBEAT_TIMEOUT, max(1, round(heartbeat * 1000)))
            self.monitor = _monitor(self.context, self.socket)
            if keys:
                self._authenticator = _secure(self.context, self.socket, keys, names)
            bind(self.socket, self.address)
            self._bound = True
        except BaseException:
            self.close()
            raise

    def serve(
        self, stop: Callable[[], bool] = lambda: False, poll: float = 0.1, spin: float = 0.0
    ) -> None:
        """Answer requests until ``stop()``, asked after each and at least every ``poll``
        s (a signal noted while it waits ends it within ``poll``). After each reply, look
        for the next request without sleeping for ``spin`` s: a thread that sleeps can
        wake slowly (docs/service.md, Latency). The cyclic garbage collector is paused
        meanwhile (:func:`dampath.realtime.gc_paused`): answering makes no reference
        cycles, and an error reply's are collected at once."""
        sock = self.socket
        sock.setsockopt(zmq.RCVTIMEO, max(1, round(poll * 1000)))
        with gc_paused():
            while not stop():
                try:
                    frames = sock.recv_multipart(copy=False)  # blocking: the fastest wake-up
                except zmq.Again:  # idle for poll s
                    self.follow()
                    self.expire()
                    continue
                self.receive(frames)
                until = time.perf_counter() + spin
                while time.perf_counter() < until and not stop():
                    if sock.poll(0):
                        self.receive(sock.recv_multipart(copy=False))
                        until = time.perf_counter() + spin

    def receive(self, frames: list[zmq.Frame]) -> None:
        """Answer one message from the ROUTER socket (its frames, the first the routing id,
        read with its connection), unless its connection has gone: a request left behind by
        a client that went or reconnected, which nobody waits for. What can wait is done
        after the reply: the monitor's events, an error's garbage, the ended sessions."""
        peer, fd = frames[0].bytes, frames[0].get(zmq.SRCFD)
        if self.connections.get(fd) != peer:  # a new connection, or one that has gone
            self.follow()  # every connection event up to this message
            if not self._current(peer, fd):
                self.dropped += 1
                return
        errors = self.errors
        self.answer([frame.bytes for frame in frames])
        self.follow()
        if self.errors != errors:
            gc.collect(0)  # a raise from inside an except block leaves a cycle (its frame)
        if time.monotonic() > self._expiry:  # busy: the idle loop's look, now and then
            self.expire()

    def answer(self, frames: list[bytes]) -> None:
        """Reply to one message from the ROUTER socket: [peer, b"", request] from REQ,
        [peer, request] from DEALER (the reply keeps the envelope)."""
        peer, envelope, body = frames[0], frames[1:-1], frames[-1]
        if envelope not in ([], [b""]):
            out = protocol.error(
                None, "malformed", "a request is one frame (after REQ's empty one)"
            )
        else:
            out = self.handle(peer, body)
        if self._created != peer:  # a tick's reply: ZeroMQ drops it if no one is there
            self.socket.send_multipart([peer, *envelope, out])
            return
        self._created = None  # a new session's: is its client there?
        self.socket.setsockopt(zmq.ROUTER_MANDATORY, 1)  # then a reply to no one is an error
        try:
            self.socket.send_multipart([peer, *envelope, out], zmq.NOBLOCK)
        except zmq.Again:  # its client reads no replies: this one is dropped
            self.dropped += 1
        except zmq.ZMQError as exc:
            if exc.errno != zmq.EHOSTUNREACH:
                raise
            self._detach(peer)  # gone before the session was made (its stale request)
        finally:
            self.socket.setsockopt(zmq.ROUTER_MANDATORY, 0)

    def handle(self, peer: bytes, payload: bytes) -> bytes:
        """The reply's bytes to ``payload`` from the client of routing id ``peer``; never
        raises."""
        self.requests += 1
        ident: object = None
        try:
            if payload[:1] == protocol.STEP:  # the tick: a frame, not a map
                ident, q, xdot_d, dt, target = protocol.parse_step(payload, self.n)
                return _step(self._session(peer).solver, ident, q, xdot_d, dt, target)
            ident, method, params = protocol.parse_request(payload)
            if method == "open":
                result = self.open(peer)
            else:
                solver = self.prototype  # info, fk: no session's state
                if method in protocol.SESSION_METHODS:
                    solver = self._session(peer).solver
                result = HANDLERS[method](self, solver, params)
            return protocol.reply(ident, result)
        except ProtocolError as exc:
            kind = "InputError" if exc.code == "bad_field" else "ProtocolError"
            out = protocol.error(exc.ident if ident is None else ident, exc.code, str(exc), kind)
        except DampathError as exc:
            out = protocol.error(ident, "tick_error", str(exc), type(exc).__name__)
        except Exception as exc:  # noqa: BLE001 -- a tick that fails must not stop the service
            where = traceback.extract_tb(exc.__traceback__)[-1]
            message = f"{type(exc).__name__}: {exc} (at {Path(where.filename).name}:{where.lineno})"
            print(f"dampath serve: request failed: {message}", file=sys.stderr)
            out = protocol.error(ident, "internal", message, type(exc).__name__)
        self.errors += 1
        return out

    def open(self, peer: bytes) -> dict[str, Any]:
        """The ``open`` reply: ``peer``'s session, made now (a solver built, ~0.1 s) unless
        it has one; ProtocolError ``busy`` when ``max_clients`` sessions are connected."""
        session = self.sessions.get(peer)
        if session is not None:
            return {"session": session.number, "created": False}
        while len(self.sessions) >= self.max_clients:
            gone = [(s.detached, p) for p, s in self.sessions.items() if s.detached is not None]
            if not gone:
                raise ProtocolError(
                    "busy",
                    f"{len(self.sessions)} clients are connected, the most this server takes "
                    f"({self.names['max_clients']})",
                )
            del self.sessions[min(gone)[1]]  # the longest gone makes room
        self.opened += 1
        solver = make(self.robot, self.scene, self.config, self.method, self.backend)
        self.sessions[peer] = Session(solver, self.opened)
        self._created = peer  # its reply tells whether the client is still there
        return {"session": self.opened, "created": True}

    def _session(self, peer: bytes) -> Session:
        session = self.sessions.get(peer)
        if session is None:
            raise ProtocolError(
                "no_session",
                "this client has no session: send 'open' first (it builds the client's "
                "solver, about 0.1 s)",
            )
        session.requests += 1
        return session

    def live(self) -> int:
        """The sessions whose client is connected."""
        return sum(s.detached is None for s in list(self.sessions.values()))  # list: atomic

    def follow(self) -> None:
        """Take in the socket monitor's events: connections made and ended. A session whose
        client's connection ended is detached, for ``grace`` s."""
        while self.monitor.get(zmq.EVENTS) & zmq.POLLIN:
            event, fd = EVENT.unpack_from(self.monitor.recv_multipart()[0])
            if event == zmq.EVENT_ACCEPTED:
                self.connections[fd] = None
                continue
            peer = self.connections.pop(fd, None)
            if peer is not None and self.heard_on.get(peer) == fd:
                self._detach(peer)

    def _current(self, peer: bytes, fd: int) -> bool:
        """Whether a message from ``peer`` on connection ``fd`` can come from a connection
        that is still there: not if ``fd``'s last event was its end. A second routing id
        heard on one fd means the first one's connection there has ended (the fd was reused,
        or a reconnection with the same id gave the old connection another): the first one's
        session is detached; so is a new session's whose reply finds no connection."""
        if fd not in self.connections:
            return False  # ended: its event was taken in before this message was read
        owner = self.connections[fd]
        if owner is not None and owner != peer and self.heard_on.get(owner) == fd:
            self._detach(owner)
        self.connections[fd] = peer
        self.heard_on[peer] = fd
        session = self.sessions.get(peer)
        if session is not None:
            session.detached = None
        return True

    def _detach(self, peer: bytes) -> None:
        """``peer``'s connection has ended: its session waits ``grace`` s for it."""
        self.heard_on.pop(peer, None)
        session = self.sessions.get(peer)
        if session is not None and session.detached is None:
            session.detached = time.monotonic()

    def expire(self) -> None:
        """End the sessions whose client has been gone for more than ``grace`` s (looked
        for when idle, and every ``EXPIRE_EVERY`` s while requests come in)."""
        now = time.monotonic()
        self._expiry = now + EXPIRE_EVERY
        gone = [p for p, s in self.sessions.items() if s.detached is not None]
        for peer in gone:
            if now - self.sessions[peer].detached > self.grace:  # type: ignore[operator]
                del self.sessions[peer]

    def close(self) -> None:
        """Unbind and release the socket (the ipc file too, if this server bound it)."""
        if self.monitor is not None:
            self.socket.disable_monitor()
            self.monitor.close(linger=0)
        self.socket.close(linger=0)
        if self._authenticator is not None:
            self._authenticator.stop()
        self.context.term()
        if self._bound and self.address.startswith("ipc://"):
            path = self.address[6:]
            if _socket_or_nothing(path):  # not a file put there since
                Path(path).unlink(missing_ok=True)

    def __enter__(self) -> Server:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _monitor(context: zmq.Context, sock: zmq.Socket) -> zmq.Socket:
    """The socket monitor of ``sock``: a PAIR socket receiving its ``EVENTS``, none ever
    dropped (no high-water mark: a missed end of a connection would keep its session)."""
    endpoint = f"inproc://dampath-monitor-{id(sock)}"
    sock.monitor(endpoint, EVENTS)
    events = context.socket(zmq.PAIR)
    events.setsockopt(zmq.RCVHWM, 0)
    events.setsockopt(zmq.LINGER, 0)
    events.connect(endpoint)
    return events


def describe(
    solver: IKSolver, scene: Scene, name: str, digest: str, rate_hz: float
) -> dict[str, Any]:
    """The ``info`` reply: what a client needs to talk to this service and to build its
    targets (poses in the world frame, as ``target`` and ``fk``)."""
    robot = solver.robot
    names = [name for limit in solver.limits for name in limit.names]
    pairs = list(solver.engine.names) if solver.engine is not None else []
    return {
        "protocol": protocol.VERSION,
        "dampath": dampath.__version__,
        "method": solver.method,
        "backend": getattr(solver, "solver", ""),
        "scenario": name,
        "scenario_digest": digest,
        "rate_hz": float(rate_hz),
        "dt": 1.0 / rate_hz,
        "max_request": protocol.MAX_REQUEST,
        "statuses": [status.value for status in protocol.STATUSES],
        "timings": list(protocol.TIMINGS),
        "robot": {
            "name": robot.name,
            "joints": list(robot.joint_names),
            "joint_numbers": [int(k) for k in robot.joint_numbers],
            "prismatic": [bool(p) for p in robot.is_prismatic],
            "tool_frame": robot.tool_frame,
        },
        "limits": {
            "lower": array(robot.limits.lower),
            "upper": array(robot.limits.upper),
            "velocity": array(solver.velocity),
            "recovery_band": array(solver.band),
        },
        "home": None if scene.home_q is None else array(scene.home(robot.n)),
        "base_pose": array(robot.base_pose),
        "frames": {name: array(pose) for name, pose in scene.frames.items()},
        "rows": names[: len(names) - len(pairs)],
        "distance_pairs": pairs,
        "first_distance_id": len(names) - len(pairs) + 1,
        "parts": scene.part_names,
    }


def _info(server: Server, solver: IKSolver, params: dict) -> dict:
    return {**server.info, "clients": server.live(), "requests": server.requests}


def _step(
    solver: IKSolver, ident: int, q: np.ndarray, xdot_d: np.ndarray, dt: float, target: Any
) -> bytes:
    """The step reply to a step frame: the in-process call, timed (``call``)."""
    began = time.perf_counter()
    result = solver.step(q, xdot_d, dt, target)
    result.timings["call"] = time.perf_counter() - began  # as the server made the call
    return protocol.step_reply(ident, result, result.problem.rows.ids)


def _reset(server: Server, solver: IKSolver, params: dict) -> dict:
    ids = params.get("working_set", [])
    if isinstance(ids, bytes):  # an i8 array
        ids = from_array("working_set", ids, (-1,), "i8").tolist()
    try:
        ids = errors.row_ids(ids, "field 'working_set'", MAX_IDS)
    except InputError as exc:
        raise ProtocolError("bad_field", str(exc)) from None
    solver.reset(ids)  # InputError, the session unchanged, for an id that is no row
    return {"working_set": sorted(set(ids))}


def _distances(server: Server, solver: IKSolver, params: dict) -> dict:
    q = from_array("q", _field(params, "q"), (solver.robot.n,))
    report = solver.distances(q)
    if report is None:
        return {"minimum": None, "pair": None, "per_part": {}, "distance": array(np.zeros(0))}
    pair, minimum = report.minimum()
    per_part = report.per_part(server.scene.part_names)
    return {
        "minimum": minimum,
        "pair": pair,
        "per_part": {part: {"pair": p, "distance": d} for part, (p, d) in per_part.items()},
        "distance": array(report.distance),
        "exact": array(report.exact.astype(np.int64)),
    }


def _fk(server: Server, solver: IKSolver, params: dict) -> dict:
    q = from_array("q", _field(params, "q"), (solver.robot.n,))
    return {"pose": array(solver.fk(q))}


def _field(params: dict, name: str) -> Any:
    """The request's field ``name``, or ProtocolError ``bad_field``."""
    try:
        return params[name]
    except KeyError:
        raise ProtocolError("bad_field", f"field {name!r} is missing") from None


HANDLERS: dict[str, Callable[[Server, IKSolver, dict], dict]] = {
    "info": _info,
    "reset": _reset,
    "distances": _distances,
    "fk": _fk,
}


def check_address(
    address: str, allow_remote: bool, keys: Path | None, names: dict[str, str] = NAMES
) -> None:
    """``ipc://PATH`` or ``tcp://HOST:PORT`` (:func:`dampath.protocol.check_address`), HOST a
    loopback address unless ``allow_remote``, which needs CURVE ``keys``; else ServiceError."""
    if allow_remote and keys is None:
        raise ServiceError(
            f"{names['allow_remote']} needs CURVE keys: make them with {names['keygen']}, "
            f"then pass {names['keys']} DIR"
        )
    protocol.check_address(address)
    host = address[6:].rpartition(":")[0]
    if address.startswith("tcp://") and not allow_remote and not _loopback(host.strip("[]")):
        raise ServiceError(
            f"address {address!r} is not a loopback address: the service binds to "
            f"127.0.0.1 or ::1 only, unless {names['allow_remote']} (with CURVE keys)"
        )


def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # "*", an interface name, a host name


def bind(sock: zmq.Socket, address: str) -> None:
    """Bind, refusing an address another server already holds (ZeroMQ would take over a
    live ipc path silently)."""
    if address.startswith("ipc://"):
        path = address[6:]
        if _listening(path):
            raise ServiceError(f"{address} is in use: another dampath serve answers there")
        if not _socket_or_nothing(path):  # ZeroMQ would unlink whatever is there
            raise ServiceError(
                f"{address}: {path} exists and is not a socket; dampath serve does not "
                "replace it (remove it, or bind another address)"
            )
        Path(path).unlink(missing_ok=True)  # a stale socket from a server that died
    try:
        sock.bind(address)
    except zmq.ZMQError as exc:
        if exc.errno == zmq.EADDRINUSE:
            raise ServiceError(f"{address} is in use: another server listens there") from None
        raise ServiceError(f"cannot bind {address}: {exc.strerror}") from None


def _socket_or_nothing(path: str) -> bool:
    """Whether ``path`` is a Unix socket (not followed if a symlink) or nothing."""
    try:
        return stat.S_ISSOCK(os.lstat(path).st_mode)
    except FileNotFoundError:
        return True


def _listening(path: str) -> bool:
    probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        probe.connect(path)
    except OSError:
        return False
    finally:
        probe.close()
    return True


def keygen(folder: Path) -> list[Path]:
    """CURVE key pairs in ``folder``: ``server.key`` / ``server.key_secret`` and
    ``client.key`` / ``client.key_secret``, and ``authorized/client.key``, the public keys a
    server with ``--keys folder`` lets in (add others there). Refuses to overwrite."""
    import shutil

    import zmq.auth

    folder = Path(folder)
    existing = [
        p for p in (folder / "server.key_secret", folder / "client.key_secret") if p.exists()
    ]
    if existing:
        raise ServiceError(f"{existing[0]} exists; keys are never overwritten")
    (folder / "authorized").mkdir(parents=True, exist_ok=True)
    zmq.auth.create_certificates(str(folder), "server")
    zmq.auth.create_certificates(str(folder), "client")
    shutil.copy(folder / "client.key", folder / "authorized" / "client.key")
    for secret in (folder / "server.key_secret", folder / "client.key_secret"):
        secret.chmod(0o600)
    return sorted(p for p in folder.rglob("*.key*"))


def _secure(context: zmq.Context, sock: zmq.Socket, keys: Path, names: dict[str, str]):
    """CURVE on ``sock``: the server's key pair from ``keys``, clients in ``keys/authorized``."""
    import zmq.auth
    from zmq.auth.thread import ThreadAuthenticator

    secret, authorized = Path(keys) / "server.key_secret", Path(keys) / "authorized"
    if not secret.is_file() or not authorized.is_dir():
        raise ServiceError(
            f"{names['keys']} {str(keys)!r} holds no server.key_secret and authorized/"
        )
    public, private = zmq.auth.load_certificate(str(secret))
    authenticator = ThreadAuthenticator(context)
    authenticator.start()
    authenticator.configure_curve(domain="*", location=str(authorized))
    sock.curve_secretkey, sock.curve_publickey, sock.curve_server = private, public, True
    return authenticator
