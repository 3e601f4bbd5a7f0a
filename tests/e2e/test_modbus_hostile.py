"""The Modbus TCP server against careless and hostile clients, on the real daemon: malformed and partly
invalid writes change nothing; a client that never reads, a crowd of idle connections in a process short
of file descriptors and a slowloris stall neither a PLC polling at 10 Hz nor the measuring loop."""

import socket
import struct
import threading
import time

from stereoweigh import modbus_map as mm
from stereoweigh.transport.modbus import ModbusBox
from test_appliance import Daemon, daemon_on, scene, wait_for  # noqa: F401 (fixtures)

COMMAND, MATERIAL, DENSITY = (mm.HOLDING[n][0] for n in ("command", "material", "density_kg_m3"))


def frame(pdu: bytes, unit: int = 1, tid: int = 7) -> bytes:
    return struct.pack(">HHHB", tid, 0, len(pdu) + 1, unit) + pdu


def exchange(sock, pdu: bytes, unit: int = 1) -> bytes:
    """One request, its reply's PDU."""
    sock.sendall(frame(pdu, unit))
    head = b""
    while len(head) < 7:
        head += sock.recv(7 - len(head))
    n = struct.unpack(">H", head[4:6])[0] - 1
    body = b""
    while len(body) < n:
        body += sock.recv(n - len(body))
    return body


def holding(box):
    r = box.client.read_holding_registers(0, count=mm.HOLDING_REGISTERS, slave=1)
    assert not r.isError()
    return r.registers


def test_malformed_and_partly_invalid_writes_change_nothing(daemon_on):
    d = daemon_on(period=0)  # measurements only when triggered
    with ModbusBox("127.0.0.1", d.port) as box, socket.create_connection(("127.0.0.1", d.port), timeout=5) as s:
        before, total = holding(box), box.read().values["measurements_total"]
        # FC23 writing material 2 and command 1 (trigger): refused, but its bytes stay in the server's buffers
        fc23 = struct.pack(">BHHHHB", 23, 0, 3, COMMAND, 2, 4) + struct.pack(">HH", 1, 2)
        assert exchange(s, fc23) == bytes([23 | 0x80, 1])
        # FC16, quantity 1, byte count 0, no value: libmodbus alone would take the stale bytes as one
        assert exchange(s, struct.pack(">BHHB", 16, COMMAND, 1, 0)) == bytes([16 | 0x80, 3])
        assert exchange(s, struct.pack(">BHHB", 16, MATERIAL, 1, 0)) == bytes([16 | 0x80, 3])
        # FC16 of a valid trigger and an invalid material: neither is taken
        assert exchange(s, struct.pack(">BHHBHH", 16, COMMAND, 2, 4, mm.COMMANDS["trigger"], 7)) == bytes([0x90, 3])
        # FC16 of a valid material and an unknown command: neither is taken
        assert exchange(s, struct.pack(">BHHBHH", 16, COMMAND, 2, 4, 99, 2)) == bytes([0x90, 3])
        # FC22 (mask write) of material, FC06 to the broadcast unit
        assert exchange(s, struct.pack(">BHHH", 22, MATERIAL, 0, 2)) == bytes([22 | 0x80, 1])
        assert exchange(s, struct.pack(">BHH", 6, MATERIAL, 2), unit=0) == bytes([6 | 0x80, 1])
        time.sleep(1.5)  # a trigger taken by mistake would have measured by now
        assert holding(box) == before
        assert box.read().values["measurements_total"] == total
        # the density written again unchanged, many times: nothing is committed, nothing logged
        ident = box.read().values
        for _ in range(20):
            assert exchange(s, struct.pack(">BHH", 6, DENSITY, before[DENSITY])) == struct.pack(">BHH", 6, DENSITY,
                                                                                                before[DENSITY])
        after = box.read().values
        assert (after["param_generation"], after["audit_counter"]) == (ident["param_generation"], ident["audit_counter"])
        # the same connection still takes a whole, valid write
        assert exchange(s, struct.pack(">BHHBH", 16, MATERIAL, 1, 2, 2)) == struct.pack(">BHH", 16, MATERIAL, 1)
        assert holding(box)[MATERIAL] == 2
        assert not box.client.write_register(COMMAND, mm.COMMANDS["trigger"], slave=1).isError()
        wait_for(box, lambda v: v["measurements_total"] == total + 1)  # and a trigger


