"""The IK service against a bare ZeroMQ echo, and under load.

- Overhead: the demo path's consecutive states stepped through ``dampath serve`` (a
  process of its own); per tick the round trip minus the server's own call of the tick
  (``timings["call"]``: ``IKSolver.step`` as the server timed it) is the service's
  overhead: both ends' code (checks, decoding, encoding) and ZeroMQ's round trip. Beside
  each tick, in the same client process and the same loop (interleaved, the order
  alternating), a bare ZeroMQ echo (DEALER to a ROUTER in a process of its own, pyzmq)
  of messages of that tick's sizes: request and reply. The ratio of the medians is the
  figure of merit: at most 1.5 with the server blocking between requests (no spin). Over
  ipc and tcp loopback; the server blocking, or spinning 2 ms (``--spin``).
- Load: 4 client processes, 25,000 ticks each (cheap ticks: a KAEROT with one box out of
  reach), on ipc; throughput and the round trip's p50, p99 and max; every reply checked
  to be its request's, once.

Run by ``make bench`` (or ``python benchmarks/bench_service.py [ticks]``); writes
``results/service/service.json`` (a results folder of its own) and the service section of
``README.md``, and prints it.
"""

from __future__ import annotations

import json
import multiprocessing
import signal
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import dampath
from dampath import protocol
from dampath.bench import harness, readme
from dampath.bench.states import path_states
from dampath.client import Client
from dampath.realtime import gc_paused
from dampath.results import result_folder
from dampath.scenario import Scenario

HERE = Path(__file__).resolve().parent
CONFIG = HERE.parent / "configs" / "nozzle_dam.yaml"
#: The ratio of the service's overhead to the bare echo it is held to (medians, blocking).
TARGET = 1.5
#: An echo request starts with the size of the reply it asks for (0: stop).
SIZE = struct.Struct("<I")


def serve(config: Path, address: str, *extra: str) -> subprocess.Popen:
    """``dampath serve`` in a process of its own, once ready."""
    command = [sys.executable, "-m", "dampath.cli", "serve", str(config), "--bind", address]
    process = subprocess.Popen([*command, *extra], stdout=subprocess.PIPE, text=True)
    process.stdout.readline()  # loading ...
    line = process.stdout.readline()
    if "ready at" not in line:
        raise RuntimeError(f"dampath serve did not start: {line!r}")
    return process


def stop(process: subprocess.Popen) -> None:
    process.send_signal(signal.SIGINT)
    process.communicate(timeout=30)


class _Sized(Client):
    """A client that keeps the size of its last reply (bytes)."""

    reply = 0

    def _receive(self, deadline, method, timeout):
        frames = super()._receive(deadline, method, timeout)
        self.reply = len(frames[-1])
        return frames


def request_size(q: np.ndarray, xdot_d: np.ndarray, dt: float, target: np.ndarray) -> int:
    """The bytes of a step frame (the same for every state of a run)."""
    return len(protocol.step_request(1, q, xdot_d, dt, target))


def _interleaved(address: str, echo: str, ticks: int, queue) -> None:
    """In a fresh process: the path's states through the service, each beside a bare echo
    of the same sizes, the two in turn (the order alternating)."""
    import zmq

    scenario = Scenario.from_yaml(CONFIG)
    states = path_states(scenario, ticks)
    times = np.zeros((ticks, 3))  # round trip, the server's call, the echo's round trip
    bare = zmq.Context.instance().socket(zmq.DEALER)
    bare.connect(echo)
    request = request_size(states[0][0], states[0][1], scenario.dt, states[0][2])
    with _Sized(address, timeout=10) as client, gc_paused():
        client.step(*states[0][:2], scenario.dt, states[0][2])  # connected, session open
        for k, (q, xdot_d, target) in enumerate(states):
            for turn in (k % 2, 1 - k % 2):
                if turn == 0:
                    begun = time.perf_counter()
                    result = client.step(q, xdot_d, scenario.dt, target)
                    times[k, 0] = time.perf_counter() - begun
                    times[k, 1] = result.timings["call"]
                else:
                    message = SIZE.pack(client.reply) + bytes(request - SIZE.size)
                    begun = time.perf_counter()
                    bare.send_multipart([b"", message])
                    bare.recv_multipart()
                    times[k, 2] = time.perf_counter() - begun
    bare.send_multipart([b"", SIZE.pack(0)])
    bare.recv_multipart()
    bare.close(0)
    queue.put((times, (request, client.reply)))


