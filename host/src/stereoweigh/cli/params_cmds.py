"""Parameter-set files: build, show, diff, verify."""

from __future__ import annotations

import json
import pathlib

import click

from ..errors import ExitCode
from .root import main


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
    from ..ops import params as ops

    p = ops.build(calib, settings, out, set_id)
    click.echo(f"{out}: parameter set {p.id!r} ({out.stat().st_size} bytes)")


@params.command("show")
@click.argument("set_file", type=click.Path(dir_okay=False, path_type=pathlib.Path))
@click.option("--json", "as_json", is_flag=True)
def params_show(set_file, as_json):
    """Every field of a set, metrologically relevant ones marked."""
    from rich.console import Console
    from rich.table import Table

    from ..ops import params as ops
    from ..params.paramset import FIELDS

    p = ops.read(set_file)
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
    from ..ops import params as ops

    pa, pb = ops.read(a), ops.read(b)
    d = ops.diff(pa, pb)
    for k, va, vb, metro in d:
        click.echo(f"{'M' if metro else ' '} {k}: {json.dumps(va)} -> {json.dumps(vb)}")
    click.echo(f"{len(d)} field(s) differ between {pa.id!r} and {pb.id!r}")
    raise SystemExit(ExitCode.NOT_MET if d else ExitCode.DONE)


@params.command("verify")
@click.argument("set_file", type=click.Path(dir_okay=False, path_type=pathlib.Path))
def params_verify(set_file):
    """Exit 0 only for an intact set of a known schema (6 damaged, 7 newer schema)."""
    from ..ops import params as ops

    code, msg = ops.verify(set_file)
    click.echo(msg, err=code != 0)
    raise SystemExit(code)
