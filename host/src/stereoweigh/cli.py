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
@click.option("--camera-height", type=float, default=1.0, show_default=True, help="metres above the floor")
@click.option("--baseline", type=float, default=0.12, show_default=True, help="metres")
@click.option("--size", "size_m", type=float, default=0.3, show_default=True, help="pile diameter / hopper width, m")
@click.option("--height", "height_m", type=float, default=0.09, show_default=True, help="material height, m")
@click.option("--tilt", type=float, default=0.0, show_default=True, help="mount tilt, degrees")
@click.option("--width", type=int, default=720, show_default=True)
@click.option("--image-height", type=int, default=576, show_default=True)
@click.option("--hfov", type=float, default=60.0, show_default=True, help="horizontal field of view, degrees")
def sim_scene(kind, seed, out, name, camera_height, baseline, size_m, height_m, tilt, width, image_height, hfov):
    """Render a scene folder (calib.yml, tare/, load/, truth.json)."""
    import math

    from .sim import catalog
    from .sim.scene import Rig, SceneSpec, generate

    if name:
        spec = catalog.scenes().get(name)
        if spec is None:
            raise click.BadParameter(f"unknown scene {name!r}; known: {', '.join(catalog.scenes())}")
    else:
        f = (width / 2) / math.tan(math.radians(hfov / 2))
        rig = catalog.fractional_height(Rig(height_m=camera_height, baseline_m=baseline, f_px=f, width=width,
                                            height=image_height, tilt_deg=tilt))
        spec = SceneSpec(kind=kind, seed=seed, rig=rig, size_m=size_m, height_m=height_m)
    truth = generate(spec, out)
    click.echo(json.dumps({k: v for k, v in truth.items() if k != "spec"}, indent=1))


@main.group()
def diag() -> None:
    """Diagnostics of a box."""


def _box(modbus: str):
    from .transport.modbus import ModbusBox

    host, _, port = modbus.partition(":")
    return ModbusBox(host, int(port or 1502))


@diag.command("status")
@click.option("--modbus", "modbus", required=True, metavar="HOST[:PORT]", help="Modbus TCP address of the box")
@click.option("--trigger", is_flag=True, help="command a measurement first and wait for it")
@click.option("--json", "as_json", is_flag=True)
def diag_status(modbus, trigger, as_json):
    """Identity, last result, status and fault counters, read over Modbus."""
    from . import modbus_map as mm
    from .ops import diag as ops
    from .transport.modbus import BoxError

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


if __name__ == "__main__":
    main()
