"""The IK service's wire format (docs/service.md): step frames for the tick, msgpack maps
for the rest. No pickle, ever. Transport-free: :mod:`dampath.service` and
:mod:`dampath.client` move these bytes over ZeroMQ; both find the default address here.

The tick, the one request a controller sends at its rate, is a **step frame**: a 16-byte
header (``STEP_HEAD``) and then float64s at fixed places; its reply is a step-reply frame
(``REPLY_HEAD``, then float64s, int64s and the active rows' names). The first byte tells a
frame (1: a step, 2: its reply) from a msgpack map (0x80 to 0x8f, 0xde, 0xdf).

Every other request is ``{"v": 4, "id": <uint>, "method": <str>, "params": <map>}``; its
reply is ``{"v": 4, "id": <the request's>, "ok": true, "result": <map>}`` or
``{"v": 4, "id": <the request's, or nil>, "ok": false, "error": {"code", "type",
"message"}}``; an error reply to a step frame is such a map too. An array is a bin of its
elements, little-endian, 8 bytes each, in C order; its dtype (float64 unless the field is
int64) and its shape are the field's, as docs/service.md gives them, so a message carries
no dtype or shape of its own.
"""

from __future__ import annotations

import math
import os
import stat
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import msgpack
import numpy as np

from dampath import kernels
from dampath.errors import DampathError, ServiceError
from dampath.kernels import reference
from dampath.result import StepStatus

if TYPE_CHECKING:
    from dampath.result import StepResult

#: The protocol's version, ``v`` of every map and byte 1 of every frame: the int 4 (3
#: sent the step as a msgpack map; 2 sent arrays as maps of dtype, shape and data; 1 had
#: other reply fields).
VERSION = 4
#: Bytes: a larger request gets the error ``too_large`` and is not read.
MAX_REQUEST = 1 << 20
#: The requests a server answers; those of ``SESSION_METHODS`` need an ``open`` session.
METHODS = ("info", "open", "step", "reset", "distances", "fk")  # step: as a frame
SESSION_METHODS = frozenset({"step", "reset", "distances"})
F8, I8 = np.dtype("<f8"), np.dtype("<i8")
#: The dtypes of arrays on the wire, by the names the docs give them.
DTYPES = {"f8": F8, "i8": I8}
#: The largest array a request may hold (elements), and its bytes.
MAX_ELEMENTS = 4096
LARGEST = 8 * MAX_ELEMENTS


class ProtocolError(DampathError):
    """A message breaks the protocol: ``code`` says how (docs/service.md, Errors)."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.ident: int | None = None  # the request's id, when it could be read


def array(values: np.ndarray) -> bytes:
    """An array (float or integer: sent as f8 or i8) as its wire bytes."""
    return kernels.to_wire((values,))


def from_array(
    field: str, value: object, shape: tuple[int, ...], dtype: str = "f8", copy: bool = True
) -> np.ndarray:
    """The array of ``field`` from its wire bytes ``value``: ``shape`` and ``dtype`` are
    the field's (-1 in a 1-d ``shape``: any length, at most ``MAX_ELEMENTS``); a copy, or
    with ``copy=False`` a read-only view of the message's bytes."""
    if type(value) is bytes:  # the hot path of every tick: one test, then numpy
        size = len(value)
        if len(shape) == 1:
            if (shape[0] == -1 and size % 8 == 0 and size <= LARGEST) or size == 8 * shape[0]:
                values = np.frombuffer(value, DTYPES[dtype])
                return values.copy() if copy else values
        elif size == 8 * math.prod(shape):
            values = np.frombuffer(value, DTYPES[dtype]).reshape(shape)
            return values.copy() if copy else values
    raise _array_error(field, value, shape, dtype)


