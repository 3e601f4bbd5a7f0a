"""Calibration and mount planning."""

from __future__ import annotations

import pathlib

import click

from ..errors import ExitCode
from .common import baud_option, client, fail
from .root import main


@main.command("calibrate")
@click.argument("folder", type=click.Path(file_okay=False, path_type=pathlib.Path))
@click.option("--board", "spec", required=True, metavar="SPEC",
              help="chessboard:COLSxROWS:SQUARE_M (inner corners) or charuco:COLSxROWS:SQUARE_M:MARKER_M:DICT")
@click.option("--out", type=click.Path(dir_okay=False, path_type=pathlib.Path), required=True, help="calib.yml")
@click.option("--report", type=click.Path(file_okay=False, path_type=pathlib.Path), help="write an HTML report here")
@click.option("--live", is_flag=True, help="capture the views from the box first (into FOLDER)")
@click.option("--port", metavar="DEV", help="the box's service port (with --live)")
@baud_option
@click.option("--views", "want", type=int, default=15, show_default=True, help="good views to collect (with --live)")
@click.option("--max-captures", type=int, default=200, show_default=True)
def calibrate_cmd(folder, spec, out, report, live, port, baud, want, max_captures):
    """Calibrate the stereo pair from left*/right* image pairs in FOLDER (or captured live into it)."""
    from ..calib import report as rep
    from ..calib.boards import Board
    from ..calib.pairs import find_pairs
    from ..calib.stereo import CalibrationError, calibrate, to_yaml

    board = Board.parse(spec)
    if live:
        _live_capture(folder, board, port, baud, want, max_captures)
    elif not folder.is_dir():
        fail(f"{folder}: no such folder (or capture into it with --live --port DEV)")
    views, problems = find_pairs(folder)
    for p in problems:
        click.echo(f"skipped: {p}", err=True)
    try:
        r = calibrate(board, views)
    except CalibrationError as e:
        fail(f"calibration failed: {e}", ExitCode.CALIBRATION)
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


def _live_capture(folder, board, port, baud, want, max_captures):
    from ..calib.live import capture_views

    if not port:
        fail("--live needs --port DEV")

    def progress(kept, want_, n, status):
        click.echo(f"capture {n}: {status}; good views so far {kept}/{want_}")
    with client(port, baud) as c:
        kept, n = capture_views(c, board, folder, want, max_captures, progress)
    if kept < want:
        fail(f"only {kept} good views in {n} captures: show the board to both cameras, moved and tilted",
             ExitCode.CALIBRATION)


@main.command("mount")
@click.option("--hopper", required=True, metavar="WxL", help="hopper (or bay) opening, metres, e.g. 1.2x0.8")
@click.option("--fill", "fill_m", type=float, required=True, help="typical mean material height, metres")
@click.option("--material", type=click.Choice(["coarse", "medium", "fine"]), default="medium", show_default=True)
@click.option("--accuracy", type=float, default=0.5, show_default=True, help="wanted volume accuracy, per cent")
@click.option("--all", "show_all", is_flag=True, help="every mount that meets it, not only the three lowest")
def mount_cmd(hopper, fill_m, material, accuracy, show_all):
    """Recommend camera height, baseline and lens, with the expected volume error."""
    from ..ops import mount as ops
    from ..param_schema import DECLARATION

    try:
        w, l = (float(x) for x in hopper.lower().split("x"))
    except ValueError:
        fail(f"--hopper {hopper!r}: expected WIDTHxLENGTH in metres, e.g. 1.2x0.8")
    found = ops.recommend(w, l, fill_m, accuracy)
    if not found:
        fail(f"no mount of the {len(ops.LENSES_MM)} lenses and baselines tried reaches {accuracy} %: "
             "accept a larger error or split the hopper between two boxes", ExitCode.NOT_MET)
    click.echo(f"hopper {w} x {l} m, fill {fill_m} m ({material}), wanted {accuracy} %; sensor IMX296 "
               f"{ops.SENSOR_W}x{ops.SENSOR_H}, {ops.PIXEL_M * 1e6:.2f} um")
    for m in found if show_all else found[:3]:
        click.echo(f"  height {m.height_m:.2f} m, baseline {m.baseline_m:.2f} m, lens {m.lens_mm:g} mm "
                   f"(f {m.f_px:.0f} px): expected volume error {m.volume_error_pct:.2f} %, depth noise "
                   f"{m.depth_resolution_mm:.2f} mm per pixel")
    density = next(f["default"] for f in DECLARATION["fields"] if f["key"] == f"materials.{material}_kg_m3")
    click.echo(f"mass error follows the volume error (density {density} kg/m3 from the parameter set)")
