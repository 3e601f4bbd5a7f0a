"""The parameter-set container, byte for byte as the firmware reads it
(firmware/service/include/sw/service/container.hpp)::

    0  magic "SWPS" | 4 container version u16 | 6 schema version u16 | 8 payload length u32
    12 SHA-256 over the id field and the payload | 44 id, 48 bytes ASCII NUL padded | 92 payload
"""

from __future__ import annotations

import hashlib
import struct
from dataclasses import dataclass

from ..errors import ExitCode, StereoweighError

HEADER = 92
ID_BYTES = 48
CONTAINER_VERSION = 1


class SetError(StereoweighError):
    """A parameter set that cannot be used; the message says why in one sentence."""

    default_exit = ExitCode.DAMAGED


@dataclass
class Container:
    id: str
    schema_version: int
    payload: bytes
    sha256: bytes


def _id_field(set_id: str) -> bytes:
    raw = set_id.encode("ascii", "strict")
    if not 1 <= len(raw) <= ID_BYTES or any(c < 0x21 or c > 0x7E for c in raw):
        raise SetError(f"id {set_id!r}: 1..{ID_BYTES} printable ASCII characters without spaces")
    return raw.ljust(ID_BYTES, b"\0")


def encode(set_id: str, schema_version: int, payload: bytes) -> bytes:
    idf = _id_field(set_id)
    digest = hashlib.sha256(idf + payload).digest()
    return b"SWPS" + struct.pack("<HHI", CONTAINER_VERSION, schema_version, len(payload)) + digest + idf + payload


def decode(b: bytes) -> Container:
    if len(b) < HEADER:
        raise SetError(f"truncated: {len(b)} bytes, the header alone has {HEADER}")
    if b[:4] != b"SWPS":
        raise SetError("not a parameter set (magic is not SWPS)")
    cver, sver, n = struct.unpack_from("<HHI", b, 4)
    if cver != CONTAINER_VERSION:
        raise SetError(f"container version {cver} unknown to this tool")
    if len(b) != HEADER + n:
        raise SetError(f"length: header says {n} payload bytes, file has {len(b) - HEADER} (truncated or padded)")
    digest, idf, payload = b[12:44], b[44:92], b[92:]
    if hashlib.sha256(idf + payload).digest() != digest:
        raise SetError("SHA-256 mismatch (damaged)")
    set_id = idf.split(b"\0", 1)[0].decode("ascii", "replace")
    if not set_id:
        raise SetError("empty id")
    return Container(set_id, sver, payload, digest)


def file_sha256(b: bytes) -> bytes:
    """The hash an upload is keyed by: of the whole file."""
    return hashlib.sha256(b).digest()
