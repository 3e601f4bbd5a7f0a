"""Synthetic weighing scenes with exact truth (stereoweigh sim scene).

World frame: metres, Z up, the floor (or the hopper's bottom) at Z = 0.
Surfaces are height grids (1-2 mm cells) whose bilinear interpolant is the
surface: the tare (bare floor or empty hopper with sloped walls) and the
load (the tare with material on it). truth.json comes from these grids
alone (the volume is the exact integral of the bilinear interpolant of
load - tare), never from the images.

Images: each raw pixel (with lens distortion) is a ray from its camera,
cast against the load or tare surface; the hit point takes a world-fixed
albedo (stones of several sizes with albedo variation and dark gaps, or a
concrete floor), Lambertian shading from two LEDs beside the lenses with
1/r^2 fall-off, then a camera gain (mismatched between the two), shot and
read noise, and 8-bit quantisation. The rig is not ideal: the mount may be
tilted, the right camera slightly rotated, the focal lengths differ.
"""

from __future__ import annotations

import json
import math
import pathlib
from dataclasses import asdict, dataclass, field

import cv2
import numpy as np


@dataclass
class Rig:
    height_m: float = 1.0          # left camera centre above the floor
    baseline_m: float = 0.12
    f_px: float = 1125.0
    width: int = 1200
    height: int = 1000
    tilt_deg: float = 0.0          # mount tilt about the world X axis
    roll_deg: float = 0.0          # mount roll about the optical axis
    right_rot_deg: tuple = (0.15, -0.1, 0.05)  # small rotation of the right camera (x, y, z)
    f_right_scale: float = 1.002
    k1: float = -0.05
    k2: float = 0.01
    gain_right: float = 1.04
    led_offset_m: float = 0.06     # LEDs beside the lenses
    # principal points' offsets from the centre (px), left and right
    pp_left: tuple = (3.0, -2.0)
    pp_right: tuple = (-4.0, 1.5)
    k1_right_scale: float = 1.05   # the right lens's k1 relative to the left's
    # light: exposure relative to the floor at the camera's height, ambient
    # light (relative to the LEDs at that distance), vignetting (relative
    # fall-off at the frame's corner, cos^4-like)
    exposure: float = 1.0
    ambient: float = 0.0
    vignetting: float = 0.0


@dataclass
class SceneSpec:
    kind: str = "pile"             # pile | hopper | ridge | sphere (a reference ball, size_m its diameter)
    seed: int = 1
    rig: Rig = field(default_factory=Rig)
    size_m: float = 0.3            # pile diameter / ridge length / hopper width at the top
    height_m: float = 0.08         # material height
    stone_mm: float = 12.0         # typical stone size
    cell_mm: float = 1.0           # height grid cell


def _rot(axis: str, deg: float) -> np.ndarray:
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