def _array_error(field: str, value: object, shape: tuple[int, ...], dtype: str) -> ProtocolError:
    """What is wrong with the wire bytes that :func:`from_array` refused."""
    want = "(" + ", ".join("n" if w == -1 else str(w) for w in shape) + ")"
    if not isinstance(value, bytes):
        text = f"must be bin (the bytes of an array {want} {dtype}), got {type(value).__name__}"
    elif shape == (-1,) and len(value) > LARGEST:
        text = f"at most {MAX_ELEMENTS} elements ({LARGEST} bytes), got {len(value)} bytes"
    elif shape == (-1,):
        text = f"must be a multiple of 8 bytes (an array (n,) {dtype}), got {len(value)} bytes"
    else:
        size = 8 * math.prod(shape)
        text = f"must be {size} bytes (an array {want} {dtype}), got {len(value)} bytes"
    return ProtocolError("bad_field", f"field {field!r}: {text}")


#: The first byte of a step frame, and of its reply (never a msgpack map's first byte).
STEP, STEP_REPLY = b"\x01", b"\x02"
#: A step frame's header: kind (1), version, flags (bit 0, ``TARGET``: a target follows),
#: n (the joints) and id; then float64s: q (n), xdot_d (6), dt, and the target (16, the
#: 4x4 pose row by row) when flagged.
STEP_HEAD = reference.STEP_HEAD  # one definition, read by the kernels' twins too
TARGET = 1
#: A step reply's header: kind (2), version, status (its index in ``STATUSES``), n and the
#: request's id, then the counts a (active rows), k (all rows), t (task rows) and m
#: (timings); then float64s: qdot (n), multipliers (a), duals (k), task_duals (t),
#: task_residual, timings (m, in ``TIMINGS`` order); int64s: active (a), row_ids (k); then
#: the active rows' names, UTF-8, each followed by a NUL byte.
REPLY_HEAD = reference.REPLY_HEAD
#: A tick's statuses by their code in a step reply.
STATUSES = tuple(StepStatus)
CODES = {status: code for code, status in enumerate(STATUSES)}
#: A step reply's timings (s), in their order: the tick's phases, their sum, and the
#: whole in-process call as the server timed it.
TIMINGS = ("kinematics", "distances", "objective", "assembly", "solve", "total", "call")


def step_request(
    ident: int, q: np.ndarray, xdot_d: np.ndarray, dt: float, target: np.ndarray | None
) -> bytes:
    """A step frame; ``q`` (n,), ``xdot_d`` (6,), ``target`` (4, 4) or None, as checked
    (:func:`dampath.errors.as_vector`, ``as_pose``), ``dt`` a float (s)."""
    if target is None:
        head = STEP_HEAD.pack(STEP[0], VERSION, 0, len(q), ident)
        return kernels.to_wire((head, q, xdot_d, dt))
    head = STEP_HEAD.pack(STEP[0], VERSION, TARGET, len(q), ident)
    return kernels.to_wire((head, q, xdot_d, dt, target))


def parse_step(payload: bytes, n: int) -> tuple[int, np.ndarray, np.ndarray, float, Any]:
    """``(id, q, xdot_d, dt, target or None)`` of a step frame for a robot of ``n`` joints
    (the library checks their values), or ProtocolError naming what is wrong (its ``id``
    in ``.ident`` once read)."""
    read = kernels.read_step(payload, VERSION, n)
    if read is not None:
        return read
    size = len(payload)
    if size < STEP_HEAD.size:
        raise ProtocolError("malformed", f"a step frame of {size} bytes: its header is 16")
    _, version, flags, joints, ident = STEP_HEAD.unpack_from(payload)
    want = STEP_HEAD.size + 8 * (n + 7 + 16 * (flags & TARGET))
    error = ProtocolError(*_step_fault(version, flags, joints, n, size, want))
    error.ident = ident
    raise error


def _step_fault(version: int, flags: int, joints: int, n: int, size: int, want: int):
    """The code and message of a step frame's header that :func:`parse_step` refused."""
    if version != VERSION:
        return "version", f"step frame of protocol version {version}; this server speaks {VERSION}"
    if flags & ~TARGET:
        return "bad_field", f"step frame flags {flags:#x}: only bit 0 (a target follows) is defined"
    if joints != n:
        return (
            "bad_field",
            f"field 'q': the frame gives n = {joints}; this robot has {n} joints",
        )
    target = " with a target" if flags else " without a target"
    return "bad_field", f"a step frame of n = {n}{target} is {want} bytes, got {size}"


