"""stereoweighd run: the appliance on replay data and simulated lines,
read by real Modbus clients (pymodbus, mbpoll) on loopback."""

import contextlib
import ctypes
import json
import math
import os
import pathlib
import re
import shutil
import signal
import socket
import struct
import subprocess
import threading
import time

import pytest

from conftest import ROOT
from stereoweigh import modbus_map as mm
from stereoweigh.sim import catalog
from stereoweigh.transport.modbus import ModbusBox, decode

SCENES = ROOT / "build" / "scenes"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    src = catalog.ensure(SCENES, "lab-3l")
    dst = tmp_path_factory.mktemp("scene") / "lab-3l"
    shutil.copytree(src, dst)  # faults.json is written here, never into the cache
    return dst


def wait_for_port(port, proc, timeout=30.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            return
        except OSError:
            assert proc.poll() is None, "daemon exited"
            time.sleep(0.1)
    raise AssertionError("daemon did not open its Modbus port")


class Daemon:
    def __init__(self, cmd, scene, tmp, period=0.5, stall_s=20.0, env=None, extra=None, log_to=None):
        self.port = free_port()
        cfg = {"camera": f"replay:{scene}", "lines": "sim", "calibration": str(scene / "calib.yml"),
               "tare": {"left": str(scene / "tare" / "left.png"), "right": str(scene / "tare" / "right.png")},
               "modbus": {"bind": "127.0.0.1", "port": self.port}, "schedule": {"period_s": period},
               "capture": {"timeout_ms": 300, "skew_limit_us": 200, "retries": 2}, "material": 1, "threads": 2,
               "watchdog": {"stall_s": stall_s}, "data_dir": str(tmp / f"data-{self.port}")}
        for k, v in (extra or {}).items():
            if v is None:
                cfg.pop(k, None)  # a key left out
                continue
            cfg[k] = {**cfg[k], **v} if isinstance(v, dict) and isinstance(cfg.get(k), dict) else v
        self.config = tmp / f"run-{self.port}.json"
        self.config.write_text(json.dumps(cfg))
        self.log_path = log_to or tmp / f"run-{self.port}.log"
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen([*cmd, "run", "--config", str(self.config)], stdout=self.log,
                                     stderr=subprocess.STDOUT, env={**os.environ, **(env or {})})
        wait_for_port(self.port, self.proc)

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        rc = self.proc.wait(timeout=20)
        self.log.close()
        return rc


@pytest.fixture
def daemon_on(daemon, scene, tmp_path):
    started = []

    def start(**kw):
        d = Daemon([str(daemon)], scene, tmp_path, **kw)
        started.append(d)
        return d

    yield start
    for d in started:
        if d.proc.poll() is None:
            assert d.stop() == 0
    (scene / "faults.json").unlink(missing_ok=True)


def wait_for(box, pred, timeout=20.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        s = box.read()
        if pred(s.values):
            return s.values
        time.sleep(0.1)
    raise AssertionError(f"condition not reached; last: {s.values}")


def f32(x):
    return struct.unpack(">f", struct.pack(">f", x))[0]


def test_registers_equal_what_measure_prints(daemon, daemon_on, scene):
    d = daemon_on()
    ref = json.loads(subprocess.run([str(daemon), "measure", str(scene), "--json", "--material", "medium"],
                                    capture_output=True, text=True, check=True).stdout)
    with ModbusBox("127.0.0.1", d.port) as box:
        v = wait_for(box, lambda v: v["seq"] >= 1)
    assert v["vendor"] == "stereoweigh" and v["test_float"] == 123456.0
    assert v["volume_m3"] == f32(ref["volume_m3"])
    assert v["mass_kg"] == f32(ref["mass_kg"])
    assert v["level_m"] == f32(ref["max_height_m"])
    assert v["volume_u_m3"] == f32(ref["volume_u_m3"]) and v["mass_u_kg"] == f32(ref["mass_u_kg"])
    assert ref["valid"] and v["inconsistency"] == 0
    assert v["status"] & (1 << mm.STATUS_BITS["valid"]) and v["fault_code"] == 0
    # the field's health beside it: the pair's exposure as measure reads it, the board as the kernel says
    assert v["saturated_fraction"] == f32(ref["view"]["saturated_fraction"])
    assert v["dark_fraction"] == f32(ref["view"]["dark_fraction"])
    assert bool(v["status"] & (1 << mm.STATUS_BITS["clock_unsynced"])) == (not clock_synchronised())
    zone = pathlib.Path("/sys/class/thermal/thermal_zone0/temp")
    if zone.exists():
        assert abs(v["soc_temp_c"] - int(zone.read_text()) / 1000) < 10
    else:
        assert math.isnan(v["soc_temp_c"])


def clock_synchronised():
    """The kernel's word, as adjtimex(2) gives it: neither TIME_ERROR nor STA_UNSYNC."""
    class Timex(ctypes.Structure):
        _fields_ = [("modes", ctypes.c_uint), ("offset", ctypes.c_long), ("freq", ctypes.c_long),
                    ("maxerror", ctypes.c_long), ("esterror", ctypes.c_long), ("status", ctypes.c_int),
                    ("rest", ctypes.c_long * 40)]
    t = Timex()
    state = ctypes.CDLL(None).adjtimex(ctypes.byref(t))
    return state != 5 and not t.status & 0x40  # TIME_ERROR, STA_UNSYNC


@pytest.fixture(params=["x86_64", "aarch64"])
def daemon_cmd(request, daemon):
    return [str(daemon)] if request.param == "x86_64" else request.getfixturevalue("aarch64_cmd")


def test_mbpoll_reads_the_test_float_and_the_volume(daemon_cmd, scene, tmp_path):
    d = Daemon(daemon_cmd, scene, tmp_path, period=0.5)
    request_stop = d.stop
    with ModbusBox("127.0.0.1", d.port) as box:
        wait_for(box, lambda v: v["seq"] >= 1, timeout=120)
    addr = mm.INPUT["test_float"][0]
    def poll(*order):
        # -t 3:float input registers as floats, -0 0-based addresses; -B: most significant word first
        p = subprocess.run(["mbpoll", "-m", "tcp", "-p", str(d.port), "-a", "1", "-0", "-t", "3:float", *order,
                            "-r", str(addr), "-c", "1", "-1", "127.0.0.1"], capture_output=True, text=True, timeout=20)
        assert p.returncode == 0, p.stdout + p.stderr
        return re.search(rf"^\[{addr}\]:\s+(\S+)$", p.stdout, re.M).group(1)

    try:
        assert poll("-B") == "123456"   # the documented word order
        assert poll() != "123456"       # the other one does not read it: the check is real
    finally:
        assert request_stop() == 0


def test_exceptions_02_03_06_from_a_real_client(daemon_on, scene):
    d = daemon_on(period=0)
    with ModbusBox("127.0.0.1", d.port) as box:
        c = box.client
        r = c.read_input_registers(mm.INPUT_REGISTERS - 1, count=4, slave=1)
        assert r.isError() and r.exception_code == 2
        r = c.write_register(mm.HOLDING["command"][0], 99, slave=1)
        assert r.isError() and r.exception_code == 3
        r = c.write_register(mm.HOLDING["material"][0], 7, slave=1)
        assert r.isError() and r.exception_code == 3
        # a slow camera keeps the next measurement running for 3 s
        (scene / "faults.json").write_text(json.dumps({"delay_ms": 3000}))
        assert not c.write_register(mm.HOLDING["command"][0], mm.COMMANDS["trigger"], slave=1).isError()
        wait_for(box, lambda v: v["status"] & (1 << mm.STATUS_BITS["measuring"]), timeout=5)
        r = c.write_register(mm.HOLDING["command"][0], mm.COMMANDS["take_tare"], slave=1)
        assert r.isError() and r.exception_code == 6
        (scene / "faults.json").unlink()


@pytest.mark.parametrize("fault,bit,code,counter", [
    ({"timeout": True}, "camera_timeout", 1, "count_camera_timeout"),
    ({"skew_us": 800}, "sync_skew", 2, "count_sync_skew"),
    ({"black": True}, "dark_frame", 3, "count_dark_frame"),
    ({"frozen": True}, "frozen_frame", 4, "count_frozen_frame"),
])
def test_faults_are_reported_counted_and_cleared_by_themselves(daemon_on, scene, fault, bit, code, counter):
    d = daemon_on(period=0.3)
    with ModbusBox("127.0.0.1", d.port) as box:
        first = wait_for(box, lambda v: v["seq"] >= 1)
        (scene / "faults.json").write_text(json.dumps(fault))
        v = wait_for(box, lambda v: v["fault_code"] == code and v[counter] >= 1)
        assert v["status"] & (1 << mm.STATUS_BITS[bit]) and v["status"] & (1 << mm.STATUS_BITS["fault"])
        assert v["volume_m3"] == first["volume_m3"], "the last good result stays in force"
        (scene / "faults.json").unlink()
        seq = v["seq"]
        v = wait_for(box, lambda v: v["seq"] > seq and v["fault_code"] == 0)
        assert not v["status"] & (1 << mm.STATUS_BITS[bit]) and v[counter] >= 1
    assert d.proc.poll() is None


def test_a_camera_that_gives_no_frame_five_captures_in_a_row_ends_the_process(daemon_on, scene):
    """Each capture without a frame is a fault the next capture may clear (above); five in a row end the
    process with exit code 27, for systemd to start it afresh."""
    d = daemon_on(period=0.2)
    with ModbusBox("127.0.0.1", d.port) as box:
        wait_for(box, lambda v: v["seq"] >= 1)
        (scene / "faults.json").write_text(json.dumps({"timeout": True}))
        counts = []
        while d.proc.poll() is None and len(counts) < 400:
            try:
                counts.append(box.read().values["count_camera_timeout"])
            except Exception:  # the process ended between two reads
                break
            time.sleep(0.05)
    assert d.proc.wait(timeout=20) == 27
    assert counts and 4 <= max(counts) <= 5  # counted until the fifth, which ends it
    assert "no frame in 5 captures in a row" in d.log_path.read_text()


def test_watchdog_pings_stop_while_a_measurement_stalls(daemon, scene, tmp_path):
    sock_path = str(tmp_path / "notify.sock")
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    s.bind(sock_path)
    s.settimeout(0.1)
    d = Daemon([str(daemon)], scene, tmp_path, period=0.2, stall_s=1.0,
               env={"NOTIFY_SOCKET": sock_path, "WATCHDOG_USEC": "200000"})

    def collect(seconds):
        msgs, t0 = [], time.monotonic()
        while time.monotonic() - t0 < seconds:
            try:
                msgs.append(s.recv(4096).decode())
            except socket.timeout:
                pass
        return msgs

    try:
        first = collect(2.0)
        assert any("READY=1" in m for m in first)
        assert sum("WATCHDOG=1" in m for m in first) >= 5
        (scene / "faults.json").write_text(json.dumps({"delay_ms": 6000}))  # the loop blocks in capture
        collect(2.0)  # the stall limit (1 s) runs out
        assert sum("WATCHDOG=1" in m for m in collect(2.0)) == 0
        (scene / "faults.json").unlink()
        assert sum("WATCHDOG=1" in m for m in collect(6.0)) >= 3
    finally:
        (scene / "faults.json").unlink(missing_ok=True)
        assert d.stop() == 0
        assert any("STOPPING=1" in m for m in collect(0.5))
        s.close()


def test_four_clients_at_10hz_see_no_failed_request_and_no_torn_read(daemon_on):
    seconds = float(os.environ.get("SW_SOAK_S", "30"))
    d = daemon_on(period=1.0)
    stats = {"ok": 0, "failed": 0, "torn": 0}
    lock = threading.Lock()

    def client():
        with ModbusBox("127.0.0.1", d.port) as box:
            t0 = time.monotonic()
            while time.monotonic() - t0 < seconds:
                r = box.client.read_input_registers(0, count=mm.INPUT_REGISTERS, slave=1)
                with lock:
                    if r.isError():
                        stats["failed"] += 1
                    else:
                        v = decode(r.registers)
                        stats["ok"] += 1
                        stats["torn"] += v["seq"] != v["seq_end"]
                time.sleep(0.1)

    ts = [threading.Thread(target=client) for _ in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    with ModbusBox("127.0.0.1", d.port) as box:
        total = box.read().values["measurements_total"]
    print(f"\n4 clients x {seconds:.0f} s: {stats}, measurements {total}")
    assert stats["failed"] == 0 and stats["torn"] == 0
    assert stats["ok"] >= 4 * seconds * 10 * 0.8
    assert total >= seconds * 0.8 - 1


def test_a_bad_config_is_refused_with_the_key_named(daemon, tmp_path):
    cfg = tmp_path / "bad.json"
    cfg.write_text(json.dumps({"camera": "replay:/nowhere", "calibration": "x", "modbus": {"port": 0}, "colour": 1}))
    p = subprocess.run([str(daemon), "run", "--config", str(cfg)], capture_output=True, text=True, timeout=20)
    assert p.returncode == 20 and "unknown key 'colour'" in p.stdout + p.stderr


@pytest.mark.parametrize("section,key,value", [("capture", "retries", 11), ("capture", "led_max_duty", 0.001),
                                               ("capture", "timeout_ms", 5), ("schedule", "period_s", -1),
                                               ("schedule", "on_gate_closed", "yes")])
def test_capture_and_schedule_keys_are_checked_by_the_parameter_schema(daemon, tmp_path, section, key, value):
    """The run configuration's capture and schedule keys are the schema's: its ranges refuse them, before any hardware."""
    cfg = tmp_path / "bad.json"
    cfg.write_text(json.dumps({"camera": "replay:/nowhere", "calibration": "x", "data_dir": str(tmp_path),
                               section: {key: value}}))
    p = subprocess.run([str(daemon), "run", "--config", str(cfg)], capture_output=True, text=True, timeout=20)
    out = p.stdout + p.stderr
    assert p.returncode == 20 and f"{section}.{key}" in out, out


def test_the_aarch64_daemon_under_qemu_publishes_the_same_numbers(daemon, aarch64_cmd, scene, tmp_path):
    ref = json.loads(subprocess.run([str(daemon), "measure", str(scene), "--json", "--material", "medium"],
                                    capture_output=True, text=True, check=True).stdout)
    d = Daemon(aarch64_cmd, scene, tmp_path, period=0)
    try:
        with ModbusBox("127.0.0.1", d.port) as box:
            box.write("command", mm.COMMANDS["trigger"])
            v = wait_for(box, lambda v: v["seq"] >= 1, timeout=120)
        assert v["volume_m3"] == f32(ref["volume_m3"]) and v["mass_kg"] == f32(ref["mass_kg"])
    finally:
        assert d.stop() == 0


@contextlib.contextmanager
def pty_pair(tmp_path):
    """Two pseudo-terminals joined by socat: (the box's end, the PLC's end)."""
    a, b = tmp_path / "box-tty", tmp_path / "plc-tty"
    socat = subprocess.Popen(["socat", f"pty,raw,echo=0,link={a}", f"pty,raw,echo=0,link={b}"])
    try:
        t0 = time.monotonic()
        while not (a.exists() and b.exists()) and time.monotonic() - t0 < 10:
            time.sleep(0.05)
        yield a, b
    finally:
        socat.terminate()
        socat.wait()


def test_modbus_rtu_through_a_pseudo_terminal_pair(daemon_cmd, scene, tmp_path):
    with pty_pair(tmp_path) as (a, b):
        # 8N1: pseudo-terminals here refuse parity bits (tcsetattr EINVAL)
        rtu = {"device": str(a), "baud": 19200, "parity": "N", "stop_bits": 1, "slave_id": 7}
        d = Daemon(daemon_cmd, scene, tmp_path, period=0.5, extra={"modbus": {"rtu": rtu}})
        port = d.port
        try:
            from pymodbus.client import ModbusSerialClient

            c = ModbusSerialClient(str(b), baudrate=19200, parity="N", stopbits=1, bytesize=8, timeout=1)
            assert c.connect()
            v = None
            for _ in range(600):  # under qemu a measurement takes seconds
                r = c.read_input_registers(0, count=mm.INPUT_REGISTERS, slave=7)
                if not r.isError():
                    v = decode(r.registers)
                    if v["seq"] >= 1:
                        break
                time.sleep(0.2)
            assert v and v["test_float"] == 123456.0 and v["seq"] >= 1
            with ModbusBox("127.0.0.1", port) as box:  # the same measurement over TCP
                w = box.read().values
            assert v["volume_m3"] == w["volume_m3"] or v["seq"] != w["seq"]
            r = c.read_input_registers(0, count=4, slave=8)  # another slave id: no answer
            assert r.isError()
            c.close()
        finally:
            assert d.stop() == 0


def test_a_smeared_window_sets_window_dirty_and_a_clean_one_clears_it(daemon, scene, tmp_path):
    from test_measure import smeared

    dirty_scene = smeared(scene, tmp_path / "smeared", "smear")
    bit = 1 << mm.STATUS_BITS["window_dirty"]
    for where, dirty in ((dirty_scene, True), (scene, False)):
        d = Daemon([str(daemon)], where, tmp_path, period=0.5)
        try:
            with ModbusBox("127.0.0.1", d.port) as box:
                v = wait_for(box, lambda v: v["seq"] >= 1, timeout=120)
            assert bool(v["status"] & bit) == dirty, v
            assert (v["sharpness"] < 0.7) == dirty and v["sharpness"] > 0, v
        finally:
            assert d.stop() == 0


def test_a_serial_port_that_refuses_rs485_mode_ends_the_start_with_its_exit_code(daemon, scene, tmp_path):
    # a pseudo-terminal has no RS-485 mode (TIOCSRS485: ENOTTY), like a UART whose RTS is not on its pins
    with pty_pair(tmp_path) as (a, _):
        cfg = {"camera": f"replay:{scene}", "lines": "sim", "calibration": str(scene / "calib.yml"),
               "modbus": {"bind": "127.0.0.1", "port": free_port(),
                          "rtu": {"device": str(a), "baud": 19200, "parity": "N", "rs485": True}},
               "data_dir": str(tmp_path / "data")}
        conf = tmp_path / "rs485.json"
        conf.write_text(json.dumps(cfg))
        r = subprocess.run([str(daemon), "run", "--config", str(conf)], capture_output=True, text=True, timeout=60)
        assert r.returncode == 26, r.stdout + r.stderr
        assert "refuses RS-485 mode" in r.stdout + r.stderr


@pytest.mark.parametrize("mode", ["0", None])
def test_the_libcamera_backend_refuses_sensors_that_are_not_in_trigger_mode(daemon, scene, tmp_path, mode):
    # None: no such file (the imx296 module not loaded); "1" passes on to libcamera, which finds no camera here
    flag = tmp_path / "trigger_mode"
    if mode is not None:
        flag.write_text(mode + "\n")
    cfg = {"camera": f"libcamera:0,1:trigger_mode_file={flag}", "lines": "sim", "calibration": str(scene / "calib.yml"),
           "modbus": {"bind": "127.0.0.1", "port": free_port()}, "data_dir": str(tmp_path / "data")}
    conf = tmp_path / "cam.json"
    conf.write_text(json.dumps(cfg))
    r = subprocess.run([str(daemon), "run", "--config", str(conf)], capture_output=True, text=True, timeout=60)
    out = r.stdout + r.stderr
    if "no libcamera backend" in out:
        pytest.skip("this build has no libcamera backend")
    assert r.returncode == 21, out
    assert (f"{flag} is 0, not 1" if mode else f"cannot read {flag}") in out, out
    flag.write_text("1\n")
    r = subprocess.run([str(daemon), "run", "--config", str(conf)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 21 and "not 1" not in r.stdout + r.stderr and "cannot read" not in r.stdout + r.stderr, \
        r.stdout + r.stderr


def test_a_measurement_follows_the_hopper_gate_closing(daemon, scene, tmp_path):
    inputs = tmp_path / "inputs.json"
    d = Daemon([str(daemon)], scene, tmp_path, period=0, log_to=tmp_path / "gate.log",
               extra={"lines": f"sim:inputs={inputs}", "schedule": {"on_gate_closed": True},
                      "log": {"level": "warn", "modules": {"capture": "info"}}})
    port = d.port
    try:
        with ModbusBox("127.0.0.1", port) as box:
            time.sleep(1.0)
            assert box.read().values["seq"] == 0  # no period, no command: nothing yet
            for n in (1, 2):
                inputs.write_text(json.dumps({"gate_closed": True}))
                wait_for(box, lambda v: v["seq"] == n)
                inputs.write_text(json.dumps({"gate_closed": False}))
                time.sleep(0.6)
                assert box.read().values["seq"] == n  # an open gate does not measure
    finally:
        assert d.stop() == 0
    text = (tmp_path / "gate.log").read_text()
    assert "hopper gate closed" in text          # capture logs at info, as configured
    assert "stereoweighd running" not in text    # app logs only warnings, as configured