def _echo_server(address: str) -> None:
    """ZeroMQ's floor: a ROUTER answering each request with the number of bytes its
    first four ask for, until asked for none."""
    import zmq

    context = zmq.Context()
    sock = context.socket(zmq.ROUTER)
    sock.bind(address)
    while True:
        frames = sock.recv_multipart()
        size = SIZE.unpack_from(frames[-1])[0]
        sock.send_multipart([*frames[:-1], bytes(size)])
        if size == 0:
            break
    context.destroy(0)


def in_process(target, *args):
    """``target(*args, queue)`` in a fresh spawned process; what it put on the queue."""
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    process = context.Process(target=target, args=(*args, queue))
    process.start()
    out = queue.get(timeout=900)
    process.join(60)
    return out


def stats(values: np.ndarray) -> dict[str, float]:
    us = 1e6 * np.asarray(values)
    return {
        "median": float(np.median(us)),
        "p95": float(np.percentile(us, 95)),
        "p99": float(np.percentile(us, 99)),
        "max": float(us.max()),
    }


def overhead(ticks: int, folder: Path) -> list[dict]:
    """Every transport, the server blocking or spinning between requests: the service's
    overhead and the bare echo beside it, interleaved, and their ratio."""
    addresses = {
        "ipc": (f"ipc://{folder / 'bench.ipc'}", f"ipc://{folder / 'echo.ipc'}"),
        "tcp": ("tcp://127.0.0.1:5611", "tcp://127.0.0.1:5612"),
    }
    rows = []
    context = multiprocessing.get_context("spawn")
    for transport, (address, echo) in addresses.items():
        for mode, extra in (("blocking", ()), ("spin 2 ms", ("--spin", "0.002"))):
            server = serve(CONFIG, address, *extra)
            bare = context.Process(target=_echo_server, args=(echo,))
            bare.start()
            try:
                times, sizes = in_process(_interleaved, address, echo, ticks)
            finally:
                stop(server)
                bare.join(30)
            service, floor = stats(times[:, 0] - times[:, 1]), stats(times[:, 2])
            rows.append(
                {
                    "transport": transport,
                    "server": mode,
                    "overhead": service,
                    "zeromq_echo": floor,
                    "ratio": {k: service[k] / floor[k] for k in ("median", "p95", "p99")},
                    "round_trip": stats(times[:, 0]),
                    "tick_in_server": stats(times[:, 1]),
                    "bytes": {"request": sizes[0], "reply": sizes[1]},
                }
            )
    return rows


def _client(address: str, ticks: int, seed: int, queue) -> None:
    """One controller of the load test: ``ticks`` steps at states of its own."""
    rng = np.random.default_rng(seed)
    with Client(address, timeout=10) as client:
        limits = client.server["limits"]
        q0 = 0.5 * (limits["lower"] + limits["upper"])
        times, matched = np.zeros(ticks), 0
        for k in range(ticks):
            q = q0 + rng.normal(0.0, 0.02, len(q0))
            begun = time.perf_counter()
            result = client.step(q, np.zeros(6), 1e-3)
            times[k] = time.perf_counter() - begun
            matched += result.qdot.shape == q0.shape
        queue.put((times, matched, client.discarded))


