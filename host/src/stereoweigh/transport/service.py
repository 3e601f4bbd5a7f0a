"""The service-port client: one request at a time, each answered or retried.

Framing and messages are in frames.py; this module owns the serial port,
request ids, timeouts and retries (docs/protocol.md, "Timeouts and retries").
"""

from __future__ import annotations

import time

import serial

from ..errors import ExitCode, StereoweighError
from ..protocol_decl import DECLARATION
from . import frames as fr

TIMEOUT_S = DECLARATION["timing"]["timeout_ms"] / 1000
RETRIES = DECLARATION["timing"]["retries"]


def image_kinds(of: str) -> dict[str, int]:
    """The pictures of a measurement or of a capture, by name (docs/protocol.md, "Image kinds")."""
    return {k["name"]: k["kind"] for k in DECLARATION["image_kinds"] if k["of"] == of}


class ServiceError(StereoweighError):
    """The box or the link failed; `code` is the protocol's error code, 0 for a link failure."""

    default_exit = ExitCode.NO_ANSWER

    def __init__(self, message: str, exit_code: ExitCode | None = None, code: int = 0):
        super().__init__(message, exit_code)
        self.code = code


class ServiceClient:
    def __init__(self, port: str, baud: int = 115200, timeout_s: float = TIMEOUT_S, retries: int = RETRIES):
        try:
            self.ser = serial.Serial(port, baud, timeout=0.02)
        except (serial.SerialException, OSError) as e:
            raise ServiceError(f"cannot open {port}: {e}. Is the USB-serial cable plugged in and its driver "
                               f"loaded (ls /dev/ttyUSB* /dev/ttyACM*)?", exit_code=ExitCode.PORT) from None
        self.port, self.timeout_s, self.retries = port, timeout_s, retries
        self.reader = fr.FrameReader()
        self.next_id = int(time.time() * 1000) & 0xFFFF
        self.retried = 0
        self.unsolicited: list[fr.Frame] = []

    def close(self) -> None:
        self.ser.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def call(self, name: str, timeout_s: float | None = None, retries: int | None = None, **values) -> dict:
        m = fr.MESSAGES[name]
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        retries = self.retries if retries is None else retries
        self.next_id = (self.next_id + 1) & 0xFFFF or 1
        rid = self.next_id
        wire = fr.encode_frame(fr.Frame(m["type"], 0, rid, fr.encode_fields(m["request"], values)))
        heard, frames_seen = 0, 0
        for attempt in range(retries + 1):
            if attempt:
                self.retried += 1
            try:
                self.ser.write(wire)
                self.ser.flush()
            except (serial.SerialException, OSError) as e:
                raise ServiceError(f"writing to {self.port} failed: {e}. Check the cable and its driver.",
                                   exit_code=ExitCode.PORT) from None
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                try:
                    data = self.ser.read(4096)
                except (serial.SerialException, OSError) as e:
                    raise ServiceError(f"reading from {self.port} failed: {e}. Check the cable and its driver.",
                                       exit_code=ExitCode.PORT) from None
                heard += len(data)
                for f in self.reader.feed(data):
                    frames_seen += 1
                    if f.flags & fr.F_UNSOLICITED:
                        self.unsolicited.append(f)
                        continue
                    if f.request_id != rid or not f.flags & fr.F_RESPONSE:
                        continue  # a late answer to an earlier attempt
                    if f.flags & fr.F_ERROR:
                        e = fr.decode_fields(fr.MESSAGES["error"]["response"], f.payload)
                        name_ = fr.ERRORS.get(e["code"], {}).get("name", str(e["code"]))
                        raise ServiceError(f"the box refused {name}: {e['message']} ({name_})", exit_code=ExitCode.REFUSED,
                                           code=e["code"])
                    if f.type != m["type"]:
                        continue
                    try:
                        return fr.decode_fields(m["response"], f.payload)
                    except fr.CodecError:
                        continue  # damaged beyond the CRC's reach: ask again
        if heard and not frames_seen:
            raise ServiceError(f"something answers on {self.port} ({heard} bytes) but not in the stereoweigh "
                               "service protocol: is this the box's service port (not its Modbus RTU port or "
                               "another device), and the baud rate right?", exit_code=ExitCode.WRONG_DEVICE)
        raise ServiceError(f"no answer from the box on {self.port} to {name} after {retries + 1} tries "
                           f"({timeout_s:.2f} s each): is it powered, is this its service port, is the "
                           f"cable a data cable?", exit_code=ExitCode.NO_ANSWER)
