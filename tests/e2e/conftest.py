"""Fixtures for end-to-end tests that run the real firmware binaries."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"


def _binary(build: pathlib.Path) -> pathlib.Path:
    return build / "firmware" / "app" / "stereoweighd"


@pytest.fixture(scope="session")
def build_dir() -> pathlib.Path:
    d = pathlib.Path(os.environ.get("SW_BUILD_DIR", ROOT / "build" / "host"))
    if not _binary(d).exists():
        if os.environ.get("SW_REQUIRE_BUILD"):
            pytest.fail(f"no stereoweighd in {d}: build the host preset first")
        pytest.skip(f"no stereoweighd in {d} (run tools/test, or set SW_BUILD_DIR)")
    return d


@pytest.fixture(scope="session")
def daemon(build_dir: pathlib.Path) -> pathlib.Path:
    return _binary(build_dir)


@pytest.fixture(scope="session")
def aarch64_cmd() -> list[str]:
    """The box's build of stereoweighd (aarch64, Debian 13's libraries) as a command run under qemu (the box's
    NEON path), its libraries taken from the Debian 13 root it was built in (SW_BOX_SYSROOT, tools/trixie)."""
    d = pathlib.Path(os.environ.get("SW_AARCH64_BUILD_DIR", ROOT / "build" / "box"))
    qemu = shutil.which("qemu-aarch64")
    sysroot = os.environ.get("SW_BOX_SYSROOT", "")
    if not _binary(d).exists() or not qemu or not pathlib.Path(sysroot, "usr").is_dir():
        if os.environ.get("SW_REQUIRE_BUILD"):
            pytest.fail(f"no aarch64 stereoweighd in {d}, no qemu-aarch64 or no Debian 13 root '{sysroot}'")
        pytest.skip("no box build, qemu-aarch64 or Debian 13 root (SW_BOX_SYSROOT)")
    return [qemu, "-L", sysroot, "-cpu", "cortex-a76", str(_binary(d))]
