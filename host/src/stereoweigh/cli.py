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


if __name__ == "__main__":
    main()
