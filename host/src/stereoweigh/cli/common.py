"""What the command groups share: the port options, the clients, failing."""

from __future__ import annotations

import click

from ..errors import ExitCode, StereoweighError

SERVICE_BAUD = 115200  # the service port's rate (docs/protocol.md), unless --baud says otherwise

port_option = click.option("--port", required=True, metavar="DEV", help="service port (e.g. /dev/ttyUSB0)")
baud_option = click.option("--baud", type=int, default=SERVICE_BAUD, show_default=True, help="service port baud rate")


def fail(message, code: ExitCode = ExitCode.USAGE):
    """End the command: the message in one line, the exit code."""
    raise StereoweighError(str(message), code)


def client(port: str, baud: int):
    from ..transport.service import ServiceClient

    return ServiceClient(port, baud)


def modbus_box(modbus: str):
    """HOST[:PORT] of a box's Modbus TCP server (port 1502 by default)."""
    from ..transport.modbus import ModbusBox

    host, _, port = modbus.partition(":")
    return ModbusBox(host, int(port or 1502))  # the daemon's default modbus.port (docs/run_config.md)
