"""A box over its service port: flash, settings, seal, tare, field check."""

from __future__ import annotations

import json
import pathlib

import click

from ..errors import ExitCode
from .common import baud_option, client, fail, port_option
from .root import main


@main.command("flash")
@click.argument("set_file", type=click.Path(dir_okay=False, path_type=pathlib.Path))
@port_option
@baud_option
def flash_cmd(set_file, port, baud):
    """Upload a parameter set, verify it whole, commit it (on trial until the next good measurement).

    An interrupted flash resumes where it stopped when run again."""
    from rich.progress import BarColumn, DownloadColumn, Progress, TextColumn

    from ..ops import flash as ops
    from ..ops import params as pops

    code, msg = pops.verify(set_file)
    if code:
        fail(msg, code)
    data = set_file.read_bytes()
    with client(port, baud) as c, Progress(TextColumn("flash"), BarColumn(), DownloadColumn(),
                                            transient=True) as bar:
        task = bar.add_task("flash", total=len(data))
        rep = ops.flash(c, data, progress=lambda done, total: bar.update(task, completed=done))
    b, a = rep.before, rep.after
    if rep.resumed_at:
        click.echo(f"resumed at offset {rep.resumed_at} of {rep.size}")
    click.echo(f"before: set {b['set_id']!r} ({b['set_state']}), sha256 {b['set_sha256'][:16]}..., "
               f"audit counter {b['audit_counter']}")
    click.echo(f"after:  set {a['set_id']!r} ({a['set_state']}), sha256 {a['set_sha256'][:16]}..., "
               f"audit counter {a['audit_counter']}")
    click.echo(f"{rep.size} bytes in {rep.pieces} pieces, {rep.retries} retries; verified and committed")


@main.group()
def box() -> None:
    """Settings of a box over its service port."""


@box.command("identify")
@port_option
@baud_option
@click.option("--json", "as_json", is_flag=True)
def box_identify(port, baud, as_json):
    """Firmware, parameter set, audit counter and seal."""
    from ..ops import flash as ops

    with client(port, baud) as c:
        r = ops.identify(c, retries=8)  # a technician waits 5 s for "no answer", not 25
    if as_json:
        click.echo(json.dumps(r))
        return
    click.echo(f"firmware {r['fw_version']} ({r['fw_hash']}), protocol {r['protocol_version']}, schema "
               f"{r['schema_version']}")
    click.echo(f"parameter set {r['set_id']!r} ({r['set_state']}), sha256 {r['set_sha256']}")
    click.echo(f"audit counter {r['audit_counter']}, {'sealed' if r['sealed'] else 'unsealed'}")
    if r.get("audit_trail_broken"):
        click.echo(f"AUDIT TRAIL BROKEN: {r['audit_trail_why']} (an unseal with the key clears it)")


@box.command("get")
@click.argument("key")
@port_option
@baud_option
def box_get(key, port, baud):
    """One setting of the set in force."""
    from ..ops import box as ops

    with client(port, baud) as c:
        click.echo(ops.get_setting(c, key))


@box.command("set")
@click.argument("key")
@click.argument("value")
@port_option
@baud_option
def box_set(key, value, port, baud):
    """Change one setting (VALUE as JSON: 1.5, true, '"E"', '[1,2,3]'): a new set, on trial, logged."""
    from ..ops import box as ops

    with client(port, baud) as c:
        set_id = ops.set_setting(c, key, value)
    click.echo(f"set {set_id!r} in force (on trial)")


@box.command("seal")
@port_option
@baud_option
def box_seal(port, baud):
    """Seal the box: metrologically relevant settings refused until unsealed."""
    from ..ops import box as ops

    with client(port, baud) as c:
        ops.seal(c)
    click.echo("sealed")


@box.command("unseal")
@port_option
@baud_option
@click.option("--key", prompt=True, hide_input=True, help="the seal key (prompted if not given)")
def box_unseal(port, baud, key):
    """Unseal with the key configured on the box (logged, a wrong key too)."""
    from ..ops import box as ops

    with client(port, baud) as c:
        ops.unseal(c, key)
    click.echo("unsealed")


@box.command("confirm")
@port_option
@baud_option
def box_confirm(port, baud):
    """Confirm the set on trial now."""
    from ..ops import box as ops

    with client(port, baud) as c:
        set_id = ops.confirm(c)
    click.echo(f"set {set_id!r} confirmed")


@box.command("rollback")
@port_option
@baud_option
def box_rollback(port, baud):
    """Back to the previous set."""
    from ..ops import box as ops

    with client(port, baud) as c:
        set_id = ops.rollback(c)
    click.echo(f"set {set_id!r} in force")


@main.command("tare")
@port_option
@baud_option
@click.option("--count", type=int, default=5, show_default=True, help="captures averaged (per-pixel median)")
def tare_cmd(port, baud, count):
    """Commission the empty hopper: capture, average, store the tare in the parameter set."""
    from ..ops import box as ops

    with client(port, baud) as c:
        r = ops.tare(c, count)
    click.echo(f"tare from {r['captures']} captures stored in set {r['set_id']!r}")
    click.echo(f"box {r['camera_height_m']:.4f} m above the reference surface, tilt {r['tilt_deg']:.2f} deg, "
               f"region of interest {100 * r['coverage']:.1f} % covered")


@main.command("check")
@port_option
@baud_option
@click.option("--sphere", "diameter", type=float, required=True, metavar="D_M",
              help="diameter of the reference ball on the floor, metres (e.g. 0.085)")
@click.option("--tolerance", type=float, default=0.5, show_default=True, help="per cent")
def check_cmd(port, baud, diameter, tolerance):
    """Field verification: measure a reference sphere and report the scale error (exit 1 beyond tolerance)."""
    from ..ops import box as ops

    with client(port, baud) as c:
        r = ops.check(c, diameter)
    click.echo(f"sphere: measured {1000 * r['measured_m']:.2f} mm, nominal {1000 * diameter:.2f} mm, error "
               f"{r['error_pct']:+.2f} % ({r['points']} points, fit RMS {r['rms_mm']:.2f} mm, measurement {r['seq']})")
    if abs(r["error_pct"]) > tolerance:
        click.echo(f"outside {tolerance} %: the calibration has drifted (a knock, heat?): recalibrate", err=True)
        raise SystemExit(ExitCode.NOT_MET)
    click.echo(f"within {tolerance} %")
