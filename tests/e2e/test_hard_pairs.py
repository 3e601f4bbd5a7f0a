"""The hard rendered pairs (stereoweigh.sim.hard_pairs) and the matcher's border band on them.

Seeds are drawn at run time and printed. The generator's truth is checked
against its own images (the right view warped by the truth onto the left
must reproduce it where the right camera sees the point), so that the
bench's figures on these pairs rest on a truth that holds; then the band
along the left border, where every disparity of the range would put the
match outside the right image, must stay without a disparity.
"""

import secrets
import subprocess

import cv2
import numpy as np
import pytest

from stereoweigh.sim.hard_pairs import KINDS, hard_pair, render_layers, scene_layers
from stereoweigh.stereo.pfm import read_pfm

SEED = secrets.randbelow(2**31)
SIZE = (320, 240)


@pytest.fixture(scope="module", params=["rods", "cloth", "dark_fill"])
def pair(request):
    print(f"\nhard pair {request.param} seed {SEED}")
    return hard_pair(request.param, SEED, size=SIZE, ss=1)


@pytest.mark.parametrize("kind", KINDS)
def test_the_truth_warps_the_right_view_onto_the_left(kind):
    layers, _, _ = scene_layers(kind, SEED, SIZE)
    left, right, gt, occluded = render_layers(layers, *SIZE, ss=1)  # radiance: no noise, fog or highlight
    h, w = gt.shape
    gy, gx = np.mgrid[0:h, 0:w].astype(np.float32)
    seen = ~occluded
    seen[:, :4], seen[:, -4:] = False, False

    def misfit(shift):
        warped = cv2.remap(right.astype(np.float32), gx - gt - shift, gy, cv2.INTER_LINEAR)
        return np.median(np.abs(warped - left.astype(np.float32))[seen])

    # bilinear interpolation of texture with periods of 3 px and more: a few
    # per cent of the contrast; a truth half a pixel off: several times that
    assert misfit(0.0) < 0.3 * misfit(0.5), (kind, SEED, misfit(0.0), misfit(0.5))
    assert 0.0 <= occluded.mean() < 0.3


def test_no_disparity_where_every_match_would_leave_the_right_image(daemon, pair, tmp_path):
    lo = 12  # x < lo: x - d < 0 for every d in [lo, max]
    cv2.imwrite(str(tmp_path / "l.png"), pair.left)
    cv2.imwrite(str(tmp_path / "r.png"), pair.right)
    p = subprocess.run([str(daemon), "disparity", str(tmp_path / "l.png"), str(tmp_path / "r.png"), str(tmp_path / "d.pfm"),
                        "--min-disp", str(lo), "--max-disp", str(pair.ndisp - 1), "--threads", "2"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    d = read_pfm(tmp_path / "d.pfm")
    assert not np.isfinite(d[:, :lo]).any()
    assert np.isfinite(d[:, lo + pair.ndisp:]).mean() > 0.5  # and the rest is matched


def _match(cmd, pair, tmp_path, *extra):
    cv2.imwrite(str(tmp_path / "l.png"), pair.left)
    cv2.imwrite(str(tmp_path / "r.png"), pair.right)
    out = tmp_path / f"d{len(extra)}.pfm"
    p = subprocess.run([*cmd, "disparity", str(tmp_path / "l.png"), str(tmp_path / "r.png"), str(out),
                        "--max-disp", str(pair.ndisp - 1), "--threads", "2", *extra], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return out


@pytest.fixture(scope="module")
def rods():
    print(f"\nrods seed {SEED}")
    return hard_pair("rods", SEED, size=(480, 360), ss=1)


def test_recovery_loses_no_rod_and_leaves_the_background(daemon, rods, tmp_path):
    # What it gains depends on the draw: it searches the disparities common
    # around a suspect, so a rod the pyramid lost along its whole length
    # stays lost (draws at 480x360: 100 -> 96 %, 99 -> 81 %, 97 -> 22 %,
    # 67 -> 39 % of the rods' pixels wrong; tools/bench disparity prints the
    # gains on the hard pairs).
    seen = ~rods.occluded
    rod = seen & (rods.gt > rods.gt[seen].min() + 20)  # the rods are 20 px or more nearer than the background
    background = seen & ~rod

    def bad(d, where):
        return (~np.isfinite(d) | (np.abs(np.nan_to_num(d, posinf=1e9) - rods.gt) > 2))[where].mean()

    plain = read_pfm(_match([str(daemon)], rods, tmp_path))
    found = read_pfm(_match([str(daemon)], rods, tmp_path, "--recover"))
    print(f"rods bad-2 {bad(plain, rod):.3f} -> {bad(found, rod):.3f}, background {bad(plain, background):.4f} -> "
          f"{bad(found, background):.4f}")
    assert bad(found, rod) <= bad(plain, rod) + 0.002
    assert bad(found, seen) <= bad(plain, seen) + 0.001  # the map as a whole never loses
    # a recovered rod may come back up to a pixel wider, at the background's
    # cost along its outline (0.37 -> 0.62 % of the background on a draw
    # whose rods went from 73 to 22 % wrong)
    assert bad(found, background) <= bad(plain, background) + 0.005


def test_recovery_gives_the_same_bits_on_aarch64(daemon, aarch64_cmd, rods, tmp_path):
    x86 = _match([str(daemon)], rods, tmp_path, "--recover").read_bytes()
    arm = _match(aarch64_cmd, rods, tmp_path, "--recover").read_bytes()
    assert x86 == arm
