"""Diagnostics of a box: status, snapshot, self-test, live values, the event log."""

from __future__ import annotations

import json
import pathlib

import click

from ..errors import ExitCode
from .common import baud_option, client, fail, modbus_box, port_option
from .root import main


@main.group()
def diag() -> None:
    """Diagnostics of a box."""


@diag.command("status")
@click.option("--modbus", "modbus", metavar="HOST[:PORT]", help="Modbus TCP address of the box")
@click.option("--port", metavar="DEV", help="or the service port")
@baud_option
@click.option("--trigger", is_flag=True, help="command a measurement first and wait for it")
@click.option("--json", "as_json", is_flag=True)
def diag_status(modbus, port, baud, trigger, as_json):
    """Identity, last result, status and fault counters, over Modbus TCP or the service port."""
    from .. import modbus_map as mm
    from ..ops import diag as ops

    if port:
        return _status_over_service(port, baud, trigger, as_json)
    if not modbus:
        fail("give --modbus HOST[:PORT] or --port DEV")
    with modbus_box(modbus) as box:
        snap = ops.trigger_and_wait(box) if trigger else ops.status(box)
    v = snap.values
    if as_json:
        click.echo(json.dumps({**v, "status_names": snap.status_names(), "fault": mm.FAULTS.get(v["fault_code"])}))
        return
    click.echo(f"{v['vendor']} {v['model']} firmware {v['fw_major']}.{v['fw_minor']}.{v['fw_patch']}, map {v['map_version']}")
    click.echo(f"measurement {v['seq']}: volume {v['volume_m3']:.6f} m3, mass {v['mass_kg']:.3f} kg, "
               f"level {v['level_m']:.4f} m, quality {v['quality']:.3f}")
    click.echo(f"status: {', '.join(snap.status_names()) or '-'}; fault: {mm.FAULTS.get(v['fault_code'])}")
    counts = {k[6:]: v[k] for k in v if k.startswith("count_")}
    click.echo("fault counters: " + ", ".join(f"{k} {n}" for k, n in counts.items()))
    click.echo("health: " + _health(v))


def _health(v):
    """The field's health figures of the last measurement, in one line ('?' where the box does not know)."""
    def num(x, fmt):
        return "?" if x != x else format(x, fmt)  # NaN: unknown
    throttled = "?" if v["throttled"] == 0xFFFFFFFF else f"0x{v['throttled']:x}"
    clock = "not synchronised" if v["status"] & (1 << mm_bit("clock_unsynced")) else "synchronised"
    return (f"sharpness {num(v['sharpness'], '.3f')}, saturated {num(100 * v['saturated_fraction'], '.2f')} %, "
            f"dark {num(100 * v['dark_fraction'], '.2f')} %, SoC {num(v['soc_temp_c'], '.1f')} C, "
            f"throttled {throttled}, clock {clock}")


def mm_bit(name):
    from .. import modbus_map as mm
    return mm.STATUS_BITS[name]


def _status_over_service(port, baud, trigger, as_json):
    from .. import modbus_map as mm
    from ..ops import box as ops

    with client(port, baud) as c:
        ident, res = ops.status(c, trigger)
    names = [n for n, b in mm.STATUS_BITS.items() if res["status"] & (1 << b)]
    if as_json:
        click.echo(json.dumps({**ident, **res, "status_names": names, "fault": mm.FAULTS.get(res["fault_code"])}))
        return
    click.echo(f"firmware {ident['fw_version']}, parameter set {ident['set_id']!r} ({ident['set_state']}), "
               f"audit counter {ident['audit_counter']}, {'sealed' if ident['sealed'] else 'unsealed'}")
    click.echo(f"measurement {res['seq']}: volume {res['volume_m3']:.6f} m3, mass {res['mass_kg']:.3f} kg, "
               f"level {res['level_m']:.4f} m, quality {res['quality']:.3f}")
    click.echo(f"status: {', '.join(names) or '-'}; fault: {mm.FAULTS.get(res['fault_code'])}")
    if ident.get("audit_trail_broken"):
        click.echo(f"AUDIT TRAIL BROKEN: {ident['audit_trail_why']} (an unseal with the key clears it)")


