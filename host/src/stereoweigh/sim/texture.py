"""Band-limited random textures that can be sampled at any real position.

A texture is a sum of random sinusoids (random direction, frequency below
the sampling limit, phase and amplitude), so its value at a real (u, v) is
exact and a camera pixel is rendered by integrating over its footprint
(box supersampling). Both views of a stereo pair sample the same function:
the truth comes from the geometry, never from the images.
"""

from __future__ import annotations

import numpy as np


class Texture:
    def __init__(self, seed: int, n_waves: int = 48, min_period_px: float = 3.0, max_period_px: float = 40.0):
        rng = np.random.default_rng(seed)
        # log-uniform periods: fine and coarse detail together, as on stone
        periods = np.exp(rng.uniform(np.log(min_period_px), np.log(max_period_px), n_waves))
        theta = rng.uniform(0, np.pi, n_waves)
        k = 2 * np.pi / periods
        self.kx = (k * np.cos(theta)).astype(np.float64)
        self.ky = (k * np.sin(theta)).astype(np.float64)
        self.phase = rng.uniform(0, 2 * np.pi, n_waves)
        self.amp = rng.uniform(0.5, 1.0, n_waves) * np.sqrt(periods / max_period_px)

    def __call__(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        acc = np.zeros(np.broadcast(u, v).shape, dtype=np.float64)
        for kx, ky, ph, a in zip(self.kx, self.ky, self.phase, self.amp):
            acc += a * np.sin(kx * u + ky * v + ph)
        return acc / np.sqrt(np.sum(self.amp**2) / 2)


def to_8bit(value: np.ndarray, mean: float = 128.0, contrast: float = 40.0, noise_sigma: float = 0.0,
            rng: np.random.Generator | None = None) -> np.ndarray:
    img = mean + contrast * value
    if noise_sigma > 0:
        rng = rng or np.random.default_rng(0)
        img = img + rng.normal(0, noise_sigma, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)
