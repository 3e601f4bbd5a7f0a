"""Calibration views from a live box: capture over the service port, keep a
pair when the board is found in both images and the view is new (moved or
tilted enough from every view kept so far), until enough are kept."""

from __future__ import annotations

import pathlib

import cv2
import numpy as np

from ..ops.box import download_image
from ..transport.service import ServiceClient, image_kinds
from .boards import Board

MIN_SHIFT = 0.05      # of the image width: a view whose board centre moved less is a repeat ...
MIN_SCALE = 0.08      # ... unless the board's apparent size changed by more than this
MIN_TURN_DEG = 8.0    # ... or it is turned by more than this


def _signature(det, width):
    c = det.corners
    centre = c.mean(0) / width
    v = c[-1] - c[0]
    return centre, det.spacing_px, np.degrees(np.arctan2(v[1], v[0]))


def _is_new(sig, kept):
    for centre, spacing, angle in kept:
        if (np.linalg.norm(sig[0] - centre) < MIN_SHIFT and abs(sig[1] / spacing - 1) < MIN_SCALE
                and abs((sig[2] - angle + 180) % 360 - 180) < MIN_TURN_DEG):
            return False
    return True


def capture_views(c: ServiceClient, board: Board, out: pathlib.Path, want: int, max_captures: int, progress=None):
    """Saves left_NN.png / right_NN.png into out; returns (kept, captures)."""
    out.mkdir(parents=True, exist_ok=True)
    kept, n = [], 0
    while len(kept) < want and n < max_captures:
        n += 1
        c.call("capture", timeout_s=15.0, retries=1)
        imgs = []
        for kind in image_kinds("capture").values():  # left, then right
            png, _ = download_image(c, kind)
            imgs.append(cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_GRAYSCALE))
        dl, dr = board.detect(imgs[0]), board.detect(imgs[1])
        status = "board not in both views"
        if dl is not None and dr is not None:
            sig = _signature(dl, imgs[0].shape[1])
            if _is_new(sig, kept):
                kept.append(sig)
                k = len(kept)
                cv2.imwrite(str(out / f"left_{k:02d}.png"), imgs[0])
                cv2.imwrite(str(out / f"right_{k:02d}.png"), imgs[1])
                status = "kept"
            else:
                status = "a repeat of a kept view: move or tilt the board"
        if progress:
            progress(len(kept), want, n, status)
    return len(kept), n
