"""Fixtures for end-to-end tests that run the real firmware binaries."""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def build_dir() -> pathlib.Path:
    d = pathlib.Path(os.environ.get("SW_BUILD_DIR", ROOT / "build" / "host"))
    if not (d / "firmware" / "app" / "stereoweighd").exists():
        if os.environ.get("SW_REQUIRE_BUILD"):
            pytest.fail(f"no stereoweighd in {d}: build the host preset first")
        pytest.skip(f"no stereoweighd in {d} (run tools/test, or set SW_BUILD_DIR)")
    return d


@pytest.fixture(scope="session")
def daemon(build_dir: pathlib.Path) -> pathlib.Path:
    return build_dir / "firmware" / "app" / "stereoweighd"
