"""``dampath.Client``: the IK service from Python, with the in-process call's interface.

``Client(address).step(q, xdot_d, dt, target)`` returns a :class:`~dampath.StepResult`
with the fields of ``VelocityIK.step``'s (``problem`` is None: it stays in the server).
The first call of a client connects and opens its session (the server builds its solver,
about 0.1 s), waiting at most ``connect_timeout``; every call after that waits at most
``timeout``: a server that is down, or that does not answer, is a
:class:`~dampath.errors.ServiceError`, never a hang. Arguments are checked here, before
anything is sent, by the in-process call's own checks (shapes, real finite numbers, the
twist's and the period's bounds, rigid targets, integer row ids); what needs the robot (a
q inside its joint limits or recovery band, a target within the task's reach, an id that
is a row) the server checks, and its error is raised here as the library's. A late reply
to a call that timed out is recognised by its id and dropped; after a timeout the client
connects afresh, with the same routing id, so that its session is found again and nothing
it sent before reaches the server later.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import zmq
import zmq.auth

from dampath import errors, protocol
from dampath.errors import (
    ServiceError,
    as_period,
    as_pose,
    as_twist,
    as_vector,
    as_wait,
    row_ids,
)
from dampath.protocol import array, from_array
from dampath.result import StepResult

if TYPE_CHECKING:
    from dampath.clearance import DistanceReport
    from dampath.solver import IKSolver

#: Errors a server sends back that are raised as the library's own types.
RAISED = {
    name: getattr(errors, name)
    for name in (
        "InputError",
        "ConfigError",
        "NumericalError",
        "RobotModelError",
        "ScenarioError",
        "ConcurrencyError",
    )
}


@dataclass(frozen=True)
class Clearance:
    """The ``distances`` reply: the smallest distance (m) and its pair, per scene part (and
    ``robot``) the nearest pair and distance, and per monitored pair (``names``, in the
    server's order) the distance, exact where ``exact`` and a lower bound elsewhere."""

    minimum: float
    pair: str
    per_part: dict[str, tuple[str, float]]
    names: tuple[str, ...]
    distance: np.ndarray
    exact: np.ndarray


@dataclass(slots=True)
class RemoteResult(StepResult):
    """A tick's answer from the service: a :class:`~dampath.StepResult` (``problem`` None)
    with ``row_ids``, the ids of ``duals`` (in process: ``problem.rows.ids``)."""

    row_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64), repr=False)


