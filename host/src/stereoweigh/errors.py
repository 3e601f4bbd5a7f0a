"""The host tools' one error type and their exit codes.

Every failure the tools foresee is a StereoweighError (or one of its kinds,
raised by the module that knows the cause) carrying its ExitCode; the CLI
prints the message in one line and exits with the code. docs/host-tools.md,
"Exit codes", is this table (tests/e2e/test_host_tools.py checks it).
"""

from __future__ import annotations

import enum


class ExitCode(enum.IntEnum):
    DONE = 0
    NOT_MET = 1
    USAGE = 2
    NO_ANSWER = 3
    PORT = 4
    REFUSED = 5
    DAMAGED = 6
    NEWER_SCHEMA = 7
    CALIBRATION = 8
    WRONG_DEVICE = 9


MEANINGS = {
    ExitCode.DONE: "done",
    ExitCode.NOT_MET: "`check` beyond tolerance, `selftest` failed, `params diff` found differences",
    ExitCode.USAGE: "usage: a bad option or spec",
    ExitCode.NO_ANSWER: "no answer from the box (power, port, data cable), or no new measurement in time",
    ExitCode.PORT: "the port cannot be opened or fails (cable, driver): the message names the device",
    ExitCode.REFUSED: "the box refused (sealed, wrong key, busy, out of range; its reason is printed)",
    ExitCode.DAMAGED: "a parameter set or a picture is damaged, an event log's chain is broken",
    ExitCode.NEWER_SCHEMA: "a parameter set of a newer schema than these tools",
    ExitCode.CALIBRATION: "calibration impossible (too few usable views; each rejection's reason is printed)",
    ExitCode.WRONG_DEVICE: "a wrong device on the port: something answers, but not in the service protocol "
                           "(or at another baud rate), or not with the stereoweigh register map",
}


def markdown_table() -> str:
    """The exit codes as the table of docs/host-tools.md."""
    rows = [f"| {int(c)} | {MEANINGS[c]} |" for c in ExitCode]
    return "\n".join(["| code | meaning |", "| --- | --- |", *rows]) + "\n"


class StereoweighError(Exception):
    """A failure the tools foresee: the message says it in one sentence, exit_code what the CLI exits with."""

    default_exit = ExitCode.DAMAGED

    def __init__(self, message: str, exit_code: ExitCode | None = None):
        super().__init__(message)
        self.exit_code = ExitCode(exit_code if exit_code is not None else self.default_exit)
