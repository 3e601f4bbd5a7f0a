"""Float32 PFM, Middlebury convention: 'Pf', scale -1 (little endian), rows bottom to top, +inf unknown."""

from __future__ import annotations

import pathlib

import numpy as np


def read_pfm(path: str | pathlib.Path) -> np.ndarray:
    with open(path, "rb") as f:
        magic = f.readline().strip()
        if magic != b"Pf":
            raise ValueError(f"{path}: not a one-channel PFM")
        w, h = (int(v) for v in f.readline().split())
        scale = float(f.readline())
        dtype = "<f4" if scale < 0 else ">f4"
        data = np.frombuffer(f.read(4 * w * h), dtype=dtype)
    if data.size != w * h:
        raise ValueError(f"{path}: truncated PFM")
    return np.flipud(data.reshape(h, w)).astype(np.float32)


def write_pfm(path: str | pathlib.Path, disp: np.ndarray) -> None:
    disp = np.asarray(disp, dtype="<f4")
    h, w = disp.shape
    with open(path, "wb") as f:
        f.write(f"Pf\n{w} {h}\n-1\n".encode())
        f.write(np.flipud(disp).tobytes())