class Client:
    """A connection to ``dampath serve`` at ``address`` (default: the default address,
    :func:`dampath.protocol.default_address`). The first call connects and opens the
    session within ``connect_timeout`` s; each call then waits at most ``timeout`` s.
    ``keys``: a folder of ``dampath serve --keygen`` for a server started with
    ``--allow-remote`` (CURVE). ``spin``: wait for a reply by polling, never sleeping (a
    core of its own; docs/service.md, Latency)."""

    def __init__(
        self,
        address: str | None = None,
        timeout: float = 1.0,
        *,
        connect_timeout: float = 5.0,
        keys: Path | str | None = None,
        spin: bool = False,
    ) -> None:
        self.timeout = as_wait("timeout", timeout)
        self.connect_timeout = as_wait("connect_timeout", connect_timeout)
        if address is None:
            address = protocol.default_address()
        self.address = protocol.check_address(address)
        self._curve = _curve_keys(Path(keys)) if keys is not None else None
        self.spin = bool(spin)
        self.context = zmq.Context.instance()
        # The session's key: 16 random bytes, the same across reconnections (ZeroMQ's
        # routing id; no other client can guess it, and so take the session over).
        self.routing_id = b"dampath:" + os.urandom(16)
        self._ident = 0
        self.discarded = 0  # late replies dropped (to calls that timed out)
        self.session: int | None = None  # the server's number of this client's session
        self.opened = 0  # sessions this client opened (more than one: the server lost one)
        self._info: dict[str, Any] | None = None
        self._n = 0  # the robot's joints, once the server said
        self._answered = False  # whether the server ever answered (then: per-call waits)
        self._waits: tuple[zmq.Socket, int] | None = None  # the socket's receive timeout (ms)
        self._socket = self._connect()

    def _connect(self) -> zmq.Socket:
        sock = self.context.socket(zmq.DEALER)
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.IMMEDIATE, 1)  # queue nothing for a server that is not there
        sock.setsockopt(zmq.ROUTING_ID, self.routing_id)
        if self._curve is not None:
            sock.curve_publickey, sock.curve_secretkey, sock.curve_serverkey = self._curve
        try:
            sock.connect(self.address)
        except zmq.ZMQError as exc:
            sock.close(0)
            raise ServiceError(f"cannot connect to {self.address!r}: {exc.strerror}") from None
        return sock

    def call(self, method: str, params: dict[str, Any]) -> dict[str, Any]:
        """One request and its reply's ``result`` (the session opened first when the
        method needs one); an error reply raises."""
        return self._in_session(method, lambda ident: protocol.request(method, params, ident))

    def _in_session(self, method: str, encode: Callable[[int], bytes]) -> Any:
        """:meth:`_call`, the session opened first when ``method`` needs one, and opened
        again (the request sent again) if the server lost it."""
        if method in protocol.SESSION_METHODS and self.session is None:
            self.open()
        try:
            return self._call(method, encode, self.timeout)
        except ServiceError as exc:
            if exc.code != "no_session":
                raise
        self.session = None  # the server lost it (restarted, or we were gone too long)
        self.open()
        return self._call(method, encode, self.timeout)

    def open(self) -> int:
        """Open this client's session (the server builds its solver), waiting at most
        ``connect_timeout``; its number. Called by the first call that needs it."""
        encode = lambda ident: protocol.request("open", {}, ident)  # noqa: E731
        reply = self._call("open", encode, self.connect_timeout)
        self.session = int(reply["session"])
        self.opened += bool(reply["created"])
        return self.session

    def _call(self, method: str, encode: Callable[[int], bytes], timeout: float) -> Any:
        """Send ``encode(id)`` and wait for the reply of that id: a map's ``result``, or a
        step reply's :class:`RemoteResult`; an error reply raises."""
        self._ident += 1
        ident, deadline = self._ident, time.monotonic() + timeout
        frames = [b"", encode(ident)]
        try:
            self._socket.send_multipart(frames, zmq.NOBLOCK)
        except zmq.Again:  # not connected (yet): IMMEDIATE queues nothing until then
            wait = timeout if self._answered else max(timeout, self.connect_timeout)
            if not self._socket.poll(wait * 1000, zmq.POLLOUT):
                self._fail(f"no server at {self.address} (waited {wait:g} s to connect)")
            deadline = time.monotonic() + timeout
            self._socket.send_multipart(frames)
        while True:
            payload = self._receive(deadline, method, timeout)[-1]
            try:
                if payload[:1] == protocol.STEP_REPLY:
                    got, fields = protocol.parse_step_reply(payload)
                    if got == ident:
                        self._answered = True
                        return RemoteResult(*fields)
                    message = None
                else:
                    message = protocol.unpack(payload)
            except protocol.ProtocolError:  # not a reply of this protocol: not ours
                message = None
            if isinstance(message, dict) and message.get("id") == ident:
                break
            self.discarded += 1
        self._answered = True
        if message.get("ok") is True and isinstance(message.get("result"), dict):
            return message["result"]
        raise _raised(message.get("error"))

    def _receive(self, deadline: float, method: str, timeout: float) -> list[bytes]:
        """The next message, waiting (or, with ``spin``, polling) until ``deadline``."""
        sock = self._socket
        if self.spin:
            while time.monotonic() < deadline:
                try:
                    return sock.recv_multipart(zmq.NOBLOCK)
                except zmq.Again:
                    os.sched_yield()  # ZeroMQ's I/O threads may need this CPU
        else:
            left = deadline - time.monotonic()
            if left > 0:  # a blocking receive: the fastest wake-up (a poll first costs ~20 us)
                wait = max(1, math.ceil(left * 1000))
                if self._waits != (sock, wait):  # mostly the same wait: set once
                    sock.setsockopt(zmq.RCVTIMEO, wait)
                    self._waits = (sock, wait)
                try:
                    return sock.recv_multipart()
                except zmq.Again:
                    pass
        self._fail(f"no reply from {self.address} within {timeout:g} s to {method!r}")
        raise AssertionError  # _fail raises

    def _fail(self, text: str) -> None:
        self._socket.close(0)
        self._socket = self._connect()
        raise ServiceError(text, "timeout")

    @property
    def server(self) -> dict[str, Any]:
        """The server's ``info``, asked once (within ``connect_timeout``)."""
        if self._info is None:
            encode = lambda ident: protocol.request("info", {}, ident)  # noqa: E731
            self._info = self._decode_info(self._call("info", encode, self.connect_timeout))
            self._n = len(self._info["robot"]["joints"])
        return self._info

    def info(self) -> dict[str, Any]:
        """The ``info`` reply (docs/service.md), arrays as numpy arrays."""
        return self._decode_info(self.call("info", {}))

    @staticmethod
    def _decode_info(info: dict[str, Any]) -> dict[str, Any]:
        if info.get("protocol") != protocol.VERSION:
            raise ServiceError(
                f"the server speaks protocol {info.get('protocol')!r}; this client "
                f"{protocol.VERSION}: update the one that is older"
            )
        try:
            n = len(info["robot"]["joints"])
            limits = info["limits"]
            for key in ("lower", "upper", "velocity", "recovery_band"):
                limits[key] = from_array(key, limits[key], (n,))
            if info["home"] is not None:
                info["home"] = from_array("home", info["home"], (n,))
            info["base_pose"] = from_array("base_pose", info["base_pose"], (4, 4))
            info["frames"] = {k: from_array(k, v, (4, 4)) for k, v in info["frames"].items()}
        except (KeyError, TypeError, AttributeError, protocol.ProtocolError) as exc:
            raise ServiceError(
                f"the server's info is not protocol {protocol.VERSION}: {exc}"
            ) from None
        return info

    @property
    def n(self) -> int:
        """The robot's number of joints, as the server says."""
        return self._n or len(self.server["robot"]["joints"])

    def step(self, q: object, xdot_d: object, dt: object, target: object = None) -> RemoteResult:
        """One tick, as :meth:`dampath.IKSolver.step`: ``q`` (n,), ``xdot_d`` (6,), ``dt``
        (s), optional ``target`` (4x4, world: :meth:`fk`). Sent as a step frame."""
        q, xdot_d, dt = as_vector("q", q, self.n), as_twist(xdot_d), as_period(dt)
        if target is not None:
            target = as_pose("target", target)
        return self._in_session(
            "step", lambda ident: protocol.step_request(ident, q, xdot_d, dt, target)
        )

    def reset(self, working_set: object = ()) -> None:
        """Start this client's next tick from the rows ``working_set`` (ids): W(0)."""
        self.call("reset", {"working_set": row_ids(working_set, most=protocol.MAX_ELEMENTS)})

    def distances(self, q: object) -> Clearance:
        """The clearance report at ``q`` (n,)."""
        r = self.call("distances", {"q": array(as_vector("q", q, self.n))})
        per_part = {part: (v["pair"], float(v["distance"])) for part, v in r["per_part"].items()}
        return Clearance(
            minimum=r["minimum"],
            pair=r["pair"],
            per_part=per_part,
            names=tuple(self.server["distance_pairs"]),
            distance=from_array("distance", r["distance"], (-1,)),
            exact=from_array("exact", r["exact"], (-1,), "i8").astype(bool),
        )

    def fk(self, q: object) -> np.ndarray:
        """The tool's pose (4x4, m) at ``q`` (n,) in the world frame, the frame of
        ``target``: :meth:`dampath.IKSolver.fk`."""
        r = self.call("fk", {"q": array(as_vector("q", q, self.n))})
        return from_array("pose", r["pose"], (4, 4))

    def close(self) -> None:
        self._socket.close(0)

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _curve_keys(folder: Path) -> tuple[bytes, bytes, bytes]:
    """The client's public and secret keys and the server's public key from ``folder``
    (``client.key_secret``, ``server.key``), or ServiceError."""
    try:
        public, secret = zmq.auth.load_certificate(str(folder / "client.key_secret"))
        server = zmq.auth.load_certificate(str(folder / "server.key"))[0]
    except (OSError, ValueError) as exc:
        raise ServiceError(f"keys {str(folder)!r}: {exc}") from None
    if secret is None:
        raise ServiceError(f"keys {str(folder)!r}: client.key_secret holds no secret key")
    return public, secret, server