class Hostile:
    """The clients of the hostile test, each in its own thread until stop()."""

    def __init__(self, port):
        self.port, self.stopping, self.threads = port, threading.Event(), []
        self.idle, self.flood_sent, self.slow_closed, self.crowd_closed, self.crowd_opened = [], 0, 0, 0, 0
        self.flood_closed = False

    def start(self, fn):
        t = threading.Thread(target=fn, daemon=True)
        t.start()
        self.threads.append(t)

    def flood(self):
        """200 000 read requests on one connection, never a reply read."""
        req = frame(struct.pack(">BHH", 4, 0, mm.INPUT_REGISTERS)) * 1000
        with socket.create_connection(("127.0.0.1", self.port)) as s:
            try:
                for _ in range(200):
                    s.sendall(req)
                    self.flood_sent += 1000
                s.settimeout(5.0)
                while s.recv(65536):  # what the server sent before it gave up on this client
                    pass
                self.flood_closed = True
            except OSError:
                self.flood_closed = True  # reset: the server closed it, it does not read its replies

    @staticmethod
    def open(c):
        try:
            return c.recv(1, socket.MSG_PEEK) != b""
        except BlockingIOError:  # nothing to read, not closed
            return True
        except OSError:
            return False

    def crowd(self):
        """80 connections that never send a byte, opened again as the server closes them."""
        while not self.stopping.is_set():
            for c in [c for c in self.idle if not self.open(c)]:
                c.close()
                self.crowd_closed += 1
            self.idle = [c for c in self.idle if c.fileno() >= 0]
            while len(self.idle) < 80:
                try:
                    c = socket.create_connection(("127.0.0.1", self.port), timeout=1)
                    c.setblocking(False)
                    self.idle.append(c)
                    self.crowd_opened += 1
                except OSError:
                    break
            time.sleep(0.2)

    def slowloris(self):
        """A request one byte every 0.45 s, started again when the server closes it."""
        req = frame(struct.pack(">BHH", 4, 0, 2))
        while not self.stopping.is_set():
            try:
                with socket.create_connection(("127.0.0.1", self.port)) as s:
                    for b in req:
                        s.sendall(bytes([b]))
                        if self.stopping.wait(0.45):
                            return
            except OSError:
                self.slow_closed += 1

    def stop(self):
        self.stopping.set()
        for c in self.idle:
            c.close()


def test_hostile_clients_stall_neither_a_10hz_poller_nor_the_loop(daemon, scene, tmp_path):
    sock_path = str(tmp_path / "notify.sock")
    notify = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    notify.bind(sock_path)
    notify.setblocking(False)
    d = Daemon(["prlimit", "--nofile=64", str(daemon)], scene, tmp_path, period=0.5, extra={"threads": 1},
               env={"NOTIFY_SOCKET": sock_path, "WATCHDOG_USEC": "500000"})
    hostile = Hostile(d.port)
    try:
        with ModbusBox("127.0.0.1", d.port) as box:
            first = box.read().values["measurements_total"]
            for fn in (hostile.flood, hostile.crowd, hostile.slowloris):
                hostile.start(fn)
            worst, t_end = 0.0, time.monotonic() + 8.0
            while time.monotonic() < t_end:
                t0 = time.monotonic()
                values = box.read().values  # raises on an error or a timeout
                worst = max(worst, time.monotonic() - t0)
                time.sleep(0.1)
            pings = 0
            while True:
                try:
                    pings += b"WATCHDOG=1" in notify.recv(4096)
                except BlockingIOError:
                    break
        print(f"\nworst reply {1000 * worst:.1f} ms; flood sent {hostile.flood_sent}; slowloris closed "
              f"{hostile.slow_closed} times; flood closed {hostile.flood_closed}; idle connections opened {hostile.crowd_opened}, closed {hostile.crowd_closed}; "
              f"measurements {first} -> {values['measurements_total']}; pings {pings}")
        assert worst < 0.100
        assert values["measurements_total"] - first >= 8  # 8 s at 0.5 s
        assert hostile.slow_closed >= 2  # its frame never completes, its connection is closed
        assert hostile.crowd_closed > 80  # the idle make way, again and again (none closed: no limit)
        assert hostile.flood_closed
        assert pings >= 8
    finally:
        hostile.stop()
        assert d.stop() == 0
        notify.close()
