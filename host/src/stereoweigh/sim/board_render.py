"""Synthetic calibration views with exact truth: a board (chessboard or
ChArUco texture) seen by a stereo rig with known intrinsics, distortion and
extrinsics, in known poses, with optional board deformation, blur and noise.

Every output pixel is traced back: pixel -> undistorted ray (cv2.undistortPoints,
the model calibration fits) -> intersection with the board plane -> board
coordinates -> texture, averaged over ss x ss samples per pixel.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from ..calib.boards import Board


@dataclass
class Camera:
    K: np.ndarray
    D: np.ndarray  # k1 k2 p1 p2 k3
    size: tuple[int, int]  # width, height
    _rays: dict = field(default_factory=dict, repr=False)

    def rays(self, ss: int) -> list[np.ndarray]:
        """Undistorted normalised rays (x, y, 1) of each of the ss x ss samples per pixel; pose-free, cached."""
        if ss not in self._rays:
            W, H = self.size
            offs = (np.arange(ss) + 0.5) / ss - 0.5
            ys, xs = np.mgrid[0:H, 0:W].astype(np.float64)
            out = []
            for oy in offs:
                for ox in offs:
                    pts = np.stack([xs + ox, ys + oy], -1).reshape(-1, 1, 2)
                    und = cv2.undistortPointsIter(pts, self.K, self.D, None, None,
                                                  (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-10))
                    und = und.reshape(-1, 2)
                    out.append(np.concatenate([und, np.ones((len(und), 1))], 1))
            self._rays[ss] = out
        return self._rays[ss]


@dataclass
class Rig:
    left: Camera
    right: Camera
    R: np.ndarray  # X_right = R X_left + T
    T: np.ndarray


@dataclass
class BoardDeformation:
    """The physical board is not what its drawing says (printing, paper
    stretch, a board not quite flat in its frame): every corner sits off its
    nominal place by a random displacement of up to about amp_m, smooth in
    between (bilinear between corners). Calibration is given the nominal
    points."""
    amp_m: float = 0.0
    seed: int = 5
    _grid: tuple | None = None

    def apply(self, u, v, board: Board):
        if self._grid is None:
            rng = np.random.default_rng(self.seed)
            n_u, n_v = board.cols + 3, board.rows + 3
            d = np.clip(rng.normal(0, self.amp_m / 2.5, (2, n_v, n_u)), -self.amp_m, self.amp_m)
            self._grid = (d.astype(np.float32), board.square_m)
        d, sq = self._grid
        n_v, n_u = d.shape[1:]
        gx = np.clip(u / sq + 1, 0, n_u - 1.001)
        gy = np.clip(v / sq + 1, 0, n_v - 1.001)
        i, j = gx.astype(int), gy.astype(int)
        a, b = gx - i, gy - j

        def lerp(m):
            return (1 - b) * ((1 - a) * m[j, i] + a * m[j, i + 1]) + b * ((1 - a) * m[j + 1, i] + a * m[j + 1, i + 1])
        return lerp(d[0]), lerp(d[1])


def texture(board: Board, px_per_square: int = 64):
    """(image 0..1 float, metres per texture pixel, board size in metres)."""
    if board.kind == "chessboard":
        n_u, n_v = board.cols + 1, board.rows + 1
        img = (np.indices((n_v * px_per_square, n_u * px_per_square)) // px_per_square).sum(0) % 2
        img = 1.0 - img.astype(np.float32)  # white at the outer corner: OpenCV's convention does not matter
        # a white margin of one square so the outer corners are detectable
        img = np.pad(img, px_per_square, constant_values=1.0)
        m_per_px = board.square_m / px_per_square
        # object point (0,0) is the first inner corner: one margin + one square in
        origin = 2 * px_per_square * m_per_px
        return img, m_per_px, origin
    w, h = board.cols * px_per_square, board.rows * px_per_square
    img = board.charuco().generateImage((w, h), marginSize=0).astype(np.float32) / 255.0
    img = np.pad(img, px_per_square // 2, constant_values=1.0)
    m_per_px = board.square_m / px_per_square
    return img, m_per_px, (px_per_square // 2) * m_per_px


def render_view(cam: Camera, rvec, tvec, board: Board, deform: BoardDeformation | None = None, ss: int = 2,
                blur_px: float = 0.0, noise: float = 1.0, seed: int = 0, tex=None):
    """8-bit gray image of the board at pose (rvec, tvec): X_cam = R X_board + t."""
    img, mpp, origin = tex or texture(board)
    W, H = cam.size
    acc = np.zeros((H, W), np.float64)
    R, _ = cv2.Rodrigues(np.asarray(rvec, np.float64))
    t = np.asarray(tvec, np.float64).reshape(3)
    n = R[:, 2]  # board normal in camera coordinates
    for rays in cam.rays(ss):
        s = (n @ t) / (rays @ n)
        P = rays * s[:, None] - t
        uv = P @ R[:, :2]  # board coordinates (u, v), metres
        u, v = uv[:, 0], uv[:, 1]
        if deform and deform.amp_m:
            # the texture point printed at nominal (u, v) sits displaced: invert to first order
            du, dv = deform.apply(u, v, board)
            u, v = u - du, v - dv
        tx = (u + origin) / mpp - 0.5
        ty = (v + origin) / mpp - 0.5
        val = cv2.remap(img, tx.reshape(H, W).astype(np.float32), ty.reshape(H, W).astype(np.float32),
                        cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.6)
        val[(s <= 0).reshape(H, W)] = 0.6
        acc += val
    out = acc / (ss * ss)
    out = 40 + 180 * out  # not pure black and white: a printed board under LEDs
    if blur_px > 0:
        out = cv2.GaussianBlur(out, (0, 0), blur_px)
    rng = np.random.default_rng(seed)
    out = out + rng.normal(0, noise, out.shape)
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


# Board tilts of the commissioning poses. 20-50 degrees was tried: on three random
# rigs a principal point came out better (0.51 -> 0.30 px), another worse
# (1.09 -> 1.80 px), the undistortion maps no better.
TILT_DEG = (10.0, 35.0)


def board_poses(board: Board, cam: Camera, n: int, seed: int = 1, distance_m: float | None = None):
    """n poses spread over the left camera's field of view, tilted TILT_DEG degrees about random
    axes (alternately one way and the other), as the commissioning instructions ask."""
    rng = np.random.default_rng(seed)
    bw, bh = board.cols * board.square_m, board.rows * board.square_m
    fx = cam.K[0, 0]
    W, H = cam.size
    # distance where the board spans about half the image width
    z0 = distance_m or fx * bw / (0.5 * W)
    out = []
    for i in range(n):
        gx, gy = rng.uniform(0.25, 0.75), rng.uniform(0.25, 0.75)
        z = z0 * rng.uniform(0.85, 1.25)
        tilt = np.radians(rng.uniform(*TILT_DEG)) * (1 if i % 2 else -1)
        axis = rng.normal(size=3)
        axis[2] = 0.3 * axis[2]
        axis /= np.linalg.norm(axis)
        Rb = cv2.Rodrigues(axis * tilt)[0]
        # board centre at the chosen image point and depth
        cx = (gx * W - cam.K[0, 2]) / fx * z
        cy = (gy * H - cam.K[1, 2]) / cam.K[1, 1] * z
        centre_board = np.array([bw / 2 - board.square_m, bh / 2 - board.square_m, 0]) \
            if board.kind == "chessboard" else np.array([bw / 2, bh / 2, 0])
        t = np.array([cx, cy, z]) - Rb @ centre_board
        out.append((cv2.Rodrigues(Rb)[0].reshape(3), t))
    return out


def visible(cam: Camera, board: Board, rvec, tvec, margin: float = 0.06) -> bool:
    p, _ = cv2.projectPoints(board.object_points().astype(np.float64), np.asarray(rvec, np.float64),
                             np.asarray(tvec, np.float64), cam.K, cam.D)
    p = p.reshape(-1, 2)
    W, H = cam.size
    return bool((p[:, 0] > margin * W).all() and (p[:, 0] < (1 - margin) * W).all() and
                (p[:, 1] > margin * H).all() and (p[:, 1] < (1 - margin) * H).all())


def rig_poses(rig: Rig, board: Board, n: int, seed: int = 1):
    """n board poses (left camera frame) fully in view of both cameras."""
    out, k = [], 0
    while len(out) < n:
        k += 1
        if k > 50 * n:
            raise ValueError("no board poses fit both views: board too large for this rig")
        for rv, tv in board_poses(board, rig.left, 1, seed * 1000 + k):
            Rl = cv2.Rodrigues(rv)[0]
            rr, tr = cv2.Rodrigues(rig.R @ Rl)[0].reshape(3), rig.R @ tv + rig.T.reshape(3)
            if visible(rig.left, board, rv, tv) and visible(rig.right, board, rr, tr):
                out.append(((rv, tv), (rr, tr)))
    return out


def render_rig_views(rig: Rig, board: Board, n: int, seed: int = 1, deform=None, ss: int = 2, noise: float = 1.0):
    """[(left, right)] for n poses in view of both cameras."""
    tex = texture(board)
    views = []
    for i, ((rv, tv), (rr, tr)) in enumerate(rig_poses(rig, board, n, seed)):
        left = render_view(rig.left, rv, tv, board, deform, ss, noise=noise, seed=seed * 100 + 2 * i, tex=tex)
        right = render_view(rig.right, rr, tr, board, deform, ss, noise=noise, seed=seed * 100 + 2 * i + 1, tex=tex)
        views.append((left, right))
    return views
