"""The audit trail against the real daemon: a sealed box whose event log is
deleted, cut short or rewritten, or whose seal file is edited, latches
audit_trail_broken at the next start, and its counter does not go down
(WELMEC 7.2; Measurement Canada's non-resettable event counter)."""

import hashlib
import json

import pytest

from stereoweigh import modbus_map as mm
from stereoweigh.transport.modbus import ModbusBox
from test_service import KEY, box, cli, identify, link, scene  # noqa: F401 (fixtures)

BROKEN = 1 << mm.STATUS_BITS["audit_trail_broken"]


def delete(data):
    (data / "events.log").unlink()


def truncate(data):
    log = data / "events.log"
    log.write_text("".join(log.read_text().splitlines(keepends=True)[:-3]))


def rechain(data):
    """Edit the first entry and recompute every SHA-256 after it: a chain whole again, without the device key."""
    log, prev, out = data / "events.log", "0" * 64, []
    for i, line in enumerate(log.read_text().splitlines()):
        j = json.loads(line.split("\t")[0])
        j["prev"] = prev
        if i == 0:
            j["details"] = "nothing happened here"
        body = json.dumps(j, separators=(",", ":"))
        prev = hashlib.sha256(body.encode()).hexdigest()
        out.append(f"{body}\t{prev}\n")
    log.write_text("".join(out))


def unseal_file(data):
    (data / "sealed").write_text("unsealed\n")


@pytest.mark.parametrize("tamper", [delete, truncate, rechain, unseal_file], ids=lambda f: f.__name__)
def test_a_tampered_trail_latches_audit_trail_broken_and_the_counter_holds(tmp_path, link, box, tamper):
    lk, data = link(), tmp_path / "box"
    d = box(lk, key=KEY, data_dir=data)
    assert cli("box", "set", "capture.settle_ms", "7", "--port", lk.host_path).returncode == 0
    assert cli("box", "confirm", "--port", lk.host_path).returncode == 0
    before = identify(lk.host_path)
    assert before["sealed"] == 1 and before["audit_trail_broken"] == 0
    assert d.stop() == 0
    tamper(data)

    d = box(lk, key=KEY, data_dir=data)
    ident = identify(lk.host_path)
    assert ident["audit_trail_broken"] == 1 and ident["audit_trail_why"], ident
    assert ident["audit_counter"] > before["audit_counter"]  # not lower: the anchor's, and the break counted
    assert ident["sealed"] == 1
    with ModbusBox("127.0.0.1", d.port) as mb:
        assert mb.read().values["status"] & BROKEN
    r = cli("diag", "status", "--port", lk.host_path)
    assert "AUDIT TRAIL BROKEN" in r.stdout, r.stdout + r.stderr
    # only an unseal with the key clears it, logged; it stays cleared over a restart
    assert cli("box", "unseal", "--key", KEY, "--port", lk.host_path).returncode == 0
    assert identify(lk.host_path)["audit_trail_broken"] == 0
    assert d.stop() == 0
    box(lk, key=KEY, data_dir=data)
    after = identify(lk.host_path)
    assert after["audit_trail_broken"] == 0 and after["sealed"] == 0, after
    types = [json.loads(line.split("\t")[0])["type"] for line in (data / "events.log").read_text().splitlines()]
    assert types.count("audit_trail_broken") == 1 and "audit_trail_cleared" in types, types
