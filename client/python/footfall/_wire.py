"""Protobuf wire encoding of large numeric arrays, straight from numpy.

The packed form of a frame, meshes and ray batches are long packed repeated fields; filling them
through the protobuf Python API costs a Python call per element. These helpers write the same
bytes (https://protobuf.dev/programming-guides/encoding/) with a few numpy operations, to be
merged into a message with ``MergeFromString``; the parser on the other side cannot tell the
difference. All little-endian, as the wire format is.
"""

from __future__ import annotations

import numpy as np

_WIRE_LEN = 2


def varints(values: np.ndarray) -> bytes:
    """Base-128 varints of non-negative integers (uint32 / uint64 values), concatenated."""
    v = np.ascontiguousarray(values, dtype=np.uint64).ravel()
    if v.size == 0:
        return b""
    lengths = np.ones(v.size, dtype=np.int64)
    for k in range(1, 10):
        lengths += v >= np.uint64(1) << np.uint64(7 * k)
    starts = np.cumsum(lengths) - lengths
    out = np.zeros(int(lengths.sum()), dtype=np.uint8)
    for k in range(int(lengths.max())):
        present = lengths > k
        byte = (v[present] >> np.uint64(7 * k)) & np.uint64(0x7F)
        more = (lengths[present] > k + 1).astype(np.uint64) << np.uint64(7)
        out[starts[present] + k] = (byte | more).astype(np.uint8)
    return out.tobytes()


def _varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def length_delimited(field: int, payload: bytes) -> bytes:
    """One length-delimited field (a packed array, a string or a sub-message)."""
    return _varint((field << 3) | _WIRE_LEN) + _varint(len(payload)) + payload


def packed_floats(field: int, values: np.ndarray) -> bytes:
    """A packed `repeated float` field; empty arrays are omitted, as protobuf does."""
    data = np.ascontiguousarray(values, dtype="<f4").tobytes()
    return length_delimited(field, data) if data else b""


def packed_varints(field: int, values: np.ndarray) -> bytes:
    """A packed `repeated uint32` / `repeated uint64` field."""
    data = varints(values)
    return length_delimited(field, data) if data else b""


def read_varint(data: bytes, at: int) -> tuple[int, int]:
    result = 0
    shift = 0
    while True:
        byte = data[at]
        at += 1
        result |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return result, at
        shift += 7


def length_delimited_fields(data: bytes) -> dict[int, bytes]:
    """The length-delimited fields of a serialized message, by field number (repeated
    occurrences concatenated, which is how packed arrays split over several records merge).
    Fields of other wire types are skipped."""
    fields: dict[int, list[bytes]] = {}
    at = 0
    view = memoryview(data)
    while at < len(data):
        key, at = read_varint(data, at)
        wire = key & 7
        if wire == 0:
            _, at = read_varint(data, at)
        elif wire == 1:
            at += 8
        elif wire == 5:
            at += 4
        elif wire == _WIRE_LEN:
            size, at = read_varint(data, at)
            fields.setdefault(key >> 3, []).append(bytes(view[at : at + size]))
            at += size
        else:
            raise ValueError(f"unsupported wire type {wire}")
    return {k: b"".join(v) for k, v in fields.items()}


def floats(fields: dict[int, bytes], field: int) -> np.ndarray:
    """A packed float field from length_delimited_fields as a float32 array (a copy)."""
    return np.frombuffer(fields.get(field, b""), dtype="<f4").astype(np.float32)
