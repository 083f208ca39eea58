"""The service's wire format on its own: arrays as the little-endian bytes of their
elements, a bad array named by its field (the step frames: tests/test_kernels.py, and
tests/test_service.py with a server)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("msgpack", reason="the service extra (dampath[service]) is not installed")

from dampath import protocol as wire  # noqa: E402


def test_arrays_are_the_little_endian_bytes_of_their_elements():
    """The bytes numpy gives for ``<f8`` / ``<i8`` in C order, whatever the array's own
    layout or byte order; read back as the field's dtype and shape."""
    values = np.arange(16.0).reshape(4, 4) / 3
    for given in (values, np.asfortranarray(values), values.astype(">f8"), values[:, :].T.T):
        assert wire.array(given) == values.astype("<f8").tobytes()
    assert np.array_equal(wire.from_array("target", wire.array(values), (4, 4)), values)
    ids = wire.array(np.array([3, 17], dtype=np.int32))
    assert ids == np.array([3, 17], "<i8").tobytes()
    assert wire.from_array("ids", ids, (-1,), "i8").tolist() == [3, 17]
    view = wire.from_array("q", wire.array(np.ones(2)), (2,), copy=False)
    assert not view.flags.writeable and np.array_equal(view, np.ones(2))


@pytest.mark.parametrize(
    ("value", "shape", "message"),
    [
        ([1.0, 2.0], (2,), "must be bin"),
        ({"dtype": "<f8", "shape": [2], "data": b"\0" * 16}, (2,), "must be bin"),
        (b"\0" * 24, (2,), r"must be 16 bytes \(an array \(2\) f8\), got 24"),
        (b"\0" * 15, (2,), "must be 16 bytes"),
        (b"\0" * 8, (4, 4), r"must be 128 bytes \(an array \(4, 4\) f8\)"),
        (b"\0" * 12, (-1,), "a multiple of 8 bytes"),
        (b"\0" * (wire.LARGEST + 8), (-1,), "at most 4096 elements"),
    ],
)
def test_a_bad_array_names_its_field(value, shape, message):
    with pytest.raises(wire.ProtocolError, match=message) as caught:
        wire.from_array("q", value, shape)
    assert caught.value.code == "bad_field" and "'q'" in str(caught.value)
