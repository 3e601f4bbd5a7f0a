"""The .deb for each architecture holds what docs say, and the hardware
files generated from hw/pins.json are current and compile. The box's arm64
package is made in the Debian 13 root by tools/test's box suite (which also
installs and checks it: tools/box-install-check); here it is read."""

import json
import re
import subprocess
import sys

import pytest

from conftest import ROOT

EXPECTED = ["./usr/bin/stereoweighd", "./usr/lib/systemd/system/stereoweighd.service",
            "./etc/stereoweigh/stereoweighd.conf", "./usr/lib/udev/rules.d/60-stereoweigh.rules",
            "./usr/share/doc/stereoweigh/modbus.md", "./usr/share/doc/stereoweigh/hardware.md",
            "./usr/share/stereoweigh/stereoweigh-overlay.dts", "./usr/lib/modprobe.d/stereoweigh-imx296.conf",
            "./usr/lib/sysusers.d/stereoweigh.conf", "./usr/share/stereoweigh/libcamera-pisp.yaml",
            "./usr/share/stereoweigh/libcamera-vc4.yaml"]
ELF_MACHINE = {"amd64": 62, "arm64": 183}  # e_machine: EM_X86_64, EM_AARCH64


@pytest.mark.parametrize("preset,arch", [("host", "amd64"), ("box", "arm64")])
def test_deb_contents(preset, arch, tmp_path):
    build = ROOT / "build" / preset
    if not (build / "CMakeCache.txt").exists():
        pytest.fail(f"build/{preset} is not configured (run tools/test)")
    if preset == "host":  # the box's is made in its own root, by tools/test
        subprocess.run(["cmake", "--build", str(build), "--target", "package"], check=True, capture_output=True)
    deb = build / f"stereoweigh_0.1.0_{arch}.deb"
    listing = subprocess.run(["dpkg-deb", "-c", str(deb)], check=True, capture_output=True, text=True).stdout
    files = {line.split()[-1] for line in listing.splitlines()}
    for f in EXPECTED:
        assert f in files, f
    fields = subprocess.run(["dpkg-deb", "-f", str(deb), "Architecture", "Depends"], check=True, capture_output=True,
                            text=True).stdout
    assert f"Architecture: {arch}" in fields and "libmodbus5" in fields
    subprocess.run(["dpkg-deb", "-x", str(deb), str(tmp_path)], check=True)
    elf = (tmp_path / "usr" / "bin" / "stereoweighd").read_bytes()[:20]
    assert elf[:4] == b"\x7fELF" and int.from_bytes(elf[18:20], "little") == ELF_MACHINE[arch]
    unit = (tmp_path / "usr" / "lib" / "systemd" / "system" / "stereoweighd.service").read_text()
    assert "Type=notify" in unit and "WatchdogSec=" in unit
    assert "AmbientCapabilities=CAP_NET_BIND_SERVICE" in unit and "After=network.target time-sync.target" in unit
    env = dict(line.removeprefix("Environment=").split("=", 1) for line in unit.splitlines()
               if line.startswith("Environment="))
    rpi = tmp_path / env["LIBCAMERA_RPI_CONFIG_FILE"].lstrip("/")
    assert rpi.exists()  # shipped where the unit points
    schema = json.loads((ROOT / "firmware" / "service" / "declarations" / "param_schema.json").read_text())
    longest_ms = 1000 * next(p["max"] for p in schema["fields"] if p["key"] == "schedule.period_s")
    for name in ("libcamera-pisp.yaml", "libcamera-vc4.yaml"):
        text = (tmp_path / "usr" / "share" / "stereoweigh" / name).read_text()
        timeout = int(re.search(r'"camera_timeout_value_ms":\s*(\d+)', text).group(1))
        assert timeout > longest_ms, name  # no timeout between two triggered frames
    sysusers = (tmp_path / "usr" / "lib" / "sysusers.d" / "stereoweigh.conf").read_text()
    assert "u stereoweigh" in sysusers and "m stereoweigh gpio" in sysusers
    modprobe = (tmp_path / "usr" / "lib" / "modprobe.d" / "stereoweigh-imx296.conf").read_text()
    assert "options imx296 trigger_mode=1" in modprobe.splitlines()
    conf = json.loads((tmp_path / "etc" / "stereoweigh" / "stereoweighd.conf").read_text())
    assert conf["lines"] == subprocess.run([sys.executable, str(ROOT / "tools" / "gen" / "hw_pins.py"), "spec"],
                                           capture_output=True, text=True, check=True).stdout.strip()


def test_default_config_is_generated_from_the_pin_map(tmp_path):
    out = tmp_path / "c.conf"
    subprocess.run([sys.executable, str(ROOT / "tools" / "gen" / "hw_pins.py"), "conf", str(out)], check=True)
    assert out.read_text() == (ROOT / "packaging" / "stereoweighd.conf").read_text()


def test_overlay_is_generated_from_the_pin_map_and_compiles(tmp_path):
    out = tmp_path / "o.dts"
    subprocess.run([sys.executable, str(ROOT / "tools" / "gen" / "hw_pins.py"), "dts", str(out)], check=True)
    assert out.read_text() == (ROOT / "hw" / "stereoweigh-overlay.dts").read_text()
    dtbo = tmp_path / "o.dtbo"
    subprocess.run(["dtc", "-@", "-I", "dts", "-O", "dtb", "-o", str(dtbo), str(out)], check=True, capture_output=True)
    back = subprocess.run(["dtc", "-I", "dtb", "-O", "dts", str(dtbo)], check=True, capture_output=True, text=True).stdout
    pins = json.loads((ROOT / "hw" / "pins.json").read_text())
    # the compiled blob carries the pin numbers of the map
    cells = " ".join(f"0x{p['gpio']:02x}" for p in pins["lines"])
    assert f"brcm,pins = <{cells}>" in back
    assert "linux,rs485-enabled-at-boot-time" in back
