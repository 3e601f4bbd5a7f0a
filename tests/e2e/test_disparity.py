"""stereoweighd disparity against ground truth it did not produce.

Middlebury pairs with their published ground truth and masks, and planes
rendered by stereoweigh.sim with exactly known disparity. The x86-64 binary
and the aarch64 binary (under qemu-aarch64, the box's NEON path) must both
meet the accuracy targets (docs/disparity.md) and agree bit for bit.
"""

import json
import math
import subprocess

import cv2
import numpy as np
import pytest

from conftest import DATA
from stereoweigh.sim.stereo_pair import plane, render_pair
from stereoweigh.stereo.metrics import score
from stereoweigh.stereo.pfm import read_pfm

# bad-2 on non-occluded pixels, missing counted as bad: the accuracy targets (docs/disparity.md)
TARGETS = {"cones": 4.5, "teddy": 7.5, "tsukuba": 4.0, "venus": 2.0}
MIN_DENSITY = 95.0


def run(cmd, left, right, out, max_disp, *extra):
    p = subprocess.run([*cmd, "disparity", str(left), str(right), str(out), "--max-disp", str(max_disp),
                        "--threads", "2", *extra], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


def middlebury_range(scene):
    nd = json.loads((DATA / "middlebury" / scene / "meta.json").read_text())["ndisp"]
    return int(math.ceil(nd / 16) * 16) - 1


@pytest.fixture(params=["x86_64", "aarch64"])
def matcher(request, daemon):
    if request.param == "x86_64":
        return [str(daemon)]
    return request.getfixturevalue("aarch64_cmd")


@pytest.mark.parametrize("scene", sorted(TARGETS))
def test_middlebury_accuracy(matcher, scene, tmp_path):
    d = DATA / "middlebury" / scene
    out = tmp_path / "d.pfm"
    run(matcher, d / "left.png", d / "right.png", out, middlebury_range(scene))
    mask = cv2.imread(str(d / "nonocc.png"), cv2.IMREAD_GRAYSCALE) == 255
    s = score(read_pfm(out), read_pfm(d / "gt.pfm"), mask)
    assert 100 * s.bad2 <= TARGETS[scene], s.as_dict()
    assert 100 * s.density >= MIN_DENSITY, s.as_dict()


@pytest.mark.parametrize("scene", ["cones", "venus"])
def test_aarch64_output_is_bit_identical_to_x86_64(daemon, aarch64_cmd, scene, tmp_path):
    d = DATA / "middlebury" / scene
    run([str(daemon)], d / "left.png", d / "right.png", tmp_path / "x86.pfm", middlebury_range(scene))
    run(aarch64_cmd, d / "left.png", d / "right.png", tmp_path / "arm.pfm", middlebury_range(scene))
    assert (tmp_path / "x86.pfm").read_bytes() == (tmp_path / "arm.pfm").read_bytes()


def _plane_errors(daemon, tmp_path, field, w=400, h=240, *extra):
    left, right, gt = render_pair(w, h, field, seed=21, noise_sigma=1.0, gain_right=1.03)
    cv2.imwrite(str(tmp_path / "l.png"), left)
    cv2.imwrite(str(tmp_path / "r.png"), right)
    run([str(daemon)], tmp_path / "l.png", tmp_path / "r.png", tmp_path / "d.pfm", 63, *extra)
    disp = read_pfm(tmp_path / "d.pfm")
    valid = np.isfinite(disp)
    valid[:, : int(gt.max()) + 8] = False  # the strip the right camera does not see
    valid[:4], valid[-4:], valid[:, -4:] = False, False, False
    assert valid.mean() > 0.8
    return (disp - gt)[valid]


@pytest.mark.parametrize("frac", [0.1, 0.25, 0.33, 0.5, 0.67, 0.9])
def test_no_pixel_locking_on_fractional_planes(daemon, tmp_path, frac):
    e = _plane_errors(daemon, tmp_path, plane(30.0 + frac))
    assert abs(e.mean()) <= 0.03, f"mean signed error {e.mean():+.4f} px at offset {frac}"


def test_slanted_plane_rms(daemon, tmp_path):
    e = _plane_errors(daemon, tmp_path, plane(20.0, gx=24.0 / 400))
    assert np.sqrt((e**2).mean()) < 0.2


@pytest.mark.parametrize("levels", ["2", "3"])
def test_a_plane_at_the_top_of_the_range_is_found(daemon, tmp_path, levels):
    # The coarsest level searches max_disp / 2^l rounded down (62.6 at 1/2
    # is 31.3, at 1/4 15.65, past its last disparity, 15): the finer levels'
    # windows must still reach the plane.
    e = _plane_errors(daemon, tmp_path, plane(62.6), 480, 240, "--levels", levels)
    assert (np.abs(e) < 0.5).mean() > 0.99, f"{(np.abs(e) >= 0.5).mean():.3%} off by 0.5 px or more"


@pytest.mark.parametrize("case,code", [("missing", 10), ("sizes", 12), ("range", 13)])
def test_bad_input_gets_a_specific_exit_code_and_no_output(daemon, tmp_path, case, code):
    c, t = DATA / "middlebury" / "cones", DATA / "middlebury" / "tsukuba"
    out = tmp_path / "d.pfm"
    args = {"missing": [tmp_path / "nope.png", c / "right.png", 63],
            "sizes": [c / "left.png", t / "right.png", 63],
            "range": [c / "left.png", c / "right.png", 63, "--min-disp", "100"]}[case]
    p = subprocess.run([str(daemon), "disparity", str(args[0]), str(args[1]), str(out), "--max-disp", str(args[2]),
                        *map(str, args[3:])], capture_output=True, text=True)
    assert p.returncode == code, p.stderr
    assert p.stderr.startswith("stereoweighd disparity: ")
    assert not out.exists()