def step_reply(ident: int, result: StepResult, row_ids: np.ndarray) -> bytes:
    """A step reply's bytes: ``result`` (its ``timings`` holding every one of ``TIMINGS``)
    and the ids of its ``duals``."""
    timings, names = result.timings, result.active_names
    if not len(result.active) == len(result.multipliers) == len(names):
        raise ValueError(  # the reply could not be read back: an internal error, said so
            f"a result of {len(result.active)} active rows, {len(result.multipliers)} "
            f"multipliers and {len(names)} names"
        )
    head = REPLY_HEAD.pack(
        STEP_REPLY[0],
        VERSION,
        CODES[result.status],
        len(result.qdot),
        ident,
        len(names),
        len(row_ids),
        len(result.task_duals),
        len(TIMINGS),
    )
    text = ("\0".join(names) + "\0").encode() if names else b""
    floats = (result.qdot, result.multipliers, result.duals, result.task_duals)
    tail = (float(result.task_residual), *[timings[name] for name in TIMINGS])
    return kernels.to_wire((head, *floats, *tail, result.active, row_ids, text))


def parse_step_reply(payload: bytes) -> tuple[int, tuple]:
    """``(id, fields)`` of a step reply: ``fields`` those of a
    :class:`~dampath.client.RemoteResult` in its order (``problem`` None); ProtocolError
    if it is not one."""
    read = kernels.read_reply(payload, VERSION, TIMINGS, STATUSES)
    if read is None:
        raise ProtocolError("malformed", f"not a step reply of protocol {VERSION}")
    return read


def pack(message: dict[str, Any]) -> bytes:
    """A message's bytes."""
    return msgpack.packb(message, use_bin_type=True)


def request(method: str, params: dict[str, Any], ident: int) -> bytes:
    """A request's bytes."""
    message = {"v": VERSION, "id": ident, "method": method, "params": params}
    return msgpack.packb(message, use_bin_type=True)


def reply(ident: object, result: dict[str, Any]) -> bytes:
    """A success reply's bytes."""
    return msgpack.packb(
        {"v": VERSION, "id": ident, "ok": True, "result": result}, use_bin_type=True
    )


def error(ident: object, code: str, message: str, kind: str = "ProtocolError") -> bytes:
    """An error reply's bytes: ``code`` (docs/service.md), the Python ``kind`` of the error
    and its one-line ``message``."""
    body = {"code": code, "type": kind, "message": message}
    return pack({"v": VERSION, "id": ident, "ok": False, "error": body})


def parse_request(payload: bytes) -> tuple[object, str, dict[str, Any]]:
    """``(id, method, params)`` of a request's bytes, or ProtocolError (its ``id`` kept in
    ``.ident`` when it could be read)."""
    if len(payload) > MAX_REQUEST:
        raise ProtocolError("too_large", f"request of {len(payload)} bytes; at most {MAX_REQUEST}")
    try:
        message = msgpack.unpackb(payload, raw=False, strict_map_key=True)
    except Exception:  # noqa: BLE001 -- any of msgpack's, as unpack words them
        message = unpack(payload)
    if type(message) is not dict:
        raise ProtocolError("malformed", f"a request is a map, got {type(message).__name__}")
    ident = message.get("id")
    try:
        version = message.get("v")
        if type(version) is not int or version != VERSION:  # not True, 2.0 or "2"
            raise ProtocolError(
                "version", f"protocol version {version!r}; this server speaks {VERSION} (an int)"
            )
        if not isinstance(ident, int) or isinstance(ident, bool) or not 0 <= ident < 1 << 64:
            raise ProtocolError(
                "bad_field", f"field 'id' must be an unsigned integer, got {ident!r}"
            )
        method, params = message.get("method"), message.get("params", {})
        if method not in METHODS:
            raise ProtocolError(
                "unknown_method", f"unknown method {method!r}; known: {', '.join(METHODS)}"
            )
        if method == "step":
            raise ProtocolError(
                "malformed", "a step is sent as a step frame, not a map (docs/service.md, step)"
            )
        if not isinstance(params, dict):
            raise ProtocolError(
                "bad_field", f"field 'params' must be a map, got {type(params).__name__}"
            )
    except ProtocolError as exc:
        exc.ident = ident if isinstance(ident, int) else None
        raise
    return ident, method, params


