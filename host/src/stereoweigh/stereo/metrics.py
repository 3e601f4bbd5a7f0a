"""Disparity accuracy against ground truth, the Middlebury way.

On the evaluated pixels (the official nonocc mask where given, else every
pixel with a finite ground truth): bad-k is the fraction whose error exceeds
k px, a missing estimate counted as an error; MAE is over pixels that have an
estimate; density is the fraction that have one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class DisparityScore:
    bad1: float
    bad2: float
    mae: float
    density: float
    n: int

    def as_dict(self) -> dict:
        return {"bad1_pct": 100 * self.bad1, "bad2_pct": 100 * self.bad2, "mae_px": self.mae,
                "density_pct": 100 * self.density, "n": self.n}


def score(disp: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> DisparityScore:
    evaluate = np.isfinite(gt)
    if mask is not None:
        evaluate &= mask
    have = evaluate & np.isfinite(disp)
    err = np.abs(np.where(have, disp, 0.0) - np.where(evaluate, gt, 0.0))
    n = int(evaluate.sum())
    bad1 = (evaluate & (~have | (err > 1.0))).sum() / n
    bad2 = (evaluate & (~have | (err > 2.0))).sum() / n
    mae = float(err[have].mean()) if have.any() else float("inf")
    return DisparityScore(float(bad1), float(bad2), mae, float(have.sum() / n), n)
