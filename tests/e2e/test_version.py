"""stereoweighd --version names the commit it was built from and its SIMD path."""

import re
import subprocess

from conftest import ROOT


def test_version_names_the_checked_out_commit(daemon):
    out = subprocess.run([str(daemon), "--version"], check=True, capture_output=True, text=True).stdout
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short=12", "HEAD"],
                          capture_output=True, text=True)
    fields = dict(line.split(": ", 1) for line in out.splitlines()[1:])
    if head.returncode == 0:
        assert fields["git"].removesuffix("-dirty") == head.stdout.strip()
    assert fields["build"] == "Release"
    assert fields["simd"] in fields["simd-runnable"].split()


def test_firmware_and_host_package_carry_one_version(daemon):
    import stereoweigh

    cmake = (ROOT / "CMakeLists.txt").read_text()
    declared = re.search(r"project\(stereoweigh VERSION ([0-9.]+)", cmake).group(1)
    out = subprocess.run([str(daemon), "--version"], check=True, capture_output=True, text=True).stdout
    assert out.splitlines()[0] == f"stereoweighd {declared}"
    assert stereoweigh.__version__ == declared
