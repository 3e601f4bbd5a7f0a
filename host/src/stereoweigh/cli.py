"""The `stereoweigh` command: a thin layer over the operations modules."""

from __future__ import annotations

import json
import pathlib

import click

from . import __version__


@click.group()
@click.version_option(__version__, prog_name="stereoweigh")
def main() -> None:
    """Commission, service and simulate a stereoweigh box."""


@main.group()
def sim() -> None:
    """Synthetic scenes with exact truth."""


@sim.command("scene")
@click.option("--kind", type=click.Choice(["pile", "hopper", "ridge"]), default="pile", show_default=True)
@click.option("--seed", type=int, default=1, show_default=True)
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=pathlib.Path), required=True)
@click.option("--name", help="a named scene of the catalogue (overrides --kind)")
@click.option("--random", "random_seed", type=int, help="a random installation drawn from this seed (overrides the rest)")
@click.option("--camera-height", type=float, default=1.0, show_default=True, help="metres above the floor")
@click.option("--baseline", type=float, default=0.12, show_default=True, help="metres")
@click.option("--size", "size_m", type=float, default=0.3, show_default=True, help="pile diameter / hopper width, m")
@click.option("--height", "height_m", type=float, default=0.09, show_default=True, help="material height, m")
@click.option("--tilt", type=float, default=0.0, show_default=True, help="mount tilt, degrees")
@click.option("--width", type=int, default=720, show_default=True)
@click.option("--image-height", type=int, default=576, show_default=True)
@click.option("--hfov", type=float, default=60.0, show_default=True, help="horizontal field of view, degrees")
def sim_scene(kind, seed, out, name, random_seed, camera_height, baseline, size_m, height_m, tilt, width,
              image_height, hfov):
    """Render a scene folder (calib.yml, tare/, load/, truth.json)."""
    import math

    from .sim import catalog
    from .sim.scene import Rig, SceneSpec, generate

    if random_seed is not None:
        from .sim.random_scene import generate_random

        truth = generate_random(random_seed, out)
        click.echo(json.dumps({k: v for k, v in truth.items() if k != "spec"}, indent=1))
        return
    if name:
        known = {**catalog.scenes(), **catalog.check_scenes()}
        spec = known.get(name)
        if spec is None:
            raise click.BadParameter(f"unknown scene {name!r}; known: {', '.join(known)}")
    else:
        f = (width / 2) / math.tan(math.radians(hfov / 2))
        rig = catalog.fractional_height(Rig(height_m=camera_height, baseline_m=baseline, f_px=f, width=width,
                                            height=image_height, tilt_deg=tilt))
        spec = SceneSpec(kind=kind, seed=seed, rig=rig, size_m=size_m, height_m=height_m)
    truth = generate(spec, out)
    click.echo(json.dumps({k: v for k, v in truth.items() if k != "spec"}, indent=1))


@sim.command("boards")
@click.option("--random", "random_seed", type=int, required=True, help="the rig and board drawn from this seed")
@click.option("--kind", type=click.Choice(["chessboard", "charuco"]), default="chessboard", show_default=True)
@click.option("--views", "n_views", type=int, default=20, show_default=True)
@click.option("--rays", type=click.IntRange(1, 4), default=2, show_default=True, help="rays per pixel side")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=pathlib.Path), required=True)
def sim_boards(random_seed, kind, n_views, rays, out):
    """Render calibration pairs of a random rig (leftNN.png/rightNN.png, for `calibrate`), its true
    calibration (truth_calib.yml, the calib.yml format) and its board spec (board.txt)."""
    import cv2

    from .calib.boards import Board
    from .sim.board_render import render_rig_views
    from .sim.rigs import random_rig, write_truth

    rig, spec, deform = random_rig(random_seed, kind)
    out.mkdir(parents=True, exist_ok=True)
    views = render_rig_views(rig, Board.parse(spec), n_views, seed=random_seed % 997 + 1, deform=deform, ss=rays)
    for i, (left, right) in enumerate(views):
        cv2.imwrite(str(out / f"left{i:02d}.png"), left)
        cv2.imwrite(str(out / f"right{i:02d}.png"), right)
    write_truth(rig, out / "truth_calib.yml")
    (out / "board.txt").write_text(spec + "\n")
    click.echo(f"{out}: {len(views)} pairs of board {spec} (printed {1000 * (deform.amp_m if deform else 0):.2f} mm "
               f"off its drawing), truth in truth_calib.yml")


