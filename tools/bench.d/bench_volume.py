"""tools/bench volume: the volume's acceptance run on random scenes.

Draws N seeds at run time (printed; --seeds replays a list), renders each
installation (stereoweigh.sim.random_scene: every sensor size, rigs of
0.8-3 m, piles and hoppers) into build/bench/random, measures it with
stereoweighd, and beside it with a plain OpenCV pipeline as the peer
(cv2.stereoRectify, StereoSGBM 3WAY with a 5x5 block, depth difference to
the tare per pixel, region where it exceeds 3 robust sigmas of the empty
floor, the same frustum integral). Prints per scene and the acceptance
figures (docs/volume.md): median and worst |volume error| of the results published
as valid, how many errors the reported U (k = 2) covers, camera height.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import secrets
import statistics
import subprocess

import cv2
import numpy as np

from common import DAEMON, OUT
from stereoweigh.sim import random_scene

DIR = OUT / "random"


def render(seed):
    d = DIR / f"seed-{seed}"
    if not (d / "truth.json").exists():
        random_scene.generate_random(seed, d)
    return d


def ours(d):
    p = subprocess.run([str(DAEMON), "measure", str(d), "--json"], capture_output=True, text=True)
    return json.loads(p.stdout) if p.returncode == 0 else {"error": p.stderr.strip(), "code": p.returncode}


def opencv_volume(d):
    """The peer: what a plain OpenCV script does with the same scene."""
    fs = cv2.FileStorage(str(d / "calib.yml"), cv2.FILE_STORAGE_READ)
    K1, D1, K2, D2, R, T = (fs.getNode(k).mat() for k in ("K1", "D1", "K2", "D2", "R", "T"))
    size = (int(fs.getNode("image_width").real()), int(fs.getNode("image_height").real()))
    R1, R2, P1, P2, Q, _, _ = cv2.stereoRectify(K1, D1, K2, D2, size, R, T, alpha=0)
    maps = [cv2.initUndistortRectifyMap(K, D, Rr, P, size, cv2.CV_32FC1) for K, D, Rr, P in ((K1, D1, R1, P1), (K2, D2, R2, P2))]
    f, B = P1[0, 0], abs(P2[0, 3] / P2[0, 0])
    zmin, zmax = 0.4, 10.0
    lo = int(f * B / zmax)
    n = int(np.ceil((f * B / zmin - lo) / 16)) * 16
    n = min(n, (size[0] // 2) // 16 * 16)
    sgbm = cv2.StereoSGBM_create(minDisparity=lo, numDisparities=n, blockSize=5, P1=8 * 25, P2=32 * 25,
                                 uniquenessRatio=5, speckleWindowSize=100, speckleRange=2, mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY)

    def depth(part):
        imgs = [cv2.remap(cv2.imread(str(d / part / f"{s}.png"), cv2.IMREAD_GRAYSCALE), m[0], m[1], cv2.INTER_LINEAR)
                for s, m in zip(("left", "right"), maps)]
        disp = sgbm.compute(imgs[0], imgs[1]).astype(np.float32) / 16
        return np.where(disp > lo, f * B / np.maximum(disp, 1e-3), np.nan)

    zt, zl = depth("tare"), depth("load")
    zt = np.where(np.isnan(zt), np.nanmedian(zt), zt)
    diff = zt - zl
    empty = diff[np.isfinite(diff)]
    sigma = 1.4826 * np.median(np.abs(empty - np.median(empty)))
    region = np.isfinite(diff) & (diff > 3 * sigma)
    v = ((zt ** 3 - zl ** 3) / (3 * f * f))[region].sum()
    return float(v)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--seeds", type=int, nargs="*")
    ap.add_argument("--quick", action="store_true", help="6 scenes")
    a = ap.parse_args()
    seeds = a.seeds or [secrets.randbelow(2**31) for _ in range(6 if a.quick else a.n)]
    print(f"seeds: --seeds {' '.join(map(str, seeds))}", flush=True)
    with cf.ProcessPoolExecutor(2) as ex:
        dirs = list(ex.map(render, seeds))
    rows, errs, covered, heights, peer = [], [], 0, [], []
    print("\n| seed | rig | kind | valid | error % | U % | camera height % | OpenCV error % |\n|---|---|---|---|---|---|---|---|")
    for seed, d in zip(seeds, dirs):
        t = json.loads((d / "truth.json").read_text())
        r = t["spec"]["rig"]
        m = ours(d)
        pv = opencv_volume(d)
        pe = 100 * (pv / t["volume_m3"] - 1)
        rig = f"{r['width']}x{r['height']} {r['height_m']:.2f} m B {r['baseline_m']:.3f}"
        if "error" in m:
            print(f"| {seed} | {rig} | {t['kind']} | refused ({m['code']}) | | | | {pe:+.2f} |")
            continue
        e = 100 * (m["volume_m3"] / t["volume_m3"] - 1)
        u = 100 * m["volume_u_m3"] / t["volume_m3"]
        hc = 100 * (m["camera_height_m"] / t["camera_height_m"] - 1)
        heights.append(abs(hc))
        valid = "yes" if m["valid"] else "no: " + ", ".join(m["inconsistent"])
        print(f"| {seed} | {rig} | {t['kind']} | {valid} | {e:+.2f} | {u:.2f} | {hc:+.2f} | {pe:+.2f} |", flush=True)
        if m["valid"]:
            errs.append(abs(e))
            covered += abs(m["volume_m3"] - t["volume_m3"]) <= m["volume_u_m3"]
            peer.append(abs(pe))
    print(f"\n{len(errs)} of {len(seeds)} published as valid")
    if errs:
        print(f"volume |error| of the valid: median {statistics.median(errs):.2f} %, worst {max(errs):.2f} % "
              f"(targets 0.3 %, 1.0 %); OpenCV SGBM on the same scenes: median {statistics.median(peer):.2f} %, "
              f"worst {max(peer):.2f} %")
        print(f"|error| <= U (k = 2): {covered} of {len(errs)} (target 38 of 40)")
    if heights:
        print(f"camera height |error|: worst {max(heights):.2f} % (target 0.5 %)")


if __name__ == "__main__":
    main()
