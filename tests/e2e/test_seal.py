"""The seal against the real daemon: zero setting within its range while
sealed (OIML R 76-1:2006, 4.5.1), refusals logged without flooding the log."""

import json
import shutil
import subprocess

import pytest

from stereoweigh import modbus_map as mm
from stereoweigh.transport.modbus import ModbusBox
from test_appliance import wait_for
from test_service import KEY, box, cli, identify, link, scene  # noqa: F401 (fixtures)

CAPACITY_M3 = 0.05  # the range is then +-1 litre: the lab pile (3 litres) is beyond it
ZERO_OUT_OF_RANGE = next(c for c, n in mm.FAULTS.items() if n == "zero_out_of_range")


def entries(data):
    return [json.loads(line.split("\t")[0]) for line in (data / "events.log").read_text().splitlines()]


def command(mb, code):
    return mb.client.write_register(mm.HOLDING["command"][0], code, slave=1)


def test_a_sealed_box_takes_a_tare_only_within_its_zero_setting_range(scene, tmp_path, link, box):
    view = tmp_path / "view"  # the scene, whose load pair is swapped for the empty one below
    shutil.copytree(scene, view)
    truth = json.loads((view / "truth.json").read_text())["volume_m3"]
    lk, data = link(), tmp_path / "box"
    d = box(lk, data_dir=data, scene_dir=view)  # unsealed: declare the capacity
    assert cli("box", "set", "measure.capacity_m3", CAPACITY_M3, "--port", lk.host_path).returncode == 0
    assert cli("box", "confirm", "--port", lk.host_path).returncode == 0
    assert d.stop() == 0

    # sealed, the load in view and measured: command 2 gets exception 06 at once
    d = box(lk, key=KEY, data_dir=data, scene_dir=view)
    with ModbusBox("127.0.0.1", d.port) as mb:
        assert not command(mb, 1).isError()
        v = wait_for(mb, lambda v: v["seq"] >= 1 and v["status"] & (1 << 9))
        assert v["volume_m3"] > 2 * 0.02 * CAPACITY_M3
        r = command(mb, 2)
        assert r.isError() and r.exception_code == 6
    assert d.stop() == 0
    refused = [e for e in entries(data) if e["type"] == "zero_out_of_range"]
    assert len(refused) == 1 and "the last measurement shows" in refused[0]["details"], refused
    assert not refused[0]["metrological"]

    # sealed, nothing measured since the start: the write is taken, the loop
    # compares the new tare with the one in force and refuses it
    d = box(lk, key=KEY, data_dir=data, scene_dir=view)
    with ModbusBox("127.0.0.1", d.port) as mb:
        assert not command(mb, 2).isError()
        v = wait_for(mb, lambda v: v["fault_code"] == ZERO_OUT_OF_RANGE)
        assert not v["status"] & (1 << 8)  # the tare in force stays
    assert d.stop() == 0
    refused = [e for e in entries(data) if e["type"] == "zero_out_of_range"]
    assert len(refused) == 2 and "from the tare in force" in refused[1]["details"], refused
    net = float(refused[1]["details"].split("zero change ")[1].split()[0])
    assert abs(net - truth) < 0.1 * truth, (net, truth)  # the zero change is the pile
    assert not any(e["type"] == "tare" for e in entries(data))

    # sealed, the view empty: taken and logged with its zero change
    for side in ("left", "right"):
        shutil.copy(view / "tare" / f"{side}.png", view / "load" / f"{side}.png")
    d = box(lk, key=KEY, data_dir=data, scene_dir=view)
    with ModbusBox("127.0.0.1", d.port) as mb:
        assert not command(mb, 2).isError()
        wait_for(mb, lambda v: any(e["type"] == "tare" for e in entries(data)))
        assert mb.read().values["fault_code"] == 0
    tare_hash = json.loads(cli("box", "get", "tare.sha256", "--port", lk.host_path).stdout)
    assert len(tare_hash) == 64
    assert d.stop() == 0
    tare = [e for e in entries(data) if e["type"] == "tare"]
    assert len(tare) == 1 and tare[0]["source"] == "modbus" and "zero change +0.0000" in tare[0]["details"], tare
    assert tare[0]["metrological"]


def test_a_flood_of_refused_writes_adds_an_entry_and_leaves_the_counter(scene, tmp_path, link, box):
    lk, data = link(), tmp_path / "box"
    d = box(lk, key=KEY, data_dir=data)
    before = len(entries(data))
    with ModbusBox("127.0.0.1", d.port) as mb:
        audit0 = mb.read().values["audit_counter"]
        for i in range(10_000):
            r = mb.client.write_register(mm.HOLDING["density_kg_m3"][0], 1600 + i % 100, slave=1)
            assert r.isError() and r.exception_code == 1
        assert mb.read().values["audit_counter"] == audit0
    assert d.stop() == 0
    added = entries(data)[before:]
    refused = [e for e in added if e["type"] == "refused_sealed"]
    # the first at once, the rest counted in one entry at the stop (the flood lasts less than a minute)
    assert len(refused) == 2 and "9999 refused since the last entry" in refused[1]["details"], refused
    assert len(added) <= 4, [e["type"] for e in added]


def test_unseal_is_locked_out_after_five_wrong_keys(scene, tmp_path, link, box):
    lk = link()
    box(lk, key=KEY)
    for _ in range(5):
        r = cli("box", "unseal", "--key", "guess", "--port", lk.host_path)
        assert r.returncode == 5 and "wrong unseal key" in r.stderr, r.stderr
    r = cli("box", "unseal", "--key", KEY, "--port", lk.host_path)  # the right key, too late
    assert r.returncode == 5 and "locked out" in r.stderr, r.stderr
    assert identify(lk.host_path)["sealed"] == 1



def test_the_box_firmware_refuses_the_replay_camera_when_sealed(scene, tmp_path, link, box, aarch64_cmd):
    """A development build (the host presets, SW_SEALED_REPLAY) seals a box on recorded scenes; the box's own
    build (aarch64, Debian 13) refuses to run that sealed box on the replay camera: exit code 25, logged."""
    lk, data = link(), tmp_path / "box"
    d = box(lk, key=KEY, data_dir=data)  # sealed at its first start by the configured key
    assert identify(lk.host_path)["sealed"]
    assert d.stop() == 0
    version = subprocess.run([*aarch64_cmd, "--version"], capture_output=True, text=True, check=True).stdout
    assert "sealed replay: refused" in version
    with pytest.raises(AssertionError, match="daemon exited"):  # it never listens
        box(lk, key=KEY, data_dir=data, cmd=aarch64_cmd)
    refused = [e for e in entries(data) if e["type"] == "config_refused"]
    assert refused and "replay camera" in refused[-1]["details"], refused
    code = subprocess.run([*aarch64_cmd, "run", "--config", str(next(tmp_path.glob("run-*.json")))],
                          capture_output=True, text=True, timeout=120)
    assert code.returncode == 25 and "replay camera" in code.stdout + code.stderr