@main.group()
def diag() -> None:
    """Diagnostics of a box."""


def _box(modbus: str):
    from .transport.modbus import ModbusBox

    host, _, port = modbus.partition(":")
    return ModbusBox(host, int(port or 1502))


@diag.command("status")
@click.option("--modbus", "modbus", metavar="HOST[:PORT]", help="Modbus TCP address of the box")
@click.option("--port", metavar="DEV", help="or the service port")
@click.option("--trigger", is_flag=True, help="command a measurement first and wait for it")
@click.option("--json", "as_json", is_flag=True)
def diag_status(modbus, port, trigger, as_json):
    """Identity, last result, status and fault counters, over Modbus TCP or the service port."""
    from . import modbus_map as mm
    from .ops import diag as ops
    from .transport.modbus import BoxError

    if port:
        return _status_over_service(port, trigger, as_json)
    if not modbus:
        _fail("give --modbus HOST[:PORT] or --port DEV", 2)

    try:
        with _box(modbus) as box:
            snap = ops.trigger_and_wait(box) if trigger else ops.status(box)
    except BoxError as e:
        click.echo(f"stereoweigh: {e}", err=True)
        raise SystemExit(e.exit_code)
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


# -- calibration ------------------------------------------------------------

@main.command("calibrate")
@click.argument("folder", type=click.Path(file_okay=False, path_type=pathlib.Path))
@click.option("--board", "spec", required=True, metavar="SPEC",
              help="chessboard:COLSxROWS:SQUARE_M (inner corners) or charuco:COLSxROWS:SQUARE_M:MARKER_M:DICT")
@click.option("--out", type=click.Path(dir_okay=False, path_type=pathlib.Path), required=True, help="calib.yml")
@click.option("--report", type=click.Path(file_okay=False, path_type=pathlib.Path), help="write an HTML report here")
@click.option("--live", is_flag=True, help="capture the views from the box first (into FOLDER)")
@click.option("--port", metavar="DEV", help="the box's service port (with --live)")
@click.option("--views", "want", type=int, default=15, show_default=True, help="good views to collect (with --live)")
@click.option("--max-captures", type=int, default=200, show_default=True)
def calibrate_cmd(folder, spec, out, report, live, port, want, max_captures):
    """Calibrate the stereo pair from left*/right* image pairs in FOLDER (or captured live into it)."""
    from .calib import report as rep
    from .calib.boards import Board, BoardError
    from .calib.pairs import find_pairs
    from .calib.stereo import CalibrationError, calibrate, to_yaml

    try:
        board = Board.parse(spec)
    except BoardError as e:
        _fail(e, 2)
    if live:
        _live_capture(folder, board, port, want, max_captures)
    elif not folder.is_dir():
        _fail(f"{folder}: no such folder (or capture into it with --live --port DEV)", 2)
    views, problems = find_pairs(folder)
    for p in problems:
        click.echo(f"skipped: {p}", err=True)
    try:
        r = calibrate(board, views)
    except CalibrationError as e:
        _fail(f"calibration failed: {e}", 8)
    to_yaml(r, out)
    for v in r.rejected:
        click.echo(f"rejected {v.name}: {v.reason}")
    for w in r.coverage["warnings"]:
        click.echo(f"warning: {w}")
    click.echo(f"{out}: {len(r.used)} of {len(r.views)} views, stereo RMS {r.rms_px:.3f} px (left "
               f"{r.mono_rms[0]:.3f}, right {r.mono_rms[1]:.3f}), rectified vertical disparity mean "
               f"{r.rect['mean_abs_dy_px']:.3f} px")
    click.echo(f"model: {rep.model_line(r)}")
    click.echo(f"uncertainty: {rep.uncertainty_line(r)}")
    if report:
        click.echo(f"report: {rep.write(r, report)}")


