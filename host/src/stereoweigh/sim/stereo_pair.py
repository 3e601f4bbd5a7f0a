"""Rectified stereo pairs of a textured surface with a known disparity field.

The surface is parametrised by the left image's coordinates: the left pixel
(x, y) sees texture point (x, y) and the right camera sees that point at
x - d(x, y). For a disparity field with |dd/dx| < 1 the map x -> x - d is
monotonic, so each right pixel's texture point is found by inverting it on
its row; no occlusions, and the ground truth is d at the left pixel centres.
Pixels integrate over their footprint (ss x ss box supersampling).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .texture import Texture, to_8bit

DisparityField = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _invert_rows(disparity: DisparityField, width: int, ys: np.ndarray, u: np.ndarray) -> np.ndarray:
    """For each row y and right position u, the left position x with x - d(x, y) = u."""
    xf = np.linspace(-8.0, width + 8.0, (width + 16) * 8 + 1)
    out = np.empty((ys.size, u.size))
    for i, y in enumerate(ys):
        ur = xf - disparity(xf, np.full_like(xf, y))
        out[i] = np.interp(u, ur, xf)
    return out


def render_pair(width: int, height: int, disparity: DisparityField, seed: int = 1, ss: int = 3,
                noise_sigma: float = 1.0, gain_right: float = 1.0, contrast: float = 40.0,
                n_waves: int = 32, max_period_px: float = 40.0):
    """Returns (left, right, gt) as uint8, uint8, float32 arrays."""
    tex = Texture(seed, n_waves=n_waves, max_period_px=max_period_px)
    rng = np.random.default_rng(seed + 1000)
    offs = (np.arange(ss) + 0.5) / ss - 0.5
    xs = np.arange(width, dtype=np.float64)
    left = np.zeros((height, width))
    right = np.zeros((height, width))
    for oy in offs:
        ys = np.arange(height, dtype=np.float64) + oy
        vv = np.broadcast_to(ys[:, None], (height, width))
        for ox in offs:
            u = xs + ox
            left += tex(np.broadcast_to(u[None, :], (height, width)), vv)
            right += tex(_invert_rows(disparity, width, ys, u), vv)
    left /= ss * ss
    right /= ss * ss
    gy, gx = np.mgrid[0:height, 0:width].astype(np.float64)
    gt = np.broadcast_to(disparity(gx, gy), (height, width)).astype(np.float32)
    left8 = to_8bit(left, contrast=contrast, noise_sigma=noise_sigma, rng=rng)
    right8 = to_8bit(right, contrast=contrast * gain_right, noise_sigma=noise_sigma, rng=rng)
    return left8, right8, gt


def plane(d0: float, gx: float = 0.0, gy: float = 0.0, x0: float = 0.0, y0: float = 0.0) -> DisparityField:
    return lambda x, y: d0 + gx * (x - x0) + gy * (y - y0)


def terrain(width: int, height: int, d_min: float, d_max: float, seed: int = 7) -> DisparityField:
    """A smooth heap-and-valley disparity field spanning [d_min, d_max] (keep |dd/dx| < 1)."""
    rng = np.random.default_rng(seed)
    n = 6
    cx = rng.uniform(0, width, n)
    cy = rng.uniform(0, height, n)
    sig = rng.uniform(0.12, 0.3, n) * min(width, height)
    amp = rng.uniform(0.3, 1.0, n)

    def raw(x, y):
        acc = 0.0 * x
        for i in range(n):
            acc = acc + amp[i] * np.exp(-((x - cx[i]) ** 2 + (y - cy[i]) ** 2) / (2 * sig[i] ** 2))
        return acc

    gy, gx = np.mgrid[0:height:8, 0:width:8].astype(np.float64)
    r = raw(gx, gy)
    lo, hi = float(r.min()), float(r.max())
    span = d_max - d_min
    return lambda x, y: d_min + span * (raw(x, y) - lo) / (hi - lo)
