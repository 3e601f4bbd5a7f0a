"""The `stereoweigh` command: a thin layer over the operations modules."""

import click

from . import __version__


@click.group()
@click.version_option(__version__, prog_name="stereoweigh")
def main() -> None:
    """Commission, service and simulate a stereoweigh box."""


if __name__ == "__main__":
    main()