@diag.command("snapshot")
@port_option
@baud_option
@click.option("--out", type=click.Path(file_okay=False, path_type=pathlib.Path), required=True)
@click.option("--trigger", is_flag=True, help="measure first")
def diag_snapshot(port, baud, out, trigger):
    """Raw pair, rectified pair with epipolar lines, disparity and height map in colour, as PNG."""
    from ..ops import box as ops

    with client(port, baud) as c:
        files = ops.snapshot(c, out, trigger)
    for name, path in files.items():
        click.echo(f"{name}: {path}")


@diag.command("selftest")
@port_option
@baud_option
def diag_selftest(port, baud):
    """LED, trigger, camera sync skew, exposure (exit 1 on a failure)."""
    from ..ops import box as ops

    with client(port, baud) as c:
        ok, rep = ops.selftest(c)
    click.echo(f"capture (LED, trigger, both cameras): {rep['capture']}")
    if rep.get("skew_us", -1) >= 0:
        click.echo(f"sync skew {rep['skew_us']:.1f} us (limit {rep['skew_limit_us']:.0f} us)")
    if "mean_level" in rep:
        click.echo(f"exposure: mean level {rep['mean_level']:.0f} of 255")
    click.echo(f"camera {rep['camera']}, lines {rep['lines']}")
    click.echo("self-test passed" if ok else "self-test FAILED")
    raise SystemExit(ExitCode.DONE if ok else ExitCode.NOT_MET)


@diag.command("watch")
@click.option("--modbus", "modbus", required=True, metavar="HOST[:PORT]")
@click.option("--interval", type=float, default=1.0, show_default=True)
@click.option("--count", type=int, default=0, help="stop after this many updates (0: until Ctrl-C)")
def diag_watch(modbus, interval, count):
    """Live values in a terminal table."""
    import time as _time

    from rich.live import Live
    from rich.table import Table

    def table(v):
        t = Table(title=f"stereoweigh at {modbus}")
        t.add_column("value")
        t.add_column("now", justify="right")
        for k in ("seq", "volume_m3", "mass_kg", "level_m", "quality", "status", "fault_code", "param_generation",
                  "audit_counter", "measurements_total"):
            t.add_row(k, f"{v[k]:.6g}" if isinstance(v[k], float) else str(v[k]))
        return t
    try:
        with modbus_box(modbus) as box, Live(auto_refresh=False) as live:
            n = 0
            while count == 0 or n < count:
                live.update(table(box.read().values), refresh=True)
                n += 1
                if count == 0 or n < count:
                    _time.sleep(interval)
    except KeyboardInterrupt:
        pass


@diag.command("log")
@click.option("--port", metavar="DEV", help="read the log from the box's service port")
@click.option("--file", "file_", type=click.Path(exists=True, dir_okay=False, path_type=pathlib.Path),
              help="or check a copy of the log file")
@baud_option
@click.option("--verify", is_flag=True, help="check the hash chain; exit 6 with the first bad sequence number")
@click.option("--tail", type=int, default=20, show_default=True, help="entries to print (0: all)")
def diag_log(port, file_, baud, verify, tail):
    """The event log: every change of settings, seal and recovery, chained by hash."""
    from ..ops import event_log as ev
    from ..ops import flash as ops

    if not port and not file_:
        fail("give --port DEV or --file FILE")
    if port:
        with client(port, baud) as c:
            text = ops.read_log(c)
    else:
        text = file_.read_text(errors="replace")
    for e in ev.entries(text)[-tail if tail else None:]:
        click.echo(f"{e.get('seq')!s:>5} {e.get('time', '')} {e.get('type', '')} [{e.get('source', '')}] "
                   f"{e.get('old_id', '')} -> {e.get('new_id', '')}: {e.get('details', '')}")
    if verify:
        c = ev.check(text)
        if not c.ok:
            kind = "torn last entry (power cut)" if c.torn_tail else "BROKEN CHAIN"
            click.echo(f"log verify: {kind} at seq {c.first_bad_seq}: {c.problem}; {c.entries} entries before it "
                       "are intact", err=True)
            raise SystemExit(ExitCode.DAMAGED)
        click.echo(f"log verify: intact, {c.entries} entries, audit counter {c.audit_counter}")
