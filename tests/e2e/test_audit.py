"""The audit trail against the real daemon: a sealed box whose event log is
deleted, cut short or rewritten, or whose seal file is edited, latches
audit_trail_broken at the next start, and its counter does not go down
(WELMEC 7.2; Measurement Canada's non-resettable event counter)."""

import hashlib
import json
import pathlib
import shutil
import signal
import subprocess
import time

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
    assert (data / "events.log.key").stat().st_mode & 0o777 == 0o600  # the device key, never readable by others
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


def _tare_replaced(cfg, tmp_path):
    shutil.copy(pathlib.Path(cfg["tare"]["left"]).parent.parent / "load" / "left.png", cfg["tare"]["left"])
    return cfg


def _camera_moved(cfg, tmp_path):
    other = tmp_path / "other-scene"
    shutil.copytree(cfg["camera"].removeprefix("replay:"), other)
    return {**cfg, "camera": f"replay:{other}"}


def _data_dir_moved(cfg, tmp_path):
    return {**cfg, "data_dir": str(tmp_path / "other-data")}


def _seal_key_changed(cfg, tmp_path):
    return {**cfg, "service": {**cfg["service"], "seal_key_sha256": hashlib.sha256(b"another key").hexdigest()}}


CHANGES = {"tare.left": _tare_replaced, "camera": _camera_moved, "data_dir": _data_dir_moved, "seal_key": _seal_key_changed}


def _started_once(tmp_path, scene, link, box, sealed_after=True):
    """A box on its own copy of the scene with the event log outside its data directory (as on the box)."""
    view = tmp_path / "view"
    shutil.copytree(scene, view)
    lk = link()
    d = box(lk, key=KEY, data_dir=tmp_path / "box", scene_dir=view, extra={"event_log": str(tmp_path / "trail" / "events.log")})
    if not sealed_after:
        assert cli("box", "unseal", "--key", KEY, "--port", lk.host_path).returncode == 0
    cfg = json.loads(d.config.read_text())
    assert d.stop() == 0
    return cfg, tmp_path / "trail" / "events.log"


def _run(daemon, cfg, tmp_path):
    path = tmp_path / "changed.json"
    path.write_text(json.dumps(cfg))
    return subprocess.run([str(daemon), "run", "--config", str(path)], capture_output=True, text=True, timeout=60)


def _entries(log):
    return [json.loads(line.split("\t")[0]) for line in log.read_text().splitlines()]


@pytest.mark.parametrize("item", list(CHANGES))
def test_a_sealed_box_refuses_to_start_on_a_changed_metrological_item(tmp_path, scene, link, box, daemon, item):
    cfg, log = _started_once(tmp_path, scene, link, box)
    r = _run(daemon, CHANGES[item](cfg, tmp_path), tmp_path)
    assert r.returncode == 25 and item in r.stdout + r.stderr, r.stdout + r.stderr
    refused = [e for e in _entries(log) if e["type"] == "config_refused"]
    assert len(refused) == 1 and item in refused[0]["details"], refused


def test_an_unsealed_box_starts_on_changed_items_and_logs_them(tmp_path, scene, link, box, daemon):
    cfg, log = _started_once(tmp_path, scene, link, box, sealed_after=False)
    for change in CHANGES.values():
        cfg = change(cfg, tmp_path)
    (tmp_path / "changed.json").write_text(json.dumps(cfg))
    p = subprocess.Popen([str(daemon), "run", "--config", str(tmp_path / "changed.json")], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    t0 = time.monotonic()
    while sum(e["type"] == "start" for e in _entries(log)) < 2 and time.monotonic() - t0 < 30:
        assert p.poll() is None, p.stdout.read()
        time.sleep(0.1)
    p.send_signal(signal.SIGTERM)
    assert p.wait(timeout=20) == 0
    changed = [e for e in _entries(log) if e["type"] == "config_change"]
    assert len(changed) == 1 and changed[0]["metrological"], changed
    for item in CHANGES:
        assert item in changed[0]["details"], changed
    starts = [e for e in _entries(log) if e["type"] == "start"]
    assert len(starts) == 2 and "configuration sha256 " in starts[-1]["details"]
    digest = hashlib.sha256((tmp_path / "changed.json").read_bytes()).hexdigest()
    assert starts[-1]["details"].endswith(digest)
