"""What is never published as valid: a pile half in the unmeasured band, a
tare from another scene, a load with a strip of false matches; and the
appliance's Modbus registers when it happens.

The band scene (stereoweigh.sim.random_scene.band_scene) is drawn from a
seed picked at run time: an ideal rig looking straight down, so the
measurable part of the pile follows from the geometry alone and is in
truth.json as volume_measurable_m3 (the generator's own geometry, not the
firmware's mask).
"""

import json
import os
import secrets
import shutil
import subprocess

import cv2
import numpy as np
import pytest

from conftest import ROOT
from stereoweigh import modbus_map as mm
from stereoweigh.sim import catalog, random_scene
from stereoweigh.sim.once import made_once
from stereoweigh.transport.modbus import ModbusBox
from test_appliance import Daemon, wait_for

SCENES = ROOT / "build" / "scenes"
OUT = ROOT / "build" / "random-scenes"


def measure(daemon, scene, *extra):
    p = subprocess.run([str(daemon), "measure", str(scene), "--json", *extra], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


@pytest.fixture(scope="module")
def band_scene():
    seed = int(os.environ.get("SW_BAND_SEED", secrets.randbelow(2**31)))
    print(f"\nband scene seed: SW_BAND_SEED={seed}")
    return made_once(OUT / f"band-{seed}", lambda d: random_scene.generate_band(seed, d))


def test_a_pile_half_in_the_band_is_flagged_and_its_measurable_part_measured(daemon, band_scene):
    m = measure(daemon, band_scene)
    t = json.loads((band_scene / "truth.json").read_text())
    print(f"\nband: volume {m['volume_m3']:.5f} m3, measurable part {t['volume_measurable_m3']:.5f}, "
          f"whole {t['volume_m3']:.5f}; validity {m['validity']:.3f}")
    assert not m["valid"]
    assert "unmeasured_contact" in m["inconsistent"]
    assert m["validity"] < 0.99
    assert t["volume_measurable_m3"] < 0.8 * t["volume_m3"]  # the scene is what it says
    assert m["volume_m3"] == pytest.approx(t["volume_measurable_m3"], rel=0.03)
    assert m["uncertainty_m3"]["unmeasured_edge"] > 0


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    src = catalog.ensure(SCENES, "lab-3l")
    other = catalog.ensure(SCENES, "lab-8l")
    return src, other


def test_a_tare_from_another_scene_is_flagged(daemon, lab, tmp_path):
    src, other = lab
    d = tmp_path / "s"
    shutil.copytree(src, d)
    for f in (d / "tare").glob("stored_disparity.*"):
        f.unlink()
    for side in ("left", "right"):
        shutil.copy(other / "tare" / f"{side}.png", d / "tare" / f"{side}.png")
    good = measure(daemon, src)
    assert good["valid"], good["inconsistent"]
    bad = measure(daemon, d)
    assert not bad["valid"]
    assert set(bad["inconsistent"]) & {"floor_offset", "no_empty_floor", "below_reference"}, bad["inconsistent"]


def false_match_strip(scene):
    """Independent noise pasted into a strip of each load image: nothing there matches."""
    rng = np.random.default_rng(1)
    for side in ("left", "right"):
        p = scene / "load" / f"{side}.png"
        img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        h, w = img.shape
        img[:, w // 2 + 60: w // 2 + 110] = rng.integers(0, 255, (h, 50), dtype=np.uint8)
        cv2.imwrite(str(p), img)


def test_a_strip_of_false_matches_is_flagged(daemon, lab, tmp_path):
    src, _ = lab
    d = tmp_path / "s"
    shutil.copytree(src, d)
    false_match_strip(d)
    bad = measure(daemon, d)
    assert not bad["valid"], bad
    assert set(bad["inconsistent"]) & {"below_reference", "prism_disagrees", "noisy"}, bad["inconsistent"]


def test_the_appliance_clears_valid_and_says_why_over_modbus(daemon, lab, tmp_path):
    src, other = lab
    d = tmp_path / "s"
    shutil.copytree(src, d)
    extra = {"tare": {"left": str(other / "tare" / "left.png"), "right": str(other / "tare" / "right.png")}}
    dm = Daemon([str(daemon)], d, tmp_path, extra=extra)
    try:
        with ModbusBox("127.0.0.1", dm.port) as box:
            v = wait_for(box, lambda v: v["seq"] >= 1)
        assert not v["status"] & (1 << mm.STATUS_BITS["valid"])
        assert v["status"] & (1 << mm.STATUS_BITS["inconsistent"])
        assert v["fault_code"] == next(c for c, n in mm.FAULTS.items() if n == "inconsistent")
        assert v["inconsistency"] != 0 and v["count_inconsistent"] >= 1
        assert v["volume_u_m3"] > 0
    finally:
        assert dm.stop() == 0