@main.command("mount")
@click.option("--hopper", required=True, metavar="WxL", help="hopper (or bay) opening, metres, e.g. 1.2x0.8")
@click.option("--fill", "fill_m", type=float, required=True, help="typical mean material height, metres")
@click.option("--material", type=click.Choice(["coarse", "medium", "fine"]), default="medium", show_default=True)
@click.option("--accuracy", type=float, default=0.5, show_default=True, help="wanted volume accuracy, per cent")
@click.option("--all", "show_all", is_flag=True, help="every mount that meets it, not only the three lowest")
def mount_cmd(hopper, fill_m, material, accuracy, show_all):
    """Recommend camera height, baseline and lens, with the expected volume error."""
    from .ops import mount as ops

    try:
        w, l = (float(x) for x in hopper.lower().split("x"))
    except ValueError:
        _fail(f"--hopper {hopper!r}: expected WIDTHxLENGTH in metres, e.g. 1.2x0.8", 2)
    found = ops.recommend(w, l, fill_m, accuracy)
    if not found:
        _fail(f"no mount of the {len(ops.LENSES_MM)} lenses and baselines tried reaches {accuracy} %: "
              "accept a larger error or split the hopper between two boxes", 1)
    click.echo(f"hopper {w} x {l} m, fill {fill_m} m ({material}), wanted {accuracy} %; sensor IMX296 "
               f"{ops.SENSOR_W}x{ops.SENSOR_H}, {ops.PIXEL_M * 1e6:.2f} um")
    for m in found if show_all else found[:3]:
        click.echo(f"  height {m.height_m:.2f} m, baseline {m.baseline_m:.2f} m, lens {m.lens_mm:g} mm "
                   f"(f {m.f_px:.0f} px): expected volume error {m.volume_error_pct:.2f} %, depth noise "
                   f"{m.depth_resolution_mm:.2f} mm per pixel")
    density = {"coarse": 1500, "medium": 1575, "fine": 1575}[material]
    click.echo(f"mass error follows the volume error (density {density} kg/m3 from the parameter set)")


def _live_capture(folder, board, port, want, max_captures):
    from .calib.live import capture_views
    from .transport.service import ServiceError

    if not port:
        _fail("--live needs --port DEV", 2)

    def progress(kept, want_, n, status):
        click.echo(f"capture {n}: {status}; good views so far {kept}/{want_}")
    try:
        with _client(port, 115200) as c:
            kept, n = capture_views(c, board, folder, want, max_captures, progress)
    except ServiceError as e:
        _fail(e)
    if kept < want:
        _fail(f"only {kept} good views in {n} captures: show the board to both cameras, moved and tilted", 8)


# -- parameter sets ---------------------------------------------------------

def _fail(e, code=None):
    click.echo(f"stereoweigh: {e}", err=True)
    raise SystemExit(code if code is not None else getattr(e, "exit_code", 6))


@main.group()
def params() -> None:
    """Build, inspect and check parameter sets (files)."""


@params.command("build")
@click.option("--calib", type=click.Path(exists=True, dir_okay=False, path_type=pathlib.Path), required=True,
              help="calib.yml (FORMATS.md)")
@click.option("--settings", type=click.Path(exists=True, dir_okay=False, path_type=pathlib.Path),
              help="JSON with the settings to change (flat 'matcher.p1' or nested); defaults for the rest")
@click.option("--id", "set_id", help="the set's name (default: set-DATE-HASH)")
@click.option("--out", type=click.Path(dir_okay=False, path_type=pathlib.Path), required=True)
def params_build(calib, settings, set_id, out):
    """Write a parameter set from a calibration and settings."""
    from .ops import params as ops
    from .params.container import SetError

    try:
        p = ops.build(calib, settings, out, set_id)
    except SetError as e:
        _fail(e, 6)
    click.echo(f"{out}: parameter set {p.id!r} ({out.stat().st_size} bytes)")


