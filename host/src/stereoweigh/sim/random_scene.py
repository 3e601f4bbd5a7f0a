"""Random weighing scenes (stereoweigh sim scene --random SEED).

One seed draws a whole installation, so that nothing can be tuned to a
fixed list of scenes:

- the rig: camera 0.8-3 m above the floor, baseline 0.06-0.2 m (6-12 % of
  the height, what a designer picks for depth resolution), horizontal field
  of view 50-80 degrees, sensor 1280x1024 or 1456x1088 (720x576 only when
  a caller asks for it, then under 2 m), mount tilt up to 10 degrees and
  roll up to 4, lens distortion, principal points off
  centre, the right camera slightly rotated and with its own focal length
  and gain;
- the light: exposure, ambient light, vignetting;
- the floor: a drainage slope up to 1.5 degrees, an undulation of up to
  1.5 mm (standard deviation) per metre of camera height, grain-scale
  roughness;
- what stands on it: one to three piles (angle of repose 25-40 degrees, a
  rounded apex, a low skirt of random width), placed anywhere including
  the view's border and the band at the left edge that the right camera
  cannot see; or a hopper with steep or shallow walls holding a heap or a
  level fill;
- the texture: stone size tied to the ground sample distance (4-14 px),
  floor albedo contrast.

truth.json holds the exact integral of load - tare (as every generated
scene), the camera's distance to the least-squares plane of the true
reference in view (the floor, or a hopper's bottom), and the volume of the
material whose surface both cameras see (`volume_in_view_m3`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .catalog import FAR_M
from .scene import Grid, Rig, SceneSpec, _smooth_noise, _stones, make_rig, render_scene

# The sensors a weigher is built with: the box's IMX296 (1456x1088) and the
# 1.3 MP global-shutter size. 720x576 is not drawn: at its resolution the
# matcher's window rounds a pile of 60 px radius by 1-1.5 % of its volume
# (measured against the truth; docs/volume.md), which its U reports but no
# designer who needs 0.3 % would accept.
SENSORS = ((1280, 1024), (1456, 1088))
REPOSE_DEG = (25.0, 40.0)       # angle of repose of loose bulk material
MAX_FILL_OF_HEIGHT = 0.4        # no material closer to the camera than 60 % of its height
# The band at the left edge of the left view that the box does not measure,
# on the floor: matches of material up to the working height (the firmware's
# default measure.work_height_fraction, 0.4) stay inside the right view only
# right of it, B / (1 - 0.4) metres wide.
WORK_HEIGHT_FRACTION = 0.4


def band_m(rig: Rig) -> float:
    return rig.baseline_m / (1 - WORK_HEIGHT_FRACTION)


def draw_rig(rng: np.random.Generator, sensors=SENSORS) -> Rig:
    """A rig as a designer would build it: a mount of 2 m or more gets a sensor of at least
    1280 px (at 720 px a 2.2 m mount resolves 5.8 cm of depth per pixel of disparity, which
    no one would choose; the catalogue's rule), so drawing from small sensors only keeps the
    mount under 2 m."""
    big = [s for s in sensors if s[0] >= 1280]
    height = float(rng.uniform(0.8, 3.0 if big else FAR_M))
    pool = big if height >= FAR_M else list(sensors)
    w, h = pool[int(rng.integers(len(pool)))]
    hfov = float(rng.uniform(50.0, 80.0))
    f = (w / 2) / math.tan(math.radians(hfov / 2))
    baseline = float(np.clip(height * rng.uniform(0.06, 0.12), 0.06, 0.2))
    return Rig(height_m=height, baseline_m=baseline, f_px=f, width=w, height=h,
               tilt_deg=float(rng.uniform(-10, 10)), roll_deg=float(rng.uniform(-4, 4)),
               right_rot_deg=tuple(float(a) for a in rng.uniform(-0.3, 0.3, 3)),
               f_right_scale=float(rng.uniform(0.995, 1.005)),
               k1=float(rng.uniform(-0.15, 0.03)), k2=float(rng.uniform(-0.02, 0.05)),
               gain_right=float(rng.uniform(0.92, 1.08)),
               pp_left=tuple(float(a) for a in rng.uniform(-15, 15, 2)),
               pp_right=tuple(float(a) for a in rng.uniform(-15, 15, 2)),
               k1_right_scale=float(rng.uniform(0.9, 1.1)),
               exposure=float(rng.uniform(0.7, 1.2)), ambient=float(rng.uniform(0.0, 0.3)),
               vignetting=float(rng.uniform(0.0, 0.35)))


def _view(rig: Rig):
    """Half extents (m) of the floor the left camera sees (as if straight down), and where
    its optical axis meets the floor (a tilted mount looks off to one side)."""
    left, _, _ = make_rig(rig)
    axis = left.R_wc.T @ np.array([0.0, 0.0, 1.0])
    t = -left.C[2] / axis[2]
    centre = left.C + t * axis
    return 0.5 * rig.height_m * rig.width / rig.f_px, 0.5 * rig.height_m * rig.height / rig.f_px, \
        (float(centre[0]), float(centre[1]))


def pile_profile(r, radius, repose_deg, skirt_m, apex_m):
    """A cone of the angle of repose with an exponential skirt and a rounded apex:
    h = tan(a) s softplus((R - r) / s) (a cone inside R, tan(a) s e^((R - r) / s)
    outside), then a smooth minimum with the apex lowered by apex_m."""
    t = math.tan(math.radians(repose_deg))
    s = max(skirt_m, 1e-4)
    x = np.minimum((radius - r) / s, 60.0)
    h = t * s * np.where(x > 30, x, np.log1p(np.exp(x)))
    cap = t * radius - apex_m
    z = np.minimum((h - cap) / apex_m, 60.0)
    h = h - apex_m * np.where(z > 30, z, np.log1p(np.exp(z)))
    return np.where(h > 1e-5, h, 0.0)


def _floor(rng, X, Y, rig: Rig, cell):
    slope = np.radians(rng.uniform(0, 1.5))
    az = rng.uniform(0, 2 * np.pi)
    sx, sy = math.tan(slope) * math.cos(az), math.tan(slope) * math.sin(az)
    # undulation: a standard deviation of up to 1.5 mm per metre of camera
    # height (4.5 mm over a 3 m bay; DIN 18202 allows 12 mm over 4 m)
    amp = rng.uniform(0, 0.0015) * rig.height_m
    und = amp * _smooth_noise(rng, X.shape, rng.uniform(0.15, 0.4) * rig.height_m / cell)
    rough = rng.uniform(0.0005, 0.002) * _smooth_noise(rng, X.shape, max(1.0, 0.004 / cell))
    return (sx * X + sy * Y + und + rough).astype(np.float32), (sx, sy)


def _piles(rng, X, Y, rig: Rig, out: dict):
    hx, hy, (vx, vy) = _view(rig)
    short = min(hx, hy)
    mat = np.zeros(X.shape, np.float32)
    n = int(rng.choice([1, 1, 2, 3]))
    piles = []
    for _ in range(n):
        R = float(rng.uniform(0.2, 0.5) * short / math.sqrt(n))
        repose = float(rng.uniform(*REPOSE_DEG))
        skirt = float(R * rng.choice([rng.uniform(0.02, 0.08), rng.uniform(0.1, 0.3)]))
        where = rng.uniform()
        if where < 0.1:     # in the band at the left edge of the left view
            cx, cy = -hx + rng.uniform(0, 0.4) * R, rng.uniform(-0.5, 0.5) * hy
            placed = "band"
        elif where < 0.2:   # at the view's border, partly out of view
            side = int(rng.integers(3))
            cx, cy = [(hx, rng.uniform(-0.6, 0.6) * hy), (rng.uniform(-0.6, 0.6) * hx, hy),
                      (rng.uniform(-0.6, 0.6) * hx, -hy)][side]
            placed = "border"
        else:               # inside, skirt and all, clear of the band
            reach = R + 3 * skirt
            lo, hi = -0.95 * hx + band_m(rig) + reach, 0.95 * hx - reach
            cx = rng.uniform(lo, hi) if lo < hi else 0.5 * (lo + hi)
            cy = rng.uniform(-1, 1) * max(0.0, 0.9 * hy - reach)
            placed = "inside"
        cx, cy = cx + vx, cy + vy
        r = np.hypot(X - cx, Y - cy)
        h = pile_profile(r, R, repose, skirt, apex_m=0.15 * R * math.tan(math.radians(repose)))
        h *= 1 + 0.08 * _smooth_noise(rng, X.shape, 0.3 * R / (X[0, 1] - X[0, 0]))
        mat = np.maximum(mat, h.astype(np.float32))
        piles.append({"centre_m": [float(cx), float(cy)], "radius_m": R, "repose_deg": repose, "skirt_m": skirt,
                      "placed": placed})
    mat = np.minimum(mat, MAX_FILL_OF_HEIGHT * rig.height_m)
    out["piles"] = piles
    return mat


def _hopper(rng, X, Y, rig: Rig, out: dict):
    """A hopper whose opening is in view: a flat bottom, four walls, a rim."""
    hx, hy, (vx, vy) = _view(rig)
    half = min(hx, hy)
    steep = rng.uniform() < 0.5
    wall_deg = float(rng.uniform(55, 70) if steep else rng.uniform(30, 45))
    bottom = float(rng.uniform(0.3, 0.5)) * half   # half width of the flat bottom
    tan_w = math.tan(math.radians(wall_deg))
    rim = float(min(rng.uniform(0.15, 0.3) * rig.height_m, tan_w * (0.8 * half - bottom)))
    # the hopper as wide as the view's shape, clear of the band at the left
    shift = 0.5 * band_m(rig)
    ax, ay = max(0.3, (hx - shift) / half), hy / half
    vx += shift
    d = np.maximum(np.abs(X - vx) - bottom * ax, np.abs(Y - vy) - bottom * ay)
    walls = np.clip(tan_w * np.maximum(d, 0), 0, rim).astype(np.float32)
    if rng.uniform() < 0.5:  # a level fill with a rough surface
        level = float(rng.uniform(0.3, 0.8)) * rim
        surface = level + 0.01 * rig.height_m * _smooth_noise(rng, X.shape, 0.05 * rig.height_m / (X[0, 1] - X[0, 0]))
        mat = np.where(walls < rim, np.maximum(surface - walls, 0), 0).astype(np.float32)
        out["hopper"] = {"wall_deg": wall_deg, "rim_m": rim, "fill": "level", "level_m": level}
    else:
        R = float(rng.uniform(0.5, 1.0) * bottom * 1.6)
        repose = float(rng.uniform(*REPOSE_DEG))
        cx, cy = rng.uniform(-0.3, 0.3, 2) * bottom
        h = pile_profile(np.hypot(X - vx - cx, Y - vy - cy), R, repose, R * 0.05, apex_m=0.1 * R)
        heap = np.minimum(h, MAX_FILL_OF_HEIGHT * rig.height_m)
        mat = np.where(walls < rim, np.maximum(heap - walls, 0), 0).astype(np.float32)  # on the bottom, against the walls
        out["hopper"] = {"wall_deg": wall_deg, "rim_m": rim, "fill": "heap", "radius_m": R, "repose_deg": repose}
    return walls, mat


def random_scene(seed: int, sensors=SENSORS):
    """The spec, the surfaces and a description of scene `seed`."""
    rng = np.random.default_rng(seed)
    rig = draw_rig(rng, sensors)
    gsd_mm = 1000 * rig.height_m / rig.f_px
    stone_mm = float(gsd_mm * rng.uniform(4, 14))
    cell_mm = float(np.clip(0.7 * gsd_mm, 0.8, 2.5))
    kind = "hopper" if rng.uniform() < 0.35 else "pile"
    spec = SceneSpec(kind=kind, seed=int(seed) % 2**31, rig=rig, size_m=0, height_m=0, stone_mm=stone_mm,
                     cell_mm=cell_mm)
    cell = cell_mm / 1000
    half_w = 0.62 * rig.height_m * rig.width / rig.f_px + rig.baseline_m + 0.2 * rig.height_m
    half_h = 0.62 * rig.height_m * rig.height / rig.f_px + 0.2 * rig.height_m
    nx, ny = int(2 * half_w / cell) + 2, int(2 * half_h / cell) + 2
    X, Y = np.meshgrid((-half_w + cell * np.arange(nx)).astype(np.float32),
                       (-half_h + cell * np.arange(ny)).astype(np.float32))
    desc = {"kind": kind}
    floor, slope = _floor(rng, X, Y, rig, cell)
    if kind == "hopper":
        walls, mat = _hopper(rng, X, Y, rig, desc)
        tare = floor + walls
    else:
        mat = _piles(rng, X, Y, rig, desc)
        tare = floor
    contrast = rng.uniform(0.06, 0.14)
    floor_alb = (0.45 + contrast * _smooth_noise(rng, X.shape, 2.0 / cell_mm)
                 + 0.06 * _smooth_noise(rng, X.shape, 20.0 / cell_mm)
                 + 0.08 * rng.standard_normal(X.shape).astype(np.float32))
    floor_alb = np.clip(floor_alb, 0.05, 1.0).astype(np.float32)
    stone_alb, relief = _stones(rng, X.shape, cell, stone_mm)
    stone_h = 0.25 * stone_mm / 1000
    mat = np.where(mat > 0, mat + stone_h * relief * np.clip(mat / (2 * stone_h), 0, 1), 0).astype(np.float32)
    load = (tare + mat).astype(np.float32)
    g = lambda z: Grid(float(X[0, 0]), float(Y[0, 0]), cell, z)  # noqa: E731
    surfaces = (g(tare), g(load), g(floor_alb), g(stone_alb), g((mat > 1e-4).astype(np.float32)))
    desc["floor_slope"] = [float(slope[0]), float(slope[1])]
    return spec, surfaces, desc


def _in_view(cam, P, margin_px):
    """Whether world points P (..., 3) project inside cam's raw frame (distortion included)."""
    Xc = (P - cam.C) @ cam.R_wc.T
    z = Xc[..., 2]
    x, y = Xc[..., 0] / z, Xc[..., 1] / z
    r2 = x * x + y * y
    rad = 1 + cam.D[0] * r2 + cam.D[1] * r2 * r2
    u = cam.K[0, 0] * x * rad + cam.K[0, 2]
    v = cam.K[1, 1] * y * rad + cam.K[1, 2]
    w, h = 2 * (cam.K[0, 2] + 0.5), 2 * (cam.K[1, 2] + 0.5)  # approximately the frame
    return (z > 0) & (u >= margin_px) & (v >= margin_px) & (u < w - margin_px) & (v < h - margin_px)


def extra_truth(desc, rig: Rig):
    def fn(tare: Grid, load: Grid, left, right):
        X, Y = tare.coords()
        # the reference in view: the floor, or a hopper's bottom (where its walls are 0)
        P = np.stack([X, Y, tare.z], -1)
        seen = _in_view(left, P, 0)
        if desc["kind"] == "hopper":
            seen &= (tare.z - (desc["floor_slope"][0] * X + desc["floor_slope"][1] * Y)) < 1e-4
        pts = P[seen][:: max(1, int(seen.sum() // 200000))].astype(np.float64)
        c = pts.mean(0)
        n = np.linalg.svd(pts - c, full_matrices=False)[2][2]
        h_cam = abs(float(n @ (left.C - c)))
        # material whose top both cameras see (an 8 px margin)
        top = np.stack([X, Y, load.z], -1)
        both = _in_view(left, top, 8) & _in_view(right, top, 8)
        h = (load.z - tare.z).astype(np.float64)
        return {"camera_height_m": h_cam, "volume_in_view_m3": float((h * both).sum() * tare.cell ** 2),
                "kind": "hopper" if desc["kind"] == "hopper" else "pile", "random": desc}
    return fn


def generate_random(seed: int, out, ss: int = 2, sensors=SENSORS) -> dict:
    spec, surfaces, desc = random_scene(seed, sensors)
    t = render_scene(spec, surfaces, out, ss=ss, extra_truth=extra_truth(desc, spec.rig))
    return t


def with_sensor(rig: Rig, size) -> Rig:
    """The same rig with another sensor of the same field of view."""
    return replace(rig, width=size[0], height=size[1], f_px=rig.f_px * size[0] / rig.width)


def band_scene(seed: int, size=(720, 576)):
    """A pile centred on the edge of the unmeasured band, on an ideal rig looking straight down
    (no distortion, tilt or toe-in, principal points centred), so that the measurable part of
    the pile follows from the geometry alone: see measurable_truth."""
    rng = np.random.default_rng(seed)
    w, h = size
    height = float(rng.uniform(0.9, 1.6))
    f = (w / 2) / math.tan(math.radians(float(rng.uniform(55, 70)) / 2))
    rig = Rig(height_m=height, baseline_m=float(height * rng.uniform(0.07, 0.1)), f_px=f, width=w, height=h,
              right_rot_deg=(0.0, 0.0, 0.0), f_right_scale=1.0, k1=0.0, k2=0.0, pp_left=(0.0, 0.0),
              pp_right=(0.0, 0.0), k1_right_scale=1.0)
    spec = SceneSpec(kind="pile", seed=int(seed) % 2**31, rig=rig, size_m=0, height_m=0, stone_mm=1000 * height / f * 8,
                     cell_mm=float(np.clip(0.7 * 1000 * height / f, 0.8, 2.5)))
    cell = spec.cell_mm / 1000
    half_w, half_h = 0.75 * height * w / f + rig.baseline_m, 0.75 * height * h / f
    nx, ny = int(2 * half_w / cell) + 2, int(2 * half_h / cell) + 2
    X, Y = np.meshgrid((-half_w + cell * np.arange(nx)).astype(np.float32),
                       (-half_h + cell * np.arange(ny)).astype(np.float32))
    left, _, _ = make_rig(rig)
    xb = band_edge_m(rig, left)
    R = 0.25 * height * h / f
    repose = float(rng.uniform(*REPOSE_DEG))
    tare = (0.0005 * _smooth_noise(rng, X.shape, max(1.0, 0.004 / cell))).astype(np.float32)
    mat = pile_profile(np.hypot(X - xb, Y), R, repose, 0.05 * R, apex_m=0.1 * R).astype(np.float32)
    floor_alb = np.clip(0.45 + 0.1 * _smooth_noise(rng, X.shape, 2.0 / spec.cell_mm)
                        + 0.08 * rng.standard_normal(X.shape).astype(np.float32), 0.05, 1.0).astype(np.float32)
    stone_alb, relief = _stones(rng, X.shape, cell, spec.stone_mm)
    stone_h = 0.25 * spec.stone_mm / 1000
    mat = np.where(mat > 0, mat + stone_h * relief * np.clip(mat / (2 * stone_h), 0, 1), 0).astype(np.float32)
    g = lambda z: Grid(float(X[0, 0]), float(Y[0, 0]), cell, z)  # noqa: E731
    surfaces = (g(tare), g(tare + mat), g(floor_alb), g(stone_alb), g((mat > 1e-4).astype(np.float32)))
    return spec, surfaces, {"kind": "pile", "floor_slope": [0.0, 0.0], "band_edge_m": xb, "pile_radius_m": R}


# The firmware's trusted border (mount.border_px, 4) and the erosion of its
# measurable area (kMeasurableErodePx, 2): the band's first measurable column
# is this far right of x - d = 0.
BAND_MARGIN_PX = 4 + 2


def band_edge_m(rig: Rig, left, border_px: int = BAND_MARGIN_PX) -> float:
    """World X of the unmeasured band's edge on the floor, for a rig looking straight down:
    rectified x - f B / z_near >= border, z_near the depth of the working height's top."""
    z_near = rig.height_m * (1 - WORK_HEIGHT_FRACTION)
    u = rig.f_px * rig.baseline_m / z_near + border_px          # the first measurable column
    return float(left.C[0] + (u - left.K[0, 2]) * rig.height_m / rig.f_px)


def measurable_truth(tare: Grid, load: Grid, rig: Rig, left, border_px: int = BAND_MARGIN_PX) -> float:
    """Volume of the material the measurable pixels look through (straight-down rig only).

    A pixel's frustum holds the material between the surface it sees and the
    floor along its ray; left of the optical centre a column's lower part
    projects nearer the centre than its top, so the measurable part of a
    column at X is where it lies below Z* (u(Z*) = the band's first column)."""
    X, Y = tare.coords()
    z_near = rig.height_m * (1 - WORK_HEIGHT_FRACTION)
    u_b = rig.f_px * rig.baseline_m / z_near + border_px
    k = (u_b - left.K[0, 2]) / rig.f_px                       # (X - Cx) / (Cz - Z) at the band's edge
    dx = X - left.C[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        z_star = np.where(dx < 0, left.C[2] - dx / k, np.inf) if k < 0 else np.full(X.shape, np.inf)
    top = np.minimum(load.z, z_star)
    seen = _in_view(left, np.stack([X, Y, np.minimum(load.z, top)], -1), border_px)
    return float((np.clip(top - tare.z, 0, None).astype(np.float64) * seen).sum() * tare.cell ** 2)


def generate_band(seed: int, out, ss: int = 2) -> dict:
    spec, surfaces, desc = band_scene(seed)

    def extra(tare, load, left, right):
        t = extra_truth(desc, spec.rig)(tare, load, left, right)
        t["volume_measurable_m3"] = measurable_truth(tare, load, spec.rig, left)
        return t
    return render_scene(spec, surfaces, out, ss=ss, extra_truth=extra)
