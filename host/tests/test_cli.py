"""The host CLI is installed as a console script and answers --version."""

import shutil
import subprocess
import sys

import stereoweigh


def test_console_script_reports_package_version():
    exe = shutil.which("stereoweigh") or str((__import__("pathlib").Path(sys.executable).parent / "stereoweigh"))
    out = subprocess.run([exe, "--version"], check=True, capture_output=True, text=True).stdout
    assert out.strip() == f"stereoweigh, version {stereoweigh.__version__}"
