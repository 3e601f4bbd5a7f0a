"""Rectified pairs of what a matcher is not tuned on: weak texture, thin structures, fog.

A scene is a stack of layers, each a surface seen by the left camera:
its disparity field d(x, y) and a mask in the left image's coordinates, a
texture (a band-limited function of the left position, so both views
sample the same surface) and its shading (mean, contrast). The left pixel
sees the front-most layer (largest disparity) whose mask covers it; the
right pixel u sees, of every layer, the point x with x - d(x, y) = u,
and again the front-most that is there. The truth is the front-most
layer's disparity at the left pixel centre; a left pixel is occluded when
the right camera sees a nearer layer where it looks for it. Pixels
integrate over their footprint (ss x ss box supersampling); sensor noise,
fog (a veil that grows with depth) and vignetting (each camera its own)
are applied to the rendered radiance, not to the truth.

The kinds (`KINDS`), each drawn at random from a seed:

- dark_fill: a dark, matte heap whose texture is a few grey levels deep,
  under sensor noise of the same size (wet coal, dark fines).
- steel_wall: smooth painted or steel walls slanting away (a hopper's) with
  a specular highlight that moves between the views, a textured fill below.
- rods: thin rods and wires (2-6 px) in front of a far textured background,
  some horizontal (uniform along the epipolar line), some of the
  background's own contrast.
- cloth: a large, weakly textured cloth (the Middlebury 2005 case) with
  thin textured objects in front of it.
- fog: a textured heap behind a veil that thickens with depth, vignetting
  that differs between the cameras.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .stereo_pair import terrain
from .texture import Texture

Field = Callable[[np.ndarray, np.ndarray], np.ndarray]
KINDS = ("dark_fill", "steel_wall", "rods", "cloth", "fog")
SIZE = (640, 480)  # about Middlebury 2005 and 2006 at half size


@dataclass
class Layer:
    disparity: Field                # d(x, y) in left coordinates; |dd/dx| < 1
    mask: Field                     # True where the layer exists (left coordinates)
    texture: Field                  # radiance pattern at the left position, about [-1, 1]
    mean: float = 128.0
    contrast: float = 40.0


@dataclass
class HardPair:
    kind: str
    left: np.ndarray                # uint8
    right: np.ndarray               # uint8
    gt: np.ndarray                  # float32 disparity at the left pixel centres
    occluded: np.ndarray            # bool: not seen by the right camera
    ndisp: int                      # a search range that covers the truth: [0, ndisp)


def _everywhere(x, y):
    return np.ones(np.broadcast(x, y).shape, bool)


def _invert_row(d: Field, width: int, y: float, u: np.ndarray) -> np.ndarray:
    """On row y, the left position x with x - d(x, y) = u (d's slope under 1 keeps it monotonic)."""
    reach = 128  # beyond the right border: the right view's last columns see x up to width + d
    xf = np.linspace(-16.0, width + reach, (width + reach + 16) * 8 + 1)
    return np.interp(u, xf - d(xf, np.full_like(xf, y)), xf)


def _front(layers, values_at):
    """Radiance and disparity of the front-most layer, with values_at(layer) -> (covered, disparity, radiance)."""
    best_d = best_v = None
    for L in layers:
        covered, d, v = values_at(L)
        if best_d is None:
            best_d = np.where(covered, d, -np.inf)
            best_v = np.where(covered, v, 0.0)
            continue
        nearer = covered & (d > best_d)
        best_d = np.where(nearer, d, best_d)
        best_v = np.where(nearer, v, best_v)
    return best_v, best_d


def _left_values(L: Layer, x, y):
    return L.mask(x, y), L.disparity(x, y), L.mean + L.contrast * L.texture(x, y)


def _right_values(L: Layer, width: int, ys, u):
    x = np.stack([_invert_row(L.disparity, width, y, u) for y in ys])
    yy = np.broadcast_to(ys[:, None], x.shape)
    return L.mask(x, yy), L.disparity(x, yy), L.mean + L.contrast * L.texture(x, yy)


def render_layers(layers, width: int, height: int, ss: int = 2):
    """Radiance of both views, the truth and the occlusion mask of a layer stack."""
    offs = (np.arange(ss) + 0.5) / ss - 0.5
    xs = np.arange(width, dtype=np.float64)
    left = np.zeros((height, width))
    right = np.zeros((height, width))
    for oy in offs:
        ys = np.arange(height, dtype=np.float64) + oy
        yy = np.broadcast_to(ys[:, None], (height, width))
        for ox in offs:
            xx = np.broadcast_to((xs + ox)[None, :], (height, width))
            left += _front(layers, lambda L: _left_values(L, xx, yy))[0]
            right += _front(layers, lambda L: _right_values(L, width, ys, xs + ox))[0]
    left /= ss * ss
    right /= ss * ss
    gy, gx = np.mgrid[0:height, 0:width].astype(np.float64)
    _, gt = _front(layers, lambda L: (L.mask(gx, gy), L.disparity(gx, gy), 0.0))
    # occluded: at u = x - gt the right camera sees a nearer layer
    _, seen_d = _front(layers, lambda L: _right_values(L, width, np.arange(height, dtype=np.float64), xs)[:2] + (0.0,))
    u = gx - gt
    ui = np.clip(np.rint(u).astype(int), 0, width - 1)
    d_there = np.take_along_axis(seen_d, ui, axis=1)
    occluded = (u < 0) | (u > width - 1) | (d_there > gt + 0.5)
    return left, right, gt.astype(np.float32), occluded


def _sensor(radiance, rng, noise_sigma, vignetting=0.0, centre=(0.5, 0.5)):
    h, w = radiance.shape
    if vignetting > 0:
        gy, gx = np.mgrid[0:h, 0:w]
        r2 = ((gx - centre[0] * w) ** 2 + (gy - centre[1] * h) ** 2) / ((w / 2) ** 2 + (h / 2) ** 2)
        radiance = radiance * (1 - vignetting * r2)
    img = radiance + rng.normal(0, 1, radiance.shape) * noise_sigma
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def _tex(rng, max_period=40.0, min_period=3.0, n=40) -> Texture:
    return Texture(int(rng.integers(2**31)), n_waves=n, min_period_px=min_period, max_period_px=max_period)


def _rod_mask(rng, width, height, n, horizontal_share):
    """n straight rods of 2-6 px across the view; some near horizontal."""
    rods = []
    for _ in range(n):
        horiz = rng.uniform() < horizontal_share
        ang = rng.uniform(-0.15, 0.15) + (0.0 if horiz else np.pi / 2 + rng.uniform(-0.6, 0.6))
        cx, cy = rng.uniform(0.15, 0.85) * width, rng.uniform(0.15, 0.85) * height
        rods.append((np.cos(ang), np.sin(ang), cx, cy, rng.uniform(1.0, 3.0)))

    def mask(x, y):
        m = np.zeros(np.broadcast(x, y).shape, bool)
        for c, s, cx, cy, half in rods:
            m |= np.abs(-(x - cx) * s + (y - cy) * c) < half
        return m
    return mask


def _heap(rng, w, h, lo, hi) -> Field:
    return terrain(w, h, lo, hi, seed=int(rng.integers(2**31)))


def _dark_fill(rng, w, h):
    tex = _tex(rng, max_period=rng.uniform(15, 40))
    layer = Layer(_heap(rng, w, h, rng.uniform(8, 20), rng.uniform(40, 70)), _everywhere, tex,
                  mean=rng.uniform(18, 35), contrast=rng.uniform(2.0, 4.0))
    return [layer], {"noise_sigma": rng.uniform(1.0, 2.0), "vignetting": rng.uniform(0.1, 0.4)}


def _steel_wall(rng, w, h):
    d_far, d_near = rng.uniform(10, 25), rng.uniform(45, 70)
    split = rng.uniform(0.35, 0.6) * w
    slope = (d_near - d_far) / w * rng.uniform(0.6, 1.0)
    wall = lambda x, y: d_near - slope * x + 0.0 * y  # noqa: E731  a wall slanting away to the right
    smooth = _tex(rng, max_period=rng.uniform(80, 200), min_period=30, n=12)
    fill_tex = _tex(rng)
    fill_d = _heap(rng, w, h, d_far, d_far + rng.uniform(3, 10))
    layers = [Layer(fill_d, _everywhere, fill_tex, mean=rng.uniform(70, 120), contrast=rng.uniform(20, 40)),
              Layer(wall, lambda x, y: x < split, smooth, mean=rng.uniform(90, 160), contrast=rng.uniform(1.5, 4.0))]
    return layers, {"noise_sigma": rng.uniform(0.8, 1.5), "highlight": (rng.uniform(0.1, 0.3) * w, rng.uniform(0.2, 0.8) * h,
                                                                        rng.uniform(15, 40), rng.uniform(30, 80), rng.uniform(4, 12))}


def _rods(rng, w, h):
    bg_tex, rod_tex = _tex(rng), _tex(rng, max_period=12)
    bg = Layer(_heap(rng, w, h, rng.uniform(5, 12), rng.uniform(15, 25)), _everywhere, bg_tex,
               mean=rng.uniform(90, 140), contrast=rng.uniform(25, 40))
    d_rod = rng.uniform(45, 75)
    rod = Layer(lambda x, y: d_rod + 0.0 * x, _rod_mask(rng, w, h, int(rng.integers(4, 9)), 0.35), rod_tex,
                mean=rng.uniform(60, 200), contrast=rng.uniform(10, 40))
    return [bg, rod], {"noise_sigma": rng.uniform(0.8, 1.5)}


def _cloth(rng, w, h):
    cloth = Layer(_heap(rng, w, h, rng.uniform(8, 15), rng.uniform(20, 30)), _everywhere,
                  _tex(rng, max_period=rng.uniform(30, 80), min_period=6), mean=rng.uniform(40, 90), contrast=rng.uniform(2.5, 5.0))
    d_obj = rng.uniform(40, 70)
    things = Layer(lambda x, y: d_obj - 0.02 * (y - h / 2), _rod_mask(rng, w, h, int(rng.integers(3, 7)), 0.2), _tex(rng),
                   mean=rng.uniform(100, 180), contrast=rng.uniform(25, 45))
    return [cloth, things], {"noise_sigma": rng.uniform(1.0, 1.8), "vignetting": rng.uniform(0.0, 0.3)}


def _fog(rng, w, h):
    heap = Layer(_heap(rng, w, h, rng.uniform(6, 15), rng.uniform(35, 60)), _everywhere, _tex(rng),
                 mean=rng.uniform(80, 130), contrast=rng.uniform(20, 35))
    return [heap], {"noise_sigma": rng.uniform(1.0, 1.5), "fog": (rng.uniform(0.3, 0.7), rng.uniform(150, 220)),
                    "vignetting": rng.uniform(0.2, 0.5), "vignetting_right_shift": rng.uniform(-0.08, 0.08)}


MAKERS = {"dark_fill": _dark_fill, "steel_wall": _steel_wall, "rods": _rods, "cloth": _cloth, "fog": _fog}


def _highlight(img, cx, cy, radius, peak):
    h, w = img.shape
    gy, gx = np.mgrid[0:h, 0:w]
    return img + peak * np.exp(-((gx - cx) ** 2 + (gy - cy) ** 2) / (2 * radius**2))


def _fogged(img, d, strength, airlight, d_far):
    """Koschmieder's veil, I t + A (1 - t) with t = exp(-beta z): depth z ~ 1/d, beta such that the
    farthest surface (disparity d_far) keeps 1 - strength of its radiance."""
    t = np.exp(np.log(1 - strength) * d_far / np.maximum(d, 1e-3))
    return img * t + airlight * (1 - t)


def scene_layers(kind: str, seed: int, size=SIZE):
    """The layers and the look (noise, fog, highlight, vignetting) of a pair, and the generator
    that draws its noise."""
    rng = np.random.default_rng(seed)
    layers, look = MAKERS[kind](rng, *size)
    return layers, look, rng


def hard_pair(kind: str, seed: int, size=SIZE, ss: int = 2) -> HardPair:
    """A pair of the given kind, drawn from seed (see the module's doc)."""
    layers, look, rng = scene_layers(kind, seed, size)
    w, h = size
    left, right, gt, occluded = render_layers(layers, w, h, ss)
    if "highlight" in look:  # a specular highlight is where the reflection is, not on the surface: it moves
        cx, cy, r, peak, shift = look["highlight"]
        left, right = _highlight(left, cx, cy, r, peak), _highlight(right, cx - shift, cy, r, peak)
    if "fog" in look:
        strength, air = look["fog"]
        far = float(gt.min())
        left = _fogged(left, gt, strength, air, far)
        right = _fogged(right, _right_truth(gt, occluded), strength, air, far)  # the same point's depth
    noise = look["noise_sigma"]
    vig = look.get("vignetting", 0.0)
    shift = look.get("vignetting_right_shift", 0.0)
    left8 = _sensor(left, rng, noise, vig)
    right8 = _sensor(right, rng, noise, vig, centre=(0.5 + shift, 0.5))
    ndisp = int(np.ceil((float(gt.max()) + 8) / 16) * 16)
    return HardPair(kind, left8, right8, gt, occluded, ndisp)


def _right_truth(gt, occluded):
    """The disparity seen by each right pixel, splatted from the left's unoccluded truth (holes by the row's nearest)."""
    h, w = gt.shape
    out = np.full((h, w), np.nan)
    gy, gx = np.mgrid[0:h, 0:w]
    u = np.rint(gx - gt).astype(int)
    ok = ~occluded & (u >= 0) & (u < w)
    out[gy[ok], u[ok]] = gt[ok]
    for y in range(h):
        row = out[y]
        bad = np.isnan(row)
        if bad.all():
            row[:] = gt[y].mean()
        elif bad.any():
            idx = np.flatnonzero(~bad)
            row[bad] = np.interp(np.flatnonzero(bad), idx, row[idx])
    return out
