"""One error type and one exit-code table for the host tools."""

import pathlib

from click.testing import CliRunner

from stereoweigh import errors
from stereoweigh.calib.boards import BoardError
from stereoweigh.calib.stereo import CalibrationError
from stereoweigh.cli import main
from stereoweigh.params.container import SetError
from stereoweigh.transport.modbus import BoxError
from stereoweigh.transport.service import ServiceError

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_docs_table_is_the_enum():
    doc = (ROOT / "docs" / "host-tools.md").read_text()
    assert errors.markdown_table() in doc, "docs/host-tools.md, Exit codes: paste stereoweigh.errors.markdown_table()"
    assert set(errors.MEANINGS) == set(errors.ExitCode)


def test_every_kind_of_failure_is_a_stereoweigh_error_with_a_documented_code():
    for kind in (ServiceError, BoxError, SetError, CalibrationError, BoardError):
        e = kind("x")
        assert isinstance(e, errors.StereoweighError) and e.exit_code in errors.MEANINGS, kind
    assert ServiceError("x", errors.ExitCode.PORT, code=11).code == 11  # the protocol's code beside the exit code


def test_a_failure_is_one_line_and_its_exit_code(tmp_path):
    r = CliRunner().invoke(main, ["calibrate", str(tmp_path), "--board", "hexagons:3", "--out", str(tmp_path / "c.yml")])
    assert r.exit_code == errors.ExitCode.USAGE and "Traceback" not in r.output
    assert r.output.strip().startswith("stereoweigh: ") and len(r.output.strip().splitlines()) == 1, r.output
    r = CliRunner().invoke(main, ["params", "show", str(tmp_path / "missing.swp")])
    assert r.exit_code == errors.ExitCode.DAMAGED and r.output.startswith("stereoweigh: "), r.output