class Grid:
    """A height grid over [x0, x0 + nx*cell] x [y0, y0 + ny*cell], bilinear."""

    def __init__(self, x0, y0, cell, z):
        self.x0, self.y0, self.cell, self.z = x0, y0, cell, z.astype(np.float32)

    def sample(self, x, y):
        u = ((x - self.x0) / self.cell).astype(np.float32)
        v = ((y - self.y0) / self.cell).astype(np.float32)
        return self.sample_cells(u, v)

    def sample_cells(self, u, v):
        """At grid coordinates (cells from x0, y0; float32)."""
        return cv2.remap(self.z, u, v, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

    def coords(self):
        ny, nx = self.z.shape
        return np.meshgrid(self.x0 + self.cell * np.arange(nx), self.y0 + self.cell * np.arange(ny))


def _smooth_noise(rng, shape, sigma_cells):
    n = rng.standard_normal(shape).astype(np.float32)
    k = int(6 * sigma_cells) | 1
    n = cv2.GaussianBlur(n, (k, k), sigma_cells)
    return n / (n.std() + 1e-9)


def _stones(rng, shape, cell_m, stone_mm):
    """Albedo of a stone layer and its relief (0..1): discs of several sizes, dark gaps."""
    ny, nx = shape
    albedo = np.full(shape, 0.12, np.float32)  # the dark gaps between stones
    relief = np.zeros(shape, np.float32)
    area = nx * ny * cell_m * cell_m
    for scale, share in ((1.0, 0.55), (0.5, 0.3), (0.25, 0.15)):
        r_px = max(1.5, stone_mm * scale / 1000 / cell_m / 2)
        n = int(share * 1.6 * area / (math.pi * (r_px * cell_m) ** 2))
        xs = rng.uniform(0, nx, n).astype(int)
        ys = rng.uniform(0, ny, n).astype(int)
        rs = (r_px * rng.uniform(0.7, 1.3, n)).astype(int) + 1
        vals = rng.uniform(0.35, 0.95, n)
        for x, y, r, a in zip(xs, ys, rs, vals):
            cv2.circle(albedo, (int(x), int(y)), int(r), float(a), -1, lineType=cv2.LINE_AA)
            cv2.circle(relief, (int(x), int(y)), int(r), 1.0, -1, lineType=cv2.LINE_AA)
    relief = cv2.GaussianBlur(relief, (0, 0), max(1.0, stone_mm / 1000 / cell_m / 6))
    return albedo, relief


def build_surfaces(spec: SceneSpec):
    """Tare and load height grids and the albedo grids of floor and material."""
    rng = np.random.default_rng(spec.seed)
    rig = spec.rig
    cell = spec.cell_mm / 1000.0
    # extent: what the cameras can see, with margin
    half_w = 0.62 * rig.height_m * rig.width / rig.f_px + rig.baseline_m
    half_h = 0.62 * rig.height_m * rig.height / rig.f_px + 0.1 * rig.height_m
    x0, y0 = -half_w, -half_h
    nx, ny = int(2 * half_w / cell) + 2, int(2 * half_h / cell) + 2
    X, Y = np.meshgrid(x0 + cell * np.arange(nx), y0 + cell * np.arange(ny))
    X = X.astype(np.float32)
    Y = Y.astype(np.float32)

    tare = np.zeros((ny, nx), np.float32)
    s = spec.size_m
    if spec.kind == "hopper":
        # sloped walls rising from a flat bottom (half width s/4) to a rim at height wall_h
        bottom, slope, wall_h = s / 4, 1.2, 0.45 * s
        d = np.maximum(np.abs(X) - bottom, np.abs(Y) - bottom)
        tare = np.clip(slope * np.maximum(d, 0), 0, wall_h).astype(np.float32)

    floor_alb = (0.45 + 0.12 * _smooth_noise(rng, (ny, nx), 2.0 / spec.cell_mm)
                 + 0.06 * _smooth_noise(rng, (ny, nx), 20.0 / spec.cell_mm)
                 + 0.08 * rng.standard_normal((ny, nx)).astype(np.float32))
    floor_alb = np.clip(floor_alb, 0.05, 1.0).astype(np.float32)
    stone_alb, relief = _stones(rng, (ny, nx), cell, spec.stone_mm)

    r = np.sqrt(X**2 + Y**2)
    uneven = 0.15 * _smooth_noise(rng, (ny, nx), 0.08 * s / cell)
    if spec.kind == "pile":
        R = s / 2
        shape = np.clip(1 - (r / R) ** 2, 0, None) ** 1.3  # a rounded cone
        mat = spec.height_m * shape * (1 + uneven)
    elif spec.kind == "ridge":
        L, R = s, s / 4
        along = np.clip(1 - (np.maximum(np.abs(X) - L / 2 + R, 0) / R) ** 2, 0, None)
        across = np.clip(1 - (Y / R) ** 2, 0, None)
        mat = spec.height_m * (across * along) ** 1.2 * (1 + uneven)
    elif spec.kind == "sphere":
        # a ball resting on the floor, as a height field: its upper half, on a
        # vertical skirt below the equator (seen from above the skirt is
        # nearly edge-on; the check fits only the upper cap)
        R = s / 2
        mat = np.where(r < R, R + np.sqrt(np.clip(R * R - r * r, 0, None)), 0).astype(np.float32)
    else:  # hopper: an uneven heap inside the hopper
        R = 0.42 * s
        heap = np.clip(1 - (np.sqrt((X - 0.05 * s) ** 2 + (Y + 0.03 * s) ** 2) / R) ** 2, 0, None)
        mat = tare + spec.height_m * heap * (1 + uneven)
        mat = np.where(mat > tare, mat, 0)
        mat = np.maximum(mat - tare, 0)
    stone_h = 0.25 * spec.stone_mm / 1000 if spec.kind != "sphere" else 0.0  # a smooth ball
    if stone_h > 0:
        mat = np.where(mat > 0, mat + stone_h * relief * np.clip(mat / (2 * stone_h), 0, 1), 0)
    mat = mat.astype(np.float32)
    load = tare + mat
    return Grid(x0, y0, cell, tare), Grid(x0, y0, cell, load), Grid(x0, y0, cell, floor_alb), \
        Grid(x0, y0, cell, stone_alb), Grid(x0, y0, cell, (mat > 1e-4).astype(np.float32))


def truth(tare: Grid, load: Grid) -> dict:
    """Exact integral of the bilinear interpolant of load - tare (trapezoid weights), max height, footprint."""
    h = (load.z - tare.z).astype(np.float64)
    w = np.ones_like(h)
    w[0, :] *= 0.5
    w[-1, :] *= 0.5
    w[:, 0] *= 0.5
    w[:, -1] *= 0.5
    cell2 = load.cell * load.cell
    return {"volume_m3": float((h * w).sum() * cell2), "max_height_m": float(h.max()),
            "footprint_area_m2": float((h > 1e-4).sum() * cell2)}


class Camera:
    def __init__(self, K, D, R_wc, C):
        self.K, self.D, self.R_wc, self.C = K, D, R_wc, C  # X_cam = R_wc (X_w - C)

    def rays(self, u, v):
        """World directions of raw pixel positions (undistorted iteratively)."""
        xd = (u - self.K[0, 2]) / self.K[0, 0]
        yd = (v - self.K[1, 2]) / self.K[1, 1]
        x, y = xd.copy(), yd.copy()
        k1, k2 = self.D[0], self.D[1]
        for _ in range(12):
            r2 = x * x + y * y
            rad = 1 + k1 * r2 + k2 * r2 * r2
            x, y = xd / rad, yd / rad
        d = np.stack([x, y, np.ones_like(x)], -1) @ self.R_wc  # row vectors: R_wc^T applied
        return d


def make_rig(rig: Rig):
    (pl_x, pl_y), (pr_x, pr_y) = rig.pp_left, rig.pp_right
    K1 = np.array([[rig.f_px, 0, rig.width / 2 - 0.5 + pl_x], [0, rig.f_px, rig.height / 2 - 0.5 + pl_y], [0, 0, 1]])
    fr = rig.f_px * rig.f_right_scale
    K2 = np.array([[fr, 0, rig.width / 2 - 0.5 + pr_x], [0, fr, rig.height / 2 - 0.5 + pr_y], [0, 0, 1]])
    D1 = np.array([rig.k1, rig.k2, 0, 0, 0])
    D2 = np.array([rig.k1 * rig.k1_right_scale, rig.k2, 0, 0, 0])
    # camera looking straight down: x_cam = X, y_cam = -Y, z_cam = -Z
    down = np.array([[1, 0, 0], [0, -1, 0], [0, 0, -1]], float)
    mount = _rot("x", rig.tilt_deg) @ _rot("z", rig.roll_deg)  # rig -> world
    R_wl = down @ mount.T
    rx, ry, rz = rig.right_rot_deg
    R_lr = _rot("x", rx) @ _rot("y", ry) @ _rot("z", rz)       # small extra rotation of the right camera
    R_wr = R_lr @ R_wl
    C_rig = np.array([0, 0, rig.height_m])
    C_l = C_rig + mount @ np.array([-rig.baseline_m / 2, 0, 0])
    C_r = C_rig + mount @ np.array([rig.baseline_m / 2, 0, 0])
    C_l = C_l + np.array([0, 0, rig.height_m - C_l[2]])          # left camera exactly at height_m
    C_r = C_r + np.array([0, 0, rig.height_m - (C_rig + mount @ np.array([-rig.baseline_m / 2, 0, 0]))[2]])
    left, right = Camera(K1, D1, R_wl, C_l), Camera(K2, D2, R_wr, C_r)
    R = R_wr @ R_wl.T
    T = R_wr @ (C_l - C_r)
    return left, right, {"K1": K1, "D1": D1, "K2": K2, "D2": D2, "R": R, "T": T}


def _cast(cam: Camera, surf: Grid, u, v, zmax, zmin=0.0):
    """World points where the rays of raw pixels (u, v) first meet the height grid, which lies
    between zmin and zmax (a floor that sags below z = 0 is marched to, not cut at 0)."""
    # float32 throughout (a hit resolves to ~0.2 um at 2.5 m) and the grid's
    # coordinates as a + t * b: the march samples every pixel ~90 times
    d = cam.rays(u, v).astype(np.float32)
    dx, dy, dz = (np.ascontiguousarray(d[..., i]) for i in range(3))
    C = cam.C.astype(np.float32)
    inv = np.float32(1.0 / surf.cell)
    au, av = (C[0] - np.float32(surf.x0)) * inv, (C[1] - np.float32(surf.y0)) * inv
    bu, bv = dx * inv, dy * inv

    def gap(t):  # height of the ray above the surface at parameter t
        return (C[2] + t * dz) - surf.sample_cells(au + t * bu, av + t * bv)

    # ray enters the slab z <= zmax at t0, leaves it (z = zmin) at t1
    t0 = np.maximum((C[2] - np.float32(zmax)) / -dz, np.float32(0))
    t1 = (C[2] - np.float32(zmin)) / -dz
    span = t1 - t0
    n = 64
    prev_t, prev_gap = t0, gap(t0)
    lo, hi = t1.copy(), t1.copy()
    found = np.zeros(u.shape, bool)
    for k in range(1, n + 1):
        t = t0 + span * np.float32(k / n)
        g = gap(t)
        new = (g <= 0) & (prev_gap > 0) & ~found
        np.copyto(lo, prev_t, where=new)
        np.copyto(hi, t, where=new)
        found |= new
        prev_t, prev_gap = t, g
    for _ in range(22):
        mid = np.float32(0.5) * (lo + hi)
        above = gap(mid) > 0
        np.copyto(lo, mid, where=above)
        np.copyto(hi, mid, where=~above)
    t = np.float32(0.5) * (lo + hi)
    return C + t[..., None] * d


def leds_of(left: Camera, right: Camera, rig: Rig):
    """The rig's two LEDs, beside the lenses; they light both exposures of a pair alike (one
    trigger fires them for both cameras), so a surface's shading is the same in both views."""
    return [left.C + np.array([0, rig.led_offset_m, 0]), right.C + np.array([0, -rig.led_offset_m, 0])]


def render(cam: Camera, leds, surf: Grid, floor: Grid, stones: Grid, matmask: Grid, rig: Rig,
           gain: float, rng, ss: int = 2):
    H, W = rig.height, rig.width
    zmax = float(surf.z.max()) + 0.01
    lowest = float(surf.z.min())
    zmin = 0.0 if lowest >= 0 else lowest - 0.01  # 0 for floors that never sag below it (the catalogue's)
    acc = np.zeros((H, W), np.float32)
    vv, uu = np.mgrid[0:H, 0:W].astype(np.float32)
    for oy in (np.arange(ss) + 0.5) / ss - 0.5:
        for ox in (np.arange(ss) + 0.5) / ss - 0.5:
            P = _cast(cam, surf, uu + ox, vv + oy, zmax, zmin)
            x, y = P[..., 0].astype(np.float32), P[..., 1].astype(np.float32)
            e = surf.cell
            nxv = -(surf.sample(x + e, y) - surf.sample(x - e, y)) / (2 * e)
            nyv = -(surf.sample(x, y + e) - surf.sample(x, y - e)) / (2 * e)
            nrm = np.stack([nxv, nyv, np.ones_like(nxv)], -1)
            nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
            m = matmask.sample(x, y)
            albedo = m * stones.sample(x, y) + (1 - m) * floor.sample(x, y)
            shade = np.zeros_like(albedo)
            for L in leds:
                l = L - P
                dist2 = (l**2).sum(-1)
                shade += np.clip((nrm * l).sum(-1) / np.sqrt(dist2), 0, None) / dist2
            if rig.ambient > 0:
                shade += rig.ambient / rig.height_m**2
            acc += albedo * shade
    acc /= ss * ss
    img = acc * gain * rig.exposure * (140.0 * rig.height_m**2)  # exposure set for the floor at the camera's height
    if rig.vignetting > 0:
        r2 = ((uu - W / 2) ** 2 + (vv - H / 2) ** 2) / ((W / 2) ** 2 + (H / 2) ** 2)
        img = img * (1 - rig.vignetting * r2)
    img = img + rng.normal(0, 1, img.shape) * np.sqrt(np.clip(img, 0, None) * 0.05 + 1.0)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def write_calib(path: pathlib.Path, rig: Rig, cal: dict):
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", rig.width)
    fs.write("image_height", rig.height)
    for k in ("K1", "D1", "K2", "D2", "R"):
        fs.write(k, np.asarray(cal[k], np.float64).reshape(3 if k[0] in "KR" else 1, -1))
    fs.write("T", np.asarray(cal["T"], np.float64).reshape(3, 1))
    fs.release()


def generate(spec: SceneSpec, out: pathlib.Path, density_kg_m3: float | None = 1550.0, ss: int = 2) -> dict:
    return render_scene(spec, build_surfaces(spec), out, density_kg_m3, ss)


def render_scene(spec, surfaces, out: pathlib.Path, density_kg_m3: float | None = 1550.0, ss: int = 2,
                 extra_truth=None) -> dict:
    """Render the tare and load pairs of `surfaces` (tare, load, floor albedo, stone albedo, material mask)
    through `spec.rig` into a scene folder; `extra_truth(tare, load, left, right)` adds fields to truth.json."""
    out = pathlib.Path(out)
    (out / "tare").mkdir(parents=True, exist_ok=True)
    (out / "load").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(spec.seed + 77)
    tare, load, floor, stones, matmask = surfaces
    left, right, cal = make_rig(spec.rig)
    empty = Grid(matmask.x0, matmask.y0, matmask.cell, np.zeros_like(matmask.z))
    for name, surf, mm in (("tare", tare, empty), ("load", load, matmask)):
        for cam, gain, side in ((left, 1.0, "left"), (right, spec.rig.gain_right, "right")):
            img = render(cam, leds_of(left, right, spec.rig), surf, floor, stones, mm, spec.rig, gain, rng, ss)
            cv2.imwrite(str(out / name / f"{side}.png"), img)
    write_calib(out / "calib.yml", spec.rig, cal)
    t = truth(tare, load)
    if extra_truth:
        t.update(extra_truth(tare, load, left, right))
    if density_kg_m3:
        t["density_kg_m3"] = density_kg_m3
        t["mass_kg"] = t["volume_m3"] * density_kg_m3
    t["spec"] = asdict(spec)
    (out / "truth.json").write_text(json.dumps(t, indent=1))
    return t