@params.command("show")
@click.argument("set_file", type=click.Path(dir_okay=False, path_type=pathlib.Path))
@click.option("--json", "as_json", is_flag=True)
def params_show(set_file, as_json):
    """Every field of a set, metrologically relevant ones marked."""
    from rich.console import Console
    from rich.table import Table

    from .ops import params as ops
    from .params.container import SetError
    from .params.paramset import FIELDS

    try:
        p = ops.read(set_file)
    except SetError as e:
        _fail(e, 6)
    if as_json:
        click.echo(json.dumps({"id": p.id, "settings": p.settings}, indent=1))
        return
    t = Table(title=f"{set_file}: {p.id}")
    for col in ("key", "value", "unit", "M"):
        t.add_column(col)
    for k, v in p.settings.items():
        t.add_row(k, json.dumps(v), FIELDS[k].get("unit", ""), "M" if FIELDS[k]["metrological"] else "")
    Console().print(t)
    click.echo("M: metrologically relevant (refused while the box is sealed)")


@params.command("diff")
@click.argument("a", type=click.Path(dir_okay=False, path_type=pathlib.Path))
@click.argument("b", type=click.Path(dir_okay=False, path_type=pathlib.Path))
def params_diff(a, b):
    """Fields that differ (exit 0: none, 1: some)."""
    from .ops import params as ops
    from .params.container import SetError

    try:
        pa, pb = ops.read(a), ops.read(b)
    except SetError as e:
        _fail(e, 6)
    d = ops.diff(pa, pb)
    for k, va, vb, metro in d:
        click.echo(f"{'M' if metro else ' '} {k}: {json.dumps(va)} -> {json.dumps(vb)}")
    click.echo(f"{len(d)} field(s) differ between {pa.id!r} and {pb.id!r}")
    raise SystemExit(1 if d else 0)


@params.command("verify")
@click.argument("set_file", type=click.Path(dir_okay=False, path_type=pathlib.Path))
def params_verify(set_file):
    """Exit 0 only for an intact set of a known schema (6 damaged, 7 newer schema)."""
    from .ops import params as ops

    code, msg = ops.verify(set_file)
    click.echo(msg, err=code != 0)
    raise SystemExit(code)


# -- the service port -------------------------------------------------------

def _client(port, baud):
    from .transport.service import ServiceClient

    return ServiceClient(port, baud)


def _service_errors(f):
    import functools

    @functools.wraps(f)
    def wrapper(*a, **kw):
        from .transport.service import ServiceError

        try:
            return f(*a, **kw)
        except ServiceError as e:
            _fail(e)
    return wrapper


port_option = click.option("--port", required=True, metavar="DEV", help="service port (e.g. /dev/ttyUSB0)")
baud_option = click.option("--baud", type=int, default=115200, show_default=True)


