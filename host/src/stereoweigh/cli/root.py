"""The `stereoweigh` group: every foreseen failure (a StereoweighError) is
printed in one line and ends the command with its exit code."""

from __future__ import annotations

import click

from .. import __version__
from ..errors import StereoweighError


class _Main(click.Group):
    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except StereoweighError as e:
            click.echo(f"stereoweigh: {e}", err=True)
            ctx.exit(int(e.exit_code))


@click.group(cls=_Main)
@click.version_option(__version__, prog_name="stereoweigh")
def main() -> None:
    """Commission, service and simulate a stereoweigh box."""
