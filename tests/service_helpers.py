"""What the service's tests share: a server in a thread, ``dampath serve`` in a process,
raw requests."""

from __future__ import annotations

import subprocess
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import fields
from pathlib import Path

import msgpack
import numpy as np
import pytest

from dampath import protocol as wire
from dampath.cli import FLAGS
from dampath.client import RemoteResult
from dampath.scenario import Scenario
from dampath.service import Server


@contextmanager
def serving(
    scenario: Scenario, address: str | None, method: str = "qp", poll: float = 0.01, **options
) -> Iterator[Server]:
    """A server answering in a thread of this process (idle for ``poll`` s at most)."""
    server = server_of(scenario, method, address, **options)
    stop = threading.Event()
    thread = threading.Thread(target=server.serve, args=(stop.is_set, poll), daemon=True)
    thread.start()
    try:
        yield server
    finally:
        stop.set()
        thread.join(10)
        server.close()


def server_of(scenario: Scenario, method: str, address: str | None, **options) -> Server:
    """The service of ``scenario``'s robot, scene and IK settings, as ``dampath serve``
    builds it (its messages naming the command line's flags)."""
    robot, scene, config = scenario.robot, scenario.scene, scenario.ik_config
    name, rate = scenario.source.name, scenario.config.rate_hz
    options = {"name": name, "rate_hz": rate, "names": FLAGS} | options
    return Server(robot, scene, config, method, None, address, **options)


def start_serving(config: Path, address: str, *extra: str) -> subprocess.Popen:
    """``dampath serve`` started in its own process, once it says it is loading."""
    command = [sys.executable, "-m", "dampath.cli", "serve", str(config), "--bind", address]
    process = subprocess.Popen(
        [*command, *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    line = process.stdout.readline()
    if "dampath serve: loading" not in line:
        process.kill()
        pytest.fail(line + process.communicate()[1])
    return process


def serve_process(config: Path, address: str, *extra: str) -> subprocess.Popen:
    """``dampath serve`` in its own process, once it says it is ready."""
    process = start_serving(config, address, *extra)
    line = process.stdout.readline()
    if "ready at" not in line:
        process.kill()
        pytest.fail(line + process.communicate()[1])
    return process


def request(method: str, params: dict | None = None, ident: int = 7, **override) -> bytes:
    """A request's bytes; ``override`` replaces any of its keys."""
    message = {"v": wire.VERSION, "id": ident, "method": method, "params": params or {}} | override
    return msgpack.packb(message, use_bin_type=True)


def answer(server: Server, payload: bytes, peer: bytes = b"peer") -> dict:
    """The server's reply to ``payload`` from ``peer``, without a socket: a map, a step
    reply as ``{"ok": True, "id", "result": {field: value}}`` (RemoteResult's fields)."""
    return decoded(server.handle(peer, payload))


def decoded(reply: bytes) -> dict:
    """A reply's bytes as a map (a step reply's fields by RemoteResult's names)."""
    if reply[:1] != wire.STEP_REPLY:
        return msgpack.unpackb(reply)
    ident, values = wire.parse_step_reply(reply)
    names = [f.name for f in fields(RemoteResult)]
    return {"ok": True, "id": ident, "result": dict(zip(names, values, strict=True))}


def step_frame(scenario: Scenario, ident: int = 7, **override) -> bytes:
    """A step frame at the scenario's START seed, with its reference's twist and target;
    ``override`` replaces ``q``, ``xdot_d``, ``dt`` or ``target`` (None: no target)."""
    xdot_d, target = scenario.reference(0.0)
    q = np.array(scenario.config.start.seed)
    given = {"q": q, "xdot_d": xdot_d, "dt": scenario.dt, "target": target} | override
    return wire.step_request(ident, given["q"], given["xdot_d"], given["dt"], given["target"])
