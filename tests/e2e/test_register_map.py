"""The register map has one source; what is generated from it is current."""

import subprocess
import sys

from conftest import ROOT


def regenerate(kind, tmp_path):
    out = tmp_path / f"out.{kind}"
    subprocess.run([sys.executable, str(ROOT / "tools" / "gen" / "modbus_map.py"), kind, str(out)], check=True)
    return out.read_text()


def test_python_constants_are_generated_from_the_map(tmp_path):
    committed = (ROOT / "host" / "src" / "stereoweigh" / "modbus_map.py").read_text()
    assert committed == regenerate("python", tmp_path), "run tools/gen/modbus_map.py python host/src/stereoweigh/modbus_map.py"


def test_docs_are_generated_from_the_map(tmp_path):
    committed = (ROOT / "docs" / "modbus.md").read_text()
    assert committed == regenerate("docs", tmp_path), "run tools/gen/modbus_map.py docs docs/modbus.md"


def test_the_firmware_table_is_generated_from_the_map(tmp_path, build_dir):
    built = (build_dir / "generated" / "modbus_map.hpp").read_text()
    assert built == regenerate("cpp", tmp_path)