def load(config: Path, folder: Path, clients: int = 4, ticks: int = 25_000) -> dict:
    """The load test: ``clients`` processes of ``ticks`` steps each against one server;
    every reply counted against its request, and the server's own count of requests."""
    address = f"ipc://{folder / 'load.ipc'}"
    server = serve(config, address)
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    workers = [
        context.Process(target=_client, args=(address, ticks, s, queue)) for s in range(clients)
    ]
    begun = time.perf_counter()
    for worker in workers:
        worker.start()
    results = [queue.get(timeout=1800) for _ in workers]
    elapsed = time.perf_counter() - begun
    for worker in workers:
        worker.join(60)
    try:
        with Client(address, timeout=5) as probe:
            served = probe.info()["requests"]
    finally:
        stop(server)
    round_trip = np.concatenate([r[0] for r in results])
    return {
        "clients": clients,
        "ticks": clients * ticks,
        "seconds": elapsed,
        "throughput_per_s": clients * ticks / elapsed,
        "round_trip": stats(round_trip),
        "answered": int(sum(r[1] for r in results)),
        "late_replies": int(sum(r[2] for r in results)),
        "served": served,
        "expected_served": clients * (ticks + 2) + 1,  # info, open, the ticks; the probe
    }


def markdown(result: dict) -> str:
    lines = [
        f"Machine: {result['machine']['cpu']}, {result['machine']['cores']} cores. "
        f"{result['ticks']} consecutive states of the demo path per row, each beside a bare "
        "ZeroMQ echo of its sizes (interleaved). Times in us: median / p95 / p99.",
        "",
        "| transport | server | service overhead | ZeroMQ echo | ratio (median) | "
        "round trip median | tick in the server median |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in result["overhead"]:
        o, e = row["overhead"], row["zeromq_echo"]
        lines.append(
            f"| {row['transport']} | {row['server']} | "
            f"{o['median']:.0f} / {o['p95']:.0f} / {o['p99']:.0f} | "
            f"{e['median']:.0f} / {e['p95']:.0f} / {e['p99']:.0f} | "
            f"**{row['ratio']['median']:.2f}** | {row['round_trip']['median']:.0f} | "
            f"{row['tick_in_server']['median']:.0f} |"
        )
    blocking = [r["ratio"]["median"] for r in result["overhead"] if r["server"] == "blocking"]
    verdict = "met" if max(blocking) <= TARGET else "not met"
    sizes = result["overhead"][0]["bytes"]
    load_ = result["load"]
    lines += [
        "",
        f"Target: the overhead at most {TARGET}x the echo, the server blocking: {verdict} "
        f"(ratios {', '.join(f'{r:.2f}' for r in blocking)}). Messages: "
        f"{sizes['request']} bytes the request, {sizes['reply']} the reply (the last tick's).",
        "",
        f"Load: {load_['clients']} clients, {load_['ticks']} ticks in {load_['seconds']:.1f} s "
        f"({load_['throughput_per_s']:.0f} ticks/s); round trip p50 "
        f"{load_['round_trip']['median']:.0f}, p99 {load_['round_trip']['p99']:.0f}, max "
        f"{load_['round_trip']['max']:.0f} us; {load_['answered']} replies matched, "
        f"{load_['late_replies']} late, {load_['served']} requests served "
        f"(expected {load_['expected_served']}).",
    ]
    return "\n".join(lines)


def main(ticks: int = 2000) -> dict:
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        result = {
            "dampath": dampath.__version__,
            "machine": harness.machine(),
            "ticks": ticks,
            "overhead": overhead(ticks, folder),
            "load": load(HERE.parent / "configs" / "free_space.yaml", folder),
        }
    with result_folder(HERE / "results" / "service", "bench") as staging:  # beside make bench's
        (staging / "service.json").write_text(json.dumps(result, indent=2) + "\n")
    readme.replace_section(HERE / "README.md", markdown(result), "service")
    print(markdown(result))
    return result


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
