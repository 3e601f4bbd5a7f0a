"""Modbus TCP access to a box, decoded with the generated register map.

Word order as the map declares: most significant word first; floats IEEE 754.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import logging

from pymodbus.client import ModbusTcpClient

from .. import modbus_map as mm
from ..errors import ExitCode, StereoweighError

# A box answers a request within milliseconds; a measurement in progress
# does not delay reads (they are served from the last result).
TIMEOUT_S = 2.0

# pymodbus logs its own connection errors; ours say it in one sentence.
logging.getLogger("pymodbus").setLevel(logging.CRITICAL)


class BoxError(StereoweighError):
    """A box could not be reached over Modbus or refused a request: the message says which, in one sentence."""

    default_exit = ExitCode.NO_ANSWER


@dataclass
class Snapshot:
    values: dict
    raw: list

    def status_names(self) -> list[str]:
        s = self.values["status"]
        return [n for n, b in mm.STATUS_BITS.items() if s & (1 << b)]


def decode(regs: list[int]) -> dict:
    out = {}
    for name, (addr, typ, words) in mm.INPUT.items():
        w = regs[addr: addr + words]
        if typ == "u16":
            out[name] = w[0]
        elif typ == "u32":
            out[name] = w[0] << 16 | w[1]
        elif typ == "u64":
            out[name] = w[0] << 48 | w[1] << 32 | w[2] << 16 | w[3]
        elif typ == "f32":
            out[name] = struct.unpack(">f", struct.pack(">HH", *w))[0]
        elif typ == "string":
            out[name] = bytes(b for x in w for b in (x >> 8, x & 255)).rstrip(b"\0").decode("ascii", "replace")
    return out


class ModbusBox:
    def __init__(self, host: str, port: int = 1502, unit: int = 1):
        self.host, self.port, self.unit = host, port, unit
        self.client = ModbusTcpClient(host, port=port, timeout=TIMEOUT_S)

    def __enter__(self):
        if not self.client.connect():
            raise BoxError(f"no Modbus server answers at {self.host}:{self.port} (is the box on, the port right, "
                           "the cable in?)", exit_code=ExitCode.NO_ANSWER)
        return self

    def __exit__(self, *exc):
        self.client.close()

    def read(self) -> Snapshot:
        r = self.client.read_input_registers(0, count=mm.INPUT_REGISTERS, slave=self.unit)
        if r.isError():
            raise BoxError(f"the box refused to read its registers: {r}", exit_code=ExitCode.REFUSED)
        vals = decode(r.registers)
        if abs(vals["test_float"] - mm.TEST_FLOAT) > 1e-3:
            raise BoxError(f"this is not a stereoweigh register map (test float reads {vals['test_float']})", exit_code=ExitCode.WRONG_DEVICE)
        return Snapshot(vals, list(r.registers))

    def write(self, name: str, value: int) -> None:
        addr = mm.HOLDING[name][0]
        r = self.client.write_register(addr, value, slave=self.unit)
        if r.isError():
            raise BoxError(f"the box refused {name} = {value}: {r}", exit_code=ExitCode.REFUSED)
