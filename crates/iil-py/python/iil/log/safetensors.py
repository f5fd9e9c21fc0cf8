"""safetensors files read with numpy alone: an 8-byte little-endian header length, a JSON
header (per tensor its `dtype`, `shape` and `data_offsets` into the byte buffer after the
header, plus an optional `__metadata__` map of strings), then the tensors' bytes.

iil's agent checkpoints (`iil-core`'s `checkpoint.rs`) store each network and optimiser as a
safetensors blob inside the outer file, as a U8 tensor; `flatten` expands those.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

#: numpy dtypes of the safetensors dtypes (little-endian); BF16 is widened to float32.
DTYPES: dict[str, str] = {
    "F64": "<f8",
    "F32": "<f4",
    "F16": "<f2",
    "I64": "<i8",
    "I32": "<i4",
    "I16": "<i2",
    "I8": "i1",
    "U64": "<u8",
    "U32": "<u4",
    "U16": "<u2",
    "U8": "u1",
    "BOOL": "?",
}

#: A header longer than this is not a safetensors header (the format's own limit is 100 MB).
MAX_HEADER = 100_000_000


class SafeTensorsError(ValueError):
    """Bytes that are not a valid safetensors file; the message says what is wrong."""


@dataclass(frozen=True)
class SafeTensors:
    """One safetensors file: its tensors by name and its `__metadata__`."""

    tensors: dict[str, npt.NDArray[np.generic]]
    metadata: dict[str, str]


def parse(data: bytes) -> SafeTensors:
    """The tensors of the safetensors file `data` (arrays are copies, native byte order)."""
    if len(data) < 8:
        raise SafeTensorsError(f"{len(data)} bytes: shorter than the 8-byte header length")
    (n,) = struct.unpack("<Q", data[:8])
    if n > MAX_HEADER or 8 + n > len(data):
        raise SafeTensorsError(f"header length {n} does not fit a file of {len(data)} bytes")
    try:
        header = json.loads(data[8 : 8 + n])
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SafeTensorsError(f"the header is not JSON: {e}") from e
    if not isinstance(header, dict):
        raise SafeTensorsError(f"the header is a JSON {type(header).__name__}, not an object")
    metadata = header.pop("__metadata__", None) or {}
    buffer = memoryview(data)[8 + n :]
    tensors = {name: _tensor(name, entry, buffer) for name, entry in header.items()}
    return SafeTensors(tensors, {str(k): str(v) for k, v in metadata.items()})


def flatten(file: SafeTensors, prefix: str = "") -> dict[str, npt.NDArray[np.generic]]:
    """Every tensor of `file`, a nested safetensors blob (a U8 tensor that parses as one)
    replaced by its tensors, named `<blob>.<tensor>`."""
    out: dict[str, npt.NDArray[np.generic]] = {}
    for name, array in file.tensors.items():
        inner = _nested(array)
        if inner is None:
            out[prefix + name] = array
        else:
            out.update(flatten(inner, f"{prefix}{name}."))
    return out


def _nested(array: npt.NDArray[np.generic]) -> SafeTensors | None:
    if array.dtype != np.uint8 or array.ndim != 1:
        return None
    try:
        return parse(array.tobytes())
    except SafeTensorsError:
        return None


def _tensor(name: str, entry: object, buffer: memoryview) -> npt.NDArray[np.generic]:
    if not isinstance(entry, dict):
        raise SafeTensorsError(f"tensor {name!r}: entry {entry!r} is not an object")
    dtype, shape, offsets = entry.get("dtype"), entry.get("shape"), entry.get("data_offsets")
    if not (isinstance(shape, list) and all(isinstance(d, int) and d >= 0 for d in shape)):
        raise SafeTensorsError(f"tensor {name!r}: bad shape {shape!r}")
    if not (isinstance(offsets, list) and len(offsets) == 2
            and all(isinstance(o, int) for o in offsets)):
        raise SafeTensorsError(f"tensor {name!r}: bad data_offsets {offsets!r}")
    begin, end = offsets
    if not 0 <= begin <= end <= len(buffer):
        raise SafeTensorsError(
            f"tensor {name!r}: data_offsets {offsets} outside the {len(buffer)}-byte buffer"
        )
    raw = buffer[begin:end]
    count = int(np.prod(shape, dtype=np.int64))
    if dtype == "BF16":
        if len(raw) != 2 * count:
            raise SafeTensorsError(f"tensor {name!r}: {len(raw)} bytes for {count} BF16 values")
        bits = np.frombuffer(raw, dtype="<u2").astype(np.uint32) << 16
        return bits.view(np.float32).reshape(shape)
    if dtype not in DTYPES:
        raise SafeTensorsError(f"tensor {name!r}: unknown dtype {dtype!r}")
    np_dtype = np.dtype(DTYPES[dtype])
    if len(raw) != np_dtype.itemsize * count:
        raise SafeTensorsError(
            f"tensor {name!r}: {len(raw)} bytes for shape {shape} of {dtype}"
        )
    array = np.frombuffer(raw, dtype=np_dtype).reshape(shape)
    return array.astype(np_dtype.newbyteorder("="), copy=True)