def unpack(payload: bytes) -> Any:
    """The message in ``payload``: exactly one msgpack object, or ProtocolError."""
    try:
        return msgpack.unpackb(payload, raw=False, strict_map_key=True, max_bin_len=MAX_REQUEST)
    except msgpack.ExtraData:
        raise ProtocolError("malformed", "the request is not one msgpack object") from None
    except (ValueError, msgpack.UnpackException, TypeError) as exc:
        kind = "truncated" if "incomplete" in str(exc).lower() else "not msgpack"
        raise ProtocolError("malformed", f"the request is {kind} ({exc})") from None


def check_address(address: object) -> str:
    """``address`` if it is ``ipc://PATH`` or ``tcp://HOST:PORT`` (port 1..65535), else
    ServiceError. Which hosts a server may bind is :func:`dampath.service.check_address`'s."""
    if not isinstance(address, str):
        raise ServiceError(
            f"address must be a string ipc://PATH or tcp://HOST:PORT, got {address!r}"
        )
    if address.startswith("ipc://") and len(address) > 6 and "\0" not in address:
        return address
    if not address.startswith("tcp://"):
        raise ServiceError(f"address {address!r} must be ipc://PATH or tcp://HOST:PORT")
    host, _, port = address[6:].rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ServiceError(
            f"address {address!r} needs a host and a port in 1..65535 (tcp://HOST:PORT)"
        )
    return address


#: What to do when the default address cannot be used.
OWN_ADDRESS = "or give the server and its clients an address of your own"


def default_address() -> str:
    """``ipc://DIR/dampath.ipc`` in a directory only this user can write
    (:func:`private_dir`): no other local user can bind the address first."""
    return f"ipc://{private_dir() / 'dampath.ipc'}"


def private_dir() -> Path:
    """The user's runtime directory ``$XDG_RUNTIME_DIR``, else ``dampath-UID`` in the
    temporary folder, made here (mode 0700) when missing. Either must be a directory (not
    a symlink) owned by this user with mode 0700, else ServiceError: another local user
    could otherwise put their own socket at the default address."""
    runtime = os.environ.get("XDG_RUNTIME_DIR")
    if runtime:
        return _checked(Path(runtime), "$XDG_RUNTIME_DIR")
    folder = Path(tempfile.gettempdir()) / f"dampath-{os.getuid()}"
    try:
        folder.mkdir(mode=0o700)
    except FileExistsError:
        pass  # checked below, as any existing one
    except OSError as exc:
        raise ServiceError(
            f"cannot make {folder} for the default address: {exc.strerror}"
        ) from None
    else:  # ours, just made: 0700 whatever the umask (opened without following a link)
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
        try:
            os.fchmod(fd, 0o700)
        finally:
            os.close(fd)
    return _checked(folder, "the default address's folder")


def _checked(folder: Path, what: str) -> Path:
    """``folder`` if it is a real directory of this user's with mode 0700, else ServiceError
    saying what is wrong and what to do."""
    try:
        info = os.lstat(folder)
    except OSError as exc:
        raise ServiceError(f"{what} {folder}: {exc.strerror}; {OWN_ADDRESS}") from None
    mode = stat.S_IMODE(info.st_mode)
    if stat.S_ISLNK(info.st_mode) or not stat.S_ISDIR(info.st_mode):
        fault = "is a symlink" if stat.S_ISLNK(info.st_mode) else "is not a directory"
    elif info.st_uid != os.getuid():
        fault = f"belongs to uid {info.st_uid}, not to this user (uid {os.getuid()})"
    elif mode != 0o700:
        fault = f"has mode {mode:04o}, not 0700 (chmod 700 it)"
    else:
        return folder
    raise ServiceError(
        f"{what} {folder} {fault}: another user could take the address there; {OWN_ADDRESS}"
    )
