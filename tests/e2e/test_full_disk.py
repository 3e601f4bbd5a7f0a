"""A full disk under the event log, against the real daemon: the log on a
64 KB tmpfs fills; a change it cannot record is refused and undone (over
Modbus exception 04), the daemon stays up, the log stays whole, and once
there is room again changes are taken."""

import os
import subprocess

import pytest

from stereoweigh import modbus_map as mm
from stereoweigh.ops import event_log
from stereoweigh.transport.modbus import ModbusBox
from test_service import box, cli, link, scene  # noqa: F401 (fixtures)

LOG_FS_BYTES = 64 * 1024


@pytest.fixture
def small_fs(tmp_path):
    mnt = tmp_path / "logfs"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={LOG_FS_BYTES}", "tmpfs", str(mnt)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], check=False)


def fill(mnt):
    """Fills the file system to the last byte."""
    fd = os.open(mnt / "filler", os.O_WRONLY | os.O_CREAT)
    try:
        while os.write(fd, b"\0" * 512):
            pass
    except OSError:
        pass
    finally:
        os.close(fd)


def test_a_full_log_disk_refuses_changes_and_keeps_the_log_whole(tmp_path, link, box, small_fs):
    lk = link()
    log = small_fs / "events.log"
    d = box(lk, data_dir=tmp_path / "box", extra={"event_log": str(log)})
    fill(small_fs)
    # the log's last page still takes a few entries; then a change cannot be recorded
    for n in range(40):
        before = float(cli("box", "get", "capture.settle_ms", "--port", lk.host_path).stdout.strip())
        r = cli("box", "set", "capture.settle_ms", 6 + n, "--port", lk.host_path)
        if r.returncode != 0:  # the change was refused and undone
            assert "event log cannot be written" in r.stderr, r.stdout + r.stderr
            assert float(cli("box", "get", "capture.settle_ms", "--port", lk.host_path).stdout.strip()) == before
            break
        r = cli("box", "confirm", "--port", lk.host_path)
        if r.returncode != 0:  # confirmed, but its entry did not fit: an error answer all the same
            assert "disk full" in r.stderr, r.stdout + r.stderr
            break
    assert r.returncode != 0, "the log never filled"
    with ModbusBox("127.0.0.1", d.port) as mb:
        reg = mm.HOLDING["density_kg_m3"][0]
        density0 = mb.client.read_holding_registers(reg, count=1, slave=1).registers[0]
        r = mb.client.write_register(reg, density0 + 10, slave=1)
        assert r.isError() and r.exception_code == 4
        assert mb.client.read_holding_registers(reg, count=1, slave=1).registers[0] == density0
    c = event_log.check(log.read_text())
    assert c.ok and not c.torn_tail, c.problem
    # room again: changes are taken and logged
    (small_fs / "filler").unlink()
    assert cli("box", "set", "capture.settle_ms", 99, "--port", lk.host_path).returncode == 0
    c2 = event_log.check(log.read_text())
    assert c2.ok and c2.last_seq == c.last_seq + 1
    assert d.proc.poll() is None
