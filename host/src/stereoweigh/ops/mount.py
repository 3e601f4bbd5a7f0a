"""The mounting calculator: camera height, baseline and lens for a hopper,
from the error budget of docs/volume.md.

Depth from disparity Z = f B / d, so a disparity error dd gives a depth
error dZ = Z^2 dd / (f B). The volume is an integral of heights over the
footprint; what does not average out over the footprint is the floor's
common offset (sub-pixel bias, ~0.01 px after refinement: docs/disparity.md,
figure "subpixel") plus calibration scale errors, and the random part falls
with the number of pixels the footprint covers. Per-pixel noise ~0.05 px
(slanted-plane RMS, docs/disparity.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# IMX296 global-shutter sensor: 1456 x 1088 px, 3.45 um pixels (Sony datasheet).
SENSOR_W, SENSOR_H, PIXEL_M = 1456, 1088, 3.45e-6
LENSES_MM = (2.8, 3.6, 4.0, 6.0, 8.0, 12.0, 16.0)      # common M12 / CS focal lengths
BIAS_PX, NOISE_PX = 0.01, 0.05
MIN_DISPARITY_FRACTION = 1 / 8  # the near material should not exceed ~1/8 of the width in disparity (matching range)


@dataclass
class Mount:
    height_m: float
    baseline_m: float
    lens_mm: float
    f_px: float
    footprint_px: float
    volume_error_pct: float
    depth_resolution_mm: float
    notes: list


def volume_error(height_m, baseline_m, f_px, fill_height_m, area_m2, baseline_err_pct=0.05, focal_err_pct=0.05):
    """(expected |volume error| %, depth noise per pixel mm) for a load of mean height fill_height_m over
    area_m2, with the terms of docs/volume.md's error budget added in quadrature: disparity bias over the
    footprint, disparity noise averaged over its pixels, baseline (x3) and focal length (x1) errors of the
    calibration (0.05 % each: what the synthetic calibration tests recover, docs/calibration.md)."""
    fb = f_px * baseline_m
    dz_bias = height_m ** 2 * BIAS_PX / fb
    n_px = area_m2 / (height_m / f_px) ** 2
    dz_noise = height_m ** 2 * NOISE_PX / fb / math.sqrt(max(n_px, 1))
    terms = (dz_bias / fill_height_m, dz_noise / fill_height_m, 3 * baseline_err_pct / 100, focal_err_pct / 100)
    return 100 * math.sqrt(sum(t * t for t in terms)), 1000 * height_m ** 2 * NOISE_PX / fb


def recommend(hopper_w_m: float, hopper_l_m: float, fill_height_m: float, accuracy_pct: float) -> list[Mount]:
    """Mounts that see the whole hopper (10 % margin) and meet the accuracy, best first."""
    out = []
    for lens in LENSES_MM:
        f_px = lens / 1000 / PIXEL_M
        # height so the hopper fills the view with 10 % margin
        h = max(1.1 * hopper_w_m * f_px / SENSOR_W, 1.1 * hopper_l_m * f_px / SENSOR_H)
        for b in (0.06, 0.08, 0.10, 0.12, 0.15, 0.20):
            d_near = f_px * b / max(h - fill_height_m * 2, 0.1)
            notes = []
            if d_near > MIN_DISPARITY_FRACTION * SENSOR_W * 2:
                continue  # too close for the matcher's range
            if b > 0.6 * h:
                continue
            err, res = volume_error(h, b, f_px, fill_height_m, hopper_w_m * hopper_l_m)
            if err <= accuracy_pct:
                out.append(Mount(h, b, lens, f_px, hopper_w_m * hopper_l_m / (h / f_px) ** 2, err, res, notes))
    return sorted(out, key=lambda m: (m.height_m, m.baseline_m))
