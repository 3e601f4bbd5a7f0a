"""Calibration boards from a spec string, their object points and detection.

  chessboard:COLSxROWS:SQUARE_M                 (inner corners, e.g. chessboard:9x6:0.025)
  charuco:COLSxROWS:SQUARE_M:MARKER_M:DICT      (squares, e.g. charuco:11x8:0.03:0.022:DICT_5X5_100)
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import ExitCode, StereoweighError


class BoardError(StereoweighError, ValueError):
    """A board spec that cannot be parsed."""

    default_exit = ExitCode.USAGE


@dataclass
class Detection:
    ids: np.ndarray         # (n,) indices into the board's object points
    corners: np.ndarray     # (n, 2) float32 pixel positions, sub-pixel
    spacing_px: float       # median distance between neighbouring corners


@dataclass
class Board:
    kind: str
    cols: int
    rows: int
    square_m: float
    marker_m: float = 0.0
    dictionary: str = ""

    @classmethod
    def parse(cls, spec: str) -> "Board":
        m = re.fullmatch(r"chessboard:(\d+)x(\d+):([0-9.eE+-]+)", spec)
        if m:
            b = cls("chessboard", int(m[1]), int(m[2]), float(m[3]))
        else:
            m = re.fullmatch(r"charuco:(\d+)x(\d+):([0-9.eE+-]+):([0-9.eE+-]+):(DICT_\w+)", spec)
            if not m:
                raise BoardError(f"board {spec!r}: expected chessboard:COLSxROWS:SQUARE_M or "
                                 "charuco:COLSxROWS:SQUARE_M:MARKER_M:DICT")
            if not hasattr(cv2.aruco, m[5]):
                raise BoardError(f"board {spec!r}: unknown ArUco dictionary {m[5]}")
            b = cls("charuco", int(m[1]), int(m[2]), float(m[3]), float(m[4]), m[5])
            if not 0 < b.marker_m < b.square_m:
                raise BoardError(f"board {spec!r}: the marker must be smaller than the square")
        if b.cols < 3 or b.rows < 3 or b.square_m <= 0:
            raise BoardError(f"board {spec!r}: at least 3x3 and a positive square size")
        return b

    @property
    def spec(self) -> str:
        if self.kind == "chessboard":
            return f"chessboard:{self.cols}x{self.rows}:{self.square_m:g}"
        return f"charuco:{self.cols}x{self.rows}:{self.square_m:g}:{self.marker_m:g}:{self.dictionary}"

    def charuco(self):
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        return cv2.aruco.CharucoBoard((self.cols, self.rows), self.square_m, self.marker_m, d)

    def object_points(self) -> np.ndarray:
        """(n, 3) float32, metres, z = 0; index = corner id."""
        if self.kind == "charuco":
            return self.charuco().getChessboardCorners().astype(np.float32)
        g = np.zeros((self.cols * self.rows, 3), np.float32)
        g[:, :2] = np.mgrid[0:self.cols, 0:self.rows].T.reshape(-1, 2) * self.square_m
        return g

    def grid_shape(self) -> tuple[int, int]:
        """(cols, rows) of the corner grid."""
        return (self.cols, self.rows) if self.kind == "chessboard" else (self.cols - 1, self.rows - 1)

    # -- detection ------------------------------------------------------------
    def detect(self, gray: np.ndarray) -> Detection | None:
        return self._detect_chessboard(gray) if self.kind == "chessboard" else self._detect_charuco(gray)

    def _detect_chessboard(self, gray):
        pat = (self.cols, self.rows)
        ok, c = cv2.findChessboardCorners(gray, pat, cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
        if not ok:
            return None
        c = c.reshape(-1, 2)
        spacing = _spacing(c, self.cols, self.rows)
        c = refine(gray, c, spacing)
        return Detection(np.arange(len(c)), c, spacing)

    def _detect_charuco(self, gray):
        det = cv2.aruco.CharucoDetector(self.charuco())
        cc, ids, _, _ = det.detectBoard(gray)
        if ids is None or len(ids) < 8:
            return None
        ids = ids.reshape(-1)
        c = cc.reshape(-1, 2).astype(np.float32)
        d = np.sqrt(((c[:, None] - c[None]) ** 2).sum(-1)) + np.eye(len(c)) * 1e9
        spacing = float(np.median(d.min(1)))
        c = refine(gray, c, spacing, self.window_fraction())
        return Detection(ids, c, spacing)

    def window_fraction(self) -> float:
        """The corner window's half-size as a fraction of the corner spacing (see refine): a sixth
        of a square, and on a ChArUco board no more than 3/4 of the white margin between a corner
        and the markers beside it. A window reaching into the markers pulls the corners: on an
        11x8 board with 22 mm markers in 30 mm squares (a margin of 0.13 squares) a sixth gave
        0.29 px RMS against the true corners, a tenth 0.083 px (a chessboard's: 0.045 px)."""
        if self.kind == "chessboard":
            return WINDOW_FRACTION
        return min(WINDOW_FRACTION, 0.75 * (self.square_m - self.marker_m) / (2 * self.square_m))


def _spacing(c: np.ndarray, cols: int, rows: int) -> float:
    g = c.reshape(rows, cols, 2)
    dx = np.linalg.norm(np.diff(g, axis=1), axis=-1)
    dy = np.linalg.norm(np.diff(g, axis=0), axis=-1)
    return float(np.median(np.concatenate([dx.ravel(), dy.ravel()])))


WINDOW_FRACTION = 1 / 6


def refine(gray: np.ndarray, corners: np.ndarray, spacing_px: float, fraction: float = WINDOW_FRACTION) -> np.ndarray:
    """Sub-pixel corners with a search window scaled to the corner spacing.

    A fixed 11x11 window (OpenCV's samples) reaches into the neighbouring
    squares when they are small in the image and pulls the corners: on the
    classic 9x6 pairs (640x480, ~25 px squares) it gives 0.44 px stereo RMS;
    a half-size of a sixth of the spacing (a window a third of a square
    wide) gives 0.21 px (measured: spacing/4 0.34, /5 0.22, /6 0.21, /8 0.22)."""
    half = int(np.clip(round(spacing_px * fraction), 2, 11))
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-4)
    return cv2.cornerSubPix(gray, corners.reshape(-1, 1, 2).astype(np.float32), (half, half), (-1, -1),
                            crit).reshape(-1, 2)
