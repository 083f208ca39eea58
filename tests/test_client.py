"""dampath.Client on its own: bad arguments refused before anything is sent, bad timeouts and
addresses at once, a server that is down a clear error within the timeout."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

zmq = pytest.importorskip("zmq", reason="the service extra (dampath[service]) is not installed")
msgpack = pytest.importorskip("msgpack")

from dampath import InputError, ServiceError  # noqa: E402
from dampath.client import Client  # noqa: E402
from service_helpers import (  # noqa: E402
    serving,
)


def test_a_bad_argument_is_refused_by_the_client_before_anything_is_sent(free, address):
    q = np.array(free.config.start.seed)
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with serving(free, address) as server, Client(address, timeout=5) as client:
        client.step(q, np.zeros(6), 1e-3)
        sent = server.requests
        cases = [
            (lambda: client.step(q[:5], np.zeros(6), 1e-3), "q must have shape"),
            (lambda: client.step(np.full(8, np.nan), np.zeros(6), 1e-3), "q must be finite"),
            (lambda: client.step(["a"] * 8, np.zeros(6), 1e-3), "q must hold real numbers"),
            (lambda: client.step(q, np.full(6, 1e9), 1e-3), "xdot_d must be at most 1000"),
            (lambda: client.step(q, np.zeros(6), True), "dt must be a real number"),
            (lambda: client.step(q, np.zeros(6), "0.001"), "dt must be a real number"),
            (lambda: client.step(q, np.zeros(6), -1.0), "dt must be a finite number"),
            (lambda: client.step(q, np.zeros(6), math.nan), "dt must be a finite number"),
            (lambda: client.step(q, np.zeros(6), 1e-3, np.eye(3)), "target must have shape"),
            (lambda: client.step(q, np.zeros(6), 1e-3, bad), "target must have an orthonormal"),
            (lambda: client.reset([True]), "working_set"),
            (lambda: client.reset("12"), "working_set"),
            (lambda: client.reset([1.5]), "working_set"),
            (lambda: client.distances(q[:3]), "q must have shape"),
            (lambda: client.fk(np.full(8, np.inf)), "q must be finite"),
        ]
        for call, message in cases:
            with pytest.raises(InputError, match=message):
                call()
        assert server.requests == sent


@pytest.mark.parametrize(
    ("options", "error", "message"),
    [
        ({"timeout": math.nan}, InputError, "timeout must be a finite number of seconds"),
        ({"timeout": math.inf}, InputError, "timeout must be a finite number of seconds"),
        ({"timeout": -1.0}, InputError, "timeout must be a finite number of seconds"),
        ({"timeout": 0}, InputError, "timeout must be a finite number of seconds"),
        ({"timeout": True}, InputError, "timeout must be a real number"),
        ({"timeout": "1"}, InputError, "timeout must be a real number"),
        ({"connect_timeout": math.nan}, InputError, "connect_timeout must be a finite"),
        ({"connect_timeout": False}, InputError, "connect_timeout must be a real number"),
        ({"address": "udp://127.0.0.1:5601"}, ServiceError, "must be ipc://PATH or tcp://"),
        ({"address": "tcp://127.0.0.1"}, ServiceError, "needs a host and a port"),
        ({"address": "tcp://:5601"}, ServiceError, "needs a host and a port"),
        ({"address": "ipc://"}, ServiceError, "must be ipc://PATH or tcp://"),
        ({"address": 5601}, ServiceError, "address must be a string"),
        ({"keys": "/nonexistent/keys"}, ServiceError, "keys '/nonexistent/keys'"),
    ],
)
def test_a_client_with_a_bad_timeout_or_address_is_refused_at_once(options, error, message):
    options = {"address": "ipc:///nonexistent/ik.ipc"} | options
    with pytest.raises(error, match=message) as caught:
        Client(**options)
    assert "\n" not in str(caught.value) and len(str(caught.value)) <= 240


def test_a_server_that_is_down_is_a_clear_error_within_the_timeout(address):
    client = Client(address, timeout=0.3, connect_timeout=0.3)
    begun = time.monotonic()
    with pytest.raises(ServiceError, match="no server at") as caught:
        client.step(np.zeros(8), np.zeros(6), 1e-3)
    assert time.monotonic() - begun < 1.5 and caught.value.code == "timeout"
