"""Diagnostics: what the box says about itself."""

from __future__ import annotations

import time

from .. import modbus_map as mm
from ..errors import ExitCode
from ..transport.modbus import BoxError, ModbusBox, Snapshot

# A measurement takes well under a second on the box; allow for a slow
# camera and a busy loop before giving up.
TRIGGER_WAIT_S = 30.0


def status(box: ModbusBox) -> Snapshot:
    return box.read()


def trigger_and_wait(box: ModbusBox, timeout_s: float = TRIGGER_WAIT_S) -> Snapshot:
    """Command a measurement and wait until a new result (or a fault) is published."""
    before = box.read()
    box.write("command", mm.COMMANDS["trigger"])
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        time.sleep(0.1)
        s = box.read()
        if s.values["seq"] != before.values["seq"]:
            return s
        faults = [s.values[k] for k in s.values if k.startswith("count_")]
        if faults != [before.values[k] for k in before.values if k.startswith("count_")]:
            return s
    raise BoxError(f"the box did not finish a measurement within {timeout_s:.0f} s", exit_code=ExitCode.NO_ANSWER)
