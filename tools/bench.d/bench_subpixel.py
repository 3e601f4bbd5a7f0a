"""tools/bench subpixel: the sub-pixel bias ("pixel locking") on planes of exactly known disparity.

Textured fronto-parallel planes rendered at d0 + f for fractional offsets f,
and one slanted plane; mean signed error and RMS over the pixels seen by
both cameras, for the cost-curve fits alone (parabola, symmetric V), for
the full matcher (V fit + photometric refinement), and for OpenCV SGBM 3WAY.
Writes the curve to docs/img/subpixel.png.
"""

from __future__ import annotations

import argparse
import json

import cv2
import numpy as np

from common import OUT, ROOT, run_ours, run_opencv
from stereoweigh.sim.stereo_pair import plane, render_pair
from stereoweigh.stereo.pfm import read_pfm

W, H, D0 = 640, 360, 30.0
OFFSETS = [0.0, 0.1, 0.25, 0.33, 0.5, 0.67, 0.9]
METHODS = {
    "parabola (no refinement)": ["--fit", "parabola", "--no-refine"],
    "symmetric V (no refinement)": ["--fit", "v", "--no-refine"],
    "stereoweigh (V + photometric refinement)": [],
}


def errors(disp, gt):
    h, w = gt.shape
    valid = np.isfinite(disp) & ((np.arange(w)[None, :] - gt) >= 0)
    valid[:, : int(gt.max()) + 8] = False  # left strip the right camera does not see
    valid[:4], valid[-4:], valid[:, -4:] = False, False, False
    e = (disp - gt)[valid]
    return float(e.mean()), float(np.sqrt((e**2).mean())), float(valid.mean())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    d = OUT / "subpixel"
    d.mkdir(parents=True, exist_ok=True)
    curves = {m: [] for m in [*METHODS, "OpenCV SGBM 3WAY"]}
    cases = [(f"plane {D0 + f:.2f}", plane(D0 + f)) for f in OFFSETS]
    cases.append(("slanted 20..44", plane(20.0, gx=24.0 / W)))
    table = []
    for name, field in cases:
        left, right, gt = render_pair(W, H, field, seed=11, noise_sigma=1.0, gain_right=1.03)
        cv2.imwrite(str(d / "l.png"), left)
        cv2.imwrite(str(d / "r.png"), right)
        for m, extra in METHODS.items():
            run_ours(d / "l.png", d / "r.png", d / "o.pfm", 63, 2, 1, extra)
            mean, rms, dens = errors(read_pfm(d / "o.pfm"), gt)
            table.append((name, m, mean, rms, dens))
        run_opencv(d / "l.png", d / "r.png", d / "cv.pfm", "3WAY", 64, 2, 1)
        mean, rms, dens = errors(read_pfm(d / "cv.pfm"), gt)
        table.append((name, "OpenCV SGBM 3WAY", mean, rms, dens))
    print("| surface | method | mean signed error px | RMS px | density |")
    print("|---|---|---|---|---|")
    for name, m, mean, rms, dens in table:
        print(f"| {name} | {m} | {mean:+.4f} | {rms:.4f} | {dens:.3f} |")
    worst = {}
    for name, m, mean, rms, dens in table:
        if name.startswith("plane"):
            worst[m] = max(worst.get(m, 0.0), abs(mean))
            curves[m].append(mean)
    print("\nworst |mean signed error| over the offsets: " + ", ".join(f"{m}: {v:.4f} px" for m, v in worst.items()))
    (OUT / "subpixel.json").write_text(json.dumps(table, indent=1))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    for m, ys in curves.items():
        ax.plot(OFFSETS, ys, marker="o", label=m)
    ax.axhspan(-0.03, 0.03, color="green", alpha=0.12, label="target +-0.03 px")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("fractional part of the true disparity (px)")
    ax.set_ylabel("mean signed error (px)")
    ax.set_title("Pixel locking on textured planes at 30 + f px")
    ax.legend(fontsize=7)
    fig.tight_layout()
    img = ROOT / "docs" / "img"
    img.mkdir(parents=True, exist_ok=True)
    fig.savefig(img / "subpixel.png")
    print(f"curve: {img / 'subpixel.png'}")


if __name__ == "__main__":
    main()