@main.command("flash")
@click.argument("set_file", type=click.Path(dir_okay=False, path_type=pathlib.Path))
@port_option
@baud_option
@_service_errors
def flash_cmd(set_file, port, baud):
    """Upload a parameter set, verify it whole, commit it (on trial until the next good measurement).

    An interrupted flash resumes where it stopped when run again."""
    from rich.progress import BarColumn, DownloadColumn, Progress, TextColumn

    from .ops import flash as ops
    from .ops import params as pops

    code, msg = pops.verify(set_file)
    if code:
        _fail(msg, code)
    data = set_file.read_bytes()
    with _client(port, baud) as c, Progress(TextColumn("flash"), BarColumn(), DownloadColumn(),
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
@_service_errors
def box_identify(port, baud, as_json):
    """Firmware, parameter set, audit counter and seal."""
    from .ops import flash as ops

    with _client(port, baud) as c:
        r = ops.identify(c, retries=8)  # a technician waits 5 s for "no answer", not 25
    if as_json:
        click.echo(json.dumps(r))
        return
    click.echo(f"firmware {r['fw_version']} ({r['fw_hash']}), protocol {r['protocol_version']}, schema "
               f"{r['schema_version']}")
    click.echo(f"parameter set {r['set_id']!r} ({r['set_state']}), sha256 {r['set_sha256']}")
    click.echo(f"audit counter {r['audit_counter']}, {'sealed' if r['sealed'] else 'unsealed'}")


@box.command("get")
@click.argument("key")
@port_option
@baud_option
@_service_errors
def box_get(key, port, baud):
    """One setting of the set in force."""
    with _client(port, baud) as c:
        r = c.call("get_setting", key=key)
    click.echo(r["value"])


@box.command("set")
@click.argument("key")
@click.argument("value")
@port_option
@baud_option
@_service_errors
def box_set(key, value, port, baud):
    """Change one setting (VALUE as JSON: 1.5, true, '"E"', '[1,2,3]'): a new set, on trial, logged."""
    with _client(port, baud) as c:
        r = c.call("set_setting", key=key, value=value, timeout_s=3.0)
    click.echo(f"set {r['set_id']!r} in force (on trial)")


@box.command("seal")
@port_option
@baud_option
@_service_errors
def box_seal(port, baud):
    """Seal the box: metrologically relevant settings refused until unsealed."""
    with _client(port, baud) as c:
        c.call("seal")
    click.echo("sealed")


@box.command("unseal")
@port_option
@baud_option
@click.option("--key", prompt=True, hide_input=True, help="the seal key (prompted if not given)")
@_service_errors
def box_unseal(port, baud, key):
    """Unseal with the key configured on the box (logged, a wrong key too)."""
    with _client(port, baud) as c:
        c.call("unseal", key=key)
    click.echo("unsealed")


@box.command("confirm")
@port_option
@baud_option
@_service_errors
def box_confirm(port, baud):
    """Confirm the set on trial now."""
    with _client(port, baud) as c:
        r = c.call("confirm", timeout_s=3.0)
    click.echo(f"set {r['set_id']!r} confirmed")


@box.command("rollback")
@port_option
@baud_option
@_service_errors
def box_rollback(port, baud):
    """Back to the previous set."""
    with _client(port, baud) as c:
        r = c.call("rollback", timeout_s=3.0)
    click.echo(f"set {r['set_id']!r} in force")


@_service_errors
def _status_over_service(port, trigger, as_json):
    from . import modbus_map as mm
    from .ops import box as bops
    from .ops import flash as fops

    with _client(port, 115200) as c:
        if trigger:
            seq = c.call("last_result")["seq"]
            c.call("trigger")
            bops.wait_for_measurement(c, seq)
        ident, res = fops.identify(c), c.call("last_result")
    names = [n for n, b in mm.STATUS_BITS.items() if res["status"] & (1 << b)]
    if as_json:
        click.echo(json.dumps({**ident, **res, "status_names": names, "fault": mm.FAULTS.get(res["fault_code"])}))
        return
    click.echo(f"firmware {ident['fw_version']}, parameter set {ident['set_id']!r} ({ident['set_state']}), "
               f"audit counter {ident['audit_counter']}, {'sealed' if ident['sealed'] else 'unsealed'}")
    click.echo(f"measurement {res['seq']}: volume {res['volume_m3']:.6f} m3, mass {res['mass_kg']:.3f} kg, "
               f"level {res['level_m']:.4f} m, quality {res['quality']:.3f}")
    click.echo(f"status: {', '.join(names) or '-'}; fault: {mm.FAULTS.get(res['fault_code'])}")


@main.command("tare")
@port_option
@baud_option
@click.option("--count", type=int, default=5, show_default=True, help="captures averaged (per-pixel median)")
@_service_errors
def tare_cmd(port, baud, count):
    """Commission the empty hopper: capture, average, store the tare in the parameter set."""
    from .ops import box as ops

    with _client(port, baud) as c:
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
@_service_errors
def check_cmd(port, baud, diameter, tolerance):
    """Field verification: measure a reference sphere and report the scale error (exit 1 beyond tolerance)."""
    from .ops import box as ops

    with _client(port, baud) as c:
        r = ops.check(c, diameter)
    click.echo(f"sphere: measured {1000 * r['measured_m']:.2f} mm, nominal {1000 * diameter:.2f} mm, error "
               f"{r['error_pct']:+.2f} % ({r['points']} points, fit RMS {r['rms_mm']:.2f} mm, measurement {r['seq']})")
    if abs(r["error_pct"]) > tolerance:
        click.echo(f"outside {tolerance} %: the calibration has drifted (a knock, heat?): recalibrate", err=True)
        raise SystemExit(1)
    click.echo(f"within {tolerance} %")


@diag.command("snapshot")
@port_option
@baud_option
@click.option("--out", type=click.Path(file_okay=False, path_type=pathlib.Path), required=True)
@click.option("--trigger", is_flag=True, help="measure first")
@_service_errors
def diag_snapshot(port, baud, out, trigger):
    """Raw pair, rectified pair with epipolar lines, disparity and height map in colour, as PNG."""
    from .ops import box as ops

    with _client(port, baud) as c:
        files = ops.snapshot(c, out, trigger)
    for name, path in files.items():
        click.echo(f"{name}: {path}")


@diag.command("selftest")
@port_option
@baud_option
@_service_errors
def diag_selftest(port, baud):
    """LED, trigger, camera sync skew, exposure (exit 1 on a failure)."""
    from .ops import box as ops

    with _client(port, baud) as c:
        ok, rep = ops.selftest(c)
    click.echo(f"capture (LED, trigger, both cameras): {rep['capture']}")
    if rep.get("skew_us", -1) >= 0:
        click.echo(f"sync skew {rep['skew_us']:.1f} us (limit {rep['skew_limit_us']:.0f} us)")
    if "mean_level" in rep:
        click.echo(f"exposure: mean level {rep['mean_level']:.0f} of 255")
    click.echo(f"camera {rep['camera']}, lines {rep['lines']}")
    click.echo("self-test passed" if ok else "self-test FAILED")
    raise SystemExit(0 if ok else 1)


@diag.command("watch")
@click.option("--modbus", "modbus", required=True, metavar="HOST[:PORT]")
@click.option("--interval", type=float, default=1.0, show_default=True)
@click.option("--count", type=int, default=0, help="stop after this many updates (0: until Ctrl-C)")
def diag_watch(modbus, interval, count):
    """Live values in a terminal table."""
    import time as _time

    from rich.live import Live
    from rich.table import Table

    from .transport.modbus import BoxError

    def table(v):
        t = Table(title=f"stereoweigh at {modbus}")
        t.add_column("value")
        t.add_column("now", justify="right")
        for k in ("seq", "volume_m3", "mass_kg", "level_m", "quality", "status", "fault_code", "param_set_id",
                  "audit_counter", "measurements_total"):
            t.add_row(k, f"{v[k]:.6g}" if isinstance(v[k], float) else str(v[k]))
        return t
    try:
        with _box(modbus) as box, Live(auto_refresh=False) as live:
            n = 0
            while count == 0 or n < count:
                live.update(table(box.read().values), refresh=True)
                n += 1
                if count == 0 or n < count:
                    _time.sleep(interval)
    except BoxError as e:
        _fail(e)
    except KeyboardInterrupt:
        pass


@diag.command("log")
@click.option("--port", metavar="DEV", help="read the log from the box's service port")
@click.option("--file", "file_", type=click.Path(exists=True, dir_okay=False, path_type=pathlib.Path),
              help="or check a copy of the log file")
@baud_option
@click.option("--verify", is_flag=True, help="check the hash chain; exit 6 with the first bad sequence number")
@click.option("--tail", type=int, default=20, show_default=True, help="entries to print (0: all)")
@_service_errors
def diag_log(port, file_, baud, verify, tail):
    """The event log: every change of settings, seal and recovery, chained by hash."""
    from .ops import event_log as ev
    from .ops import flash as ops

    if not port and not file_:
        _fail("give --port DEV or --file FILE", 2)
    if port:
        with _client(port, baud) as c:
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
            raise SystemExit(6)
        click.echo(f"log verify: intact, {c.entries} entries, audit counter {c.audit_counter}")


if __name__ == "__main__":
    main()