def _raised(body: object) -> errors.DampathError:
    """The exception of an error reply: the library's own type when it is one."""
    body = body if isinstance(body, dict) else {}
    message, kind = str(body.get("message", "")), str(body.get("type", ""))
    if kind in RAISED:
        return RAISED[kind](message)
    return ServiceError(f"{body.get('code', 'error')}: {message}", str(body.get("code", "error")))


class Remote:
    """A solver for :func:`dampath.compare.drive` whose ticks are the service's: the
    client's ``step`` and ``reset``; ``local``'s robot and its distances (the checks of a
    simulated run, measured in-process at the same configurations as in-process)."""

    def __init__(self, client: Client, local: IKSolver) -> None:
        self.client, self.local = client, local
        self.method, self.solver = client.server["method"], client.server["backend"]
        self.robot = local.robot

    def step(self, q: object, xdot_d: object, dt: object, target: object = None) -> StepResult:
        return self.client.step(q, xdot_d, dt, target)

    def reset(self, working_set: object = ()) -> None:
        self.client.reset(working_set)

    def distances(self, q: object) -> DistanceReport | None:
        return self.local.distances(q)


def check_serves(
    info: dict[str, Any], digest: str, name: str, methods: list[str], backend: str | None
) -> None:
    """A service (its ``info``) drives a run only of its own method, backend and scenario
    (``digest``: :meth:`dampath.scenario.Scenario.digest` of the scenario file ``name``),
    else ScenarioError."""
    where = f"the service ({info['scenario']}, {info['method']}, {info['backend'] or '-'})"
    if len(methods) != 1 or methods[0] != info["method"]:
        raise errors.ScenarioError(
            f"{where} runs {info['method']} only, not {' and '.join(methods)}"
        )
    if backend is not None and backend != info["backend"]:
        raise errors.ScenarioError(f"{where} solves with {info['backend']}, not {backend}")
    if info["scenario_digest"] != digest:
        raise errors.ScenarioError(
            f"{where} serves another robot, scene or IK settings than {name}"
        )
