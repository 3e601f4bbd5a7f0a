"""Frames and messages of the service protocol (docs/protocol.md), from its
one declaration (protocol_decl.py, generated from protocol.json).

Pure functions: the client, the tests and the fuzz corpus use the same code.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field

from ..protocol_decl import DECLARATION

PROTOCOL_VERSION = DECLARATION["protocol_version"]
MAX_PAYLOAD = DECLARATION["max_payload"]
MESSAGES = {m["name"]: m for m in DECLARATION["messages"]}
BY_TYPE = {m["type"]: m for m in DECLARATION["messages"]}
ERRORS = {e["code"]: e for e in DECLARATION["errors"]}
ERROR_CODES = {e["name"]: e["code"] for e in DECLARATION["errors"]}
F_RESPONSE, F_ERROR, F_UNSOLICITED = 1, 2, 4
INTS = {"u8": "<B", "u16": "<H", "u32": "<I", "u64": "<Q", "f64": "<d"}


class CodecError(ValueError):
    pass


def cobs_encode(data: bytes) -> bytes:
    out = bytearray([0])
    code_at, code = 0, 1
    for b in data:
        if b:
            out.append(b)
            code += 1
        if not b or code == 0xFF:
            out[code_at] = code
            code_at = len(out)
            out.append(0)
            code = 1
    out[code_at] = code
    return bytes(out)


def cobs_decode(data: bytes) -> bytes:
    out, i = bytearray(), 0
    while i < len(data):
        code = data[i]
        if code == 0 or i + code > len(data) or 0 in data[i + 1:i + code]:
            raise CodecError("invalid COBS encoding")
        out += data[i + 1:i + code]
        i += code
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


@dataclass
class Frame:
    type: int
    flags: int = 0
    request_id: int = 0
    payload: bytes = b""
    version: int = PROTOCOL_VERSION


def encode_frame(f: Frame) -> bytes:
    raw = struct.pack("<BBBBH", f.version, f.type, f.flags, 0, f.request_id) + f.payload
    raw += struct.pack("<I", zlib.crc32(raw))
    return cobs_encode(raw) + b"\0"


def decode_frame(enc: bytes) -> Frame:
    raw = cobs_decode(enc)
    if len(raw) < 10:
        raise CodecError("frame too short")
    if struct.unpack("<I", raw[-4:])[0] != zlib.crc32(raw[:-4]):
        raise CodecError("CRC mismatch")
    v, t, fl, _, rid = struct.unpack_from("<BBBBH", raw)
    return Frame(t, fl, rid, raw[6:-4], v)


@dataclass
class FrameReader:
    """Splits a byte stream at 0x00; damaged pieces are counted and skipped."""

    max_frame: int = 2 * MAX_PAYLOAD + 64
    buf: bytearray = field(default_factory=bytearray)
    dropped: int = 0

    def feed(self, data: bytes) -> list[Frame]:
        out = []
        for b in data:
            if b:
                self.buf.append(b)
                continue
            if self.buf:
                try:
                    if len(self.buf) > self.max_frame:
                        raise CodecError("frame too long")
                    out.append(decode_frame(bytes(self.buf)))
                except CodecError:
                    self.dropped += 1
            self.buf.clear()
        return out


def encode_fields(spec: list[dict], values: dict) -> bytes:
    out = bytearray()
    for f in spec:
        if f["name"] not in values:
            raise CodecError(f"field {f['name']!r} missing")
        v, t = values[f["name"]], f["t"]
        if t in INTS:
            try:
                out += struct.pack(INTS[t], v)
            except struct.error as e:
                raise CodecError(f"field {f['name']!r}: {e}") from None
        else:
            b = v.encode() if isinstance(v, str) else bytes(v)
            if t == "hash":
                if len(b) != 32:
                    raise CodecError(f"field {f['name']!r} must be 32 bytes")
            else:
                if len(b) > 0xFFFF:
                    raise CodecError(f"field {f['name']!r} longer than 65535 bytes")
                out += struct.pack("<H", len(b))
            out += b
    return bytes(out)


def decode_fields(spec: list[dict], payload: bytes) -> dict:
    out, at = {}, 0
    for f in spec:
        t = f["t"]
        if t in INTS:
            n = struct.calcsize(INTS[t])
            if len(payload) - at < n:
                raise CodecError(f"payload ends inside field {f['name']!r}")
            out[f["name"]] = struct.unpack_from(INTS[t], payload, at)[0]
            at += n
            continue
        n = 32
        if t != "hash":
            if len(payload) - at < 2:
                raise CodecError(f"payload ends inside field {f['name']!r}")
            n = struct.unpack_from("<H", payload, at)[0]
            at += 2
        if len(payload) - at < n:
            raise CodecError(f"payload ends inside field {f['name']!r}")
        b = payload[at:at + n]
        at += n
        out[f["name"]] = b.decode("utf-8", "replace") if t == "str" else b
    if at != len(payload):
        raise CodecError(f"{len(payload) - at} bytes after the last field")
    return out


def request(name: str, request_id: int, **values) -> Frame:
    m = MESSAGES[name]
    return Frame(m["type"], 0, request_id, encode_fields(m["request"], values))


def response(name: str, request_id: int, **values) -> Frame:
    m = MESSAGES[name]
    return Frame(m["type"], F_RESPONSE, request_id, encode_fields(m["response"], values))
