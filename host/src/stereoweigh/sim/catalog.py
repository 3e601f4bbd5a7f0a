"""The named scenes that the volume tests, the benchmarks and the demo use.

They span the box's working range: camera heights 0.8-2.5 m,
baselines 0.06-0.15 m, volumes from 3 litres to 2 m^3, flat floors and
hoppers, tilted mounts, the weighing paper's lab geometry (1 m, f ~ 1125 px,
B ~ 0.12 m, 3-8 litres) and a small heap on a large empty floor. The camera
height of each is nudged so that the floor under the optical centre never
sits on a whole-pixel disparity (a floor at 66.67 px is where cost-curve
fits fail; one at 67.00 would hide that).
"""

from __future__ import annotations

import hashlib
import json
import math
import pathlib
from dataclasses import asdict, replace

from .once import made_once
from .scene import Rig, SceneSpec, generate

W, H = 720, 576  # small enough for the tests to render fast
# The IMX296's native size. Scenes with the camera 2 m or more above the
# floor use it: a box mounted that high is built with its full sensor (at
# 720 px a 2.2 m mount resolves 5.8 cm of depth per pixel of disparity,
# which no one would choose), and at 720 px those scenes measured up to
# -1.96 % where at 1456 px they measure within 0.65 %.
SENSOR = (1456, 1088)
FAR_M = 2.0


def _rig(height, baseline, hfov_deg, tilt=0.0, roll=0.0, width=W, height_px=H, f=None):
    f = f or (width / 2) / math.tan(math.radians(hfov_deg / 2))
    return Rig(height_m=height, baseline_m=baseline, f_px=f, width=width, height=height_px, tilt_deg=tilt, roll_deg=roll)


def rectified_f(rig: Rig) -> float:
    """The rectified focal length the firmware will choose (see rectification.cpp)."""
    f = min(rig.f_px, rig.f_px * rig.f_right_scale)
    k1 = min(rig.k1, rig.k1 * 1.05)
    if k1 < 0:
        f *= 1 + k1 * (rig.width**2 + rig.height**2) / (4 * f * f)
    return f


def fractional_height(rig: Rig, lo=0.25, hi=0.75) -> Rig:
    """Nudge the camera height until the floor's disparity has a fractional part in [lo, hi]."""
    h = rig.height_m
    for _ in range(200):
        d = rectified_f(replace(rig, height_m=h)) * rig.baseline_m / (h / math.cos(math.radians(rig.tilt_deg)))
        if lo <= d - math.floor(d) <= hi:
            return replace(rig, height_m=round(h, 5))
        h *= 1.0007
    return replace(rig, height_m=h)


def scenes() -> dict[str, SceneSpec]:
    s = {
        # the weighing paper's lab: ~1 m, f ~ 1125 px, B ~ 0.12 m, 3-8 litres
        "lab-3l": SceneSpec("pile", 1, _rig(1.0, 0.12, 0, f=1125 * W / 1200), size_m=0.30, height_m=0.085),
        "lab-8l": SceneSpec("pile", 2, _rig(1.0, 0.12, 0, tilt=3.0, f=1125 * W / 1200), size_m=0.40, height_m=0.12),
        "pile-0.8m": SceneSpec("pile", 3, _rig(0.8, 0.06, 60), size_m=0.35, height_m=0.10, stone_mm=8),
        "pile-1.2m-tilt": SceneSpec("pile", 4, _rig(1.2, 0.10, 60, tilt=6.0), size_m=0.55, height_m=0.18),
        "ridge-1.5m": SceneSpec("ridge", 5, _rig(1.5, 0.12, 62, roll=4.0), size_m=0.9, height_m=0.25, stone_mm=16),
        "pile-2.0m": SceneSpec("pile", 6, _rig(2.0, 0.15, 64), size_m=1.4, height_m=0.45, stone_mm=25, cell_mm=2.0),
        "pile-2.5m-2m3": SceneSpec("pile", 7, _rig(2.5, 0.15, 82), size_m=2.4, height_m=1.0, stone_mm=40, cell_mm=2.5),
        "ridge-2.5m-tilt": SceneSpec("ridge", 8, _rig(2.5, 0.14, 70, tilt=8.0), size_m=2.0, height_m=0.55, stone_mm=30, cell_mm=2.5),
        "hopper-1.2m": SceneSpec("hopper", 9, _rig(1.2, 0.10, 62), size_m=0.8, height_m=0.20, stone_mm=14),
        "hopper-1.8m-tilt": SceneSpec("hopper", 10, _rig(1.8, 0.12, 64, tilt=5.0), size_m=1.2, height_m=0.30, stone_mm=20, cell_mm=2.0),
        # a small heap in a large empty hopper: most of the view is empty floor and walls
        "hopper-2.2m-small-heap": SceneSpec("hopper", 11, _rig(2.2, 0.15, 66), size_m=1.8, height_m=0.12, stone_mm=20, cell_mm=2.0),
        "pile-1.6m-fine": SceneSpec("pile", 12, _rig(1.6, 0.09, 60, tilt=2.0), size_m=0.7, height_m=0.16, stone_mm=5),
    }
    out = {}
    for k, v in s.items():
        if v.rig.height_m >= FAR_M:
            r = v.rig
            v = replace(v, rig=replace(r, width=SENSOR[0], height=SENSOR[1], f_px=r.f_px * SENSOR[0] / r.width),
                        cell_mm=min(v.cell_mm, 1.5))
        out[k] = replace(v, rig=fractional_height(v.rig))
    return out


def check_scenes() -> dict[str, SceneSpec]:
    """Scenes for the field check (`stereoweigh check`), apart from the volume catalogue."""
    return {"sphere-0.2m": SceneSpec("sphere", 21, fractional_height(_rig(0.9, 0.12, 0, f=1125 * W / 1200)),
                                     size_m=0.2, height_m=0.2, stone_mm=6)}


def scene_dir(root: pathlib.Path, name: str, spec: SceneSpec, ss: int) -> pathlib.Path:
    # v: the renderer's version; v2 marches in float32 (images within a few
    # grey levels of v1's on <0.3 % of the pixels, the same truth)
    key = hashlib.sha256(json.dumps({"spec": asdict(spec), "ss": ss, "v": 2}, sort_keys=True, default=str).encode()).hexdigest()[:10]
    return pathlib.Path(root) / f"{name}-{key}"


def ensure(root: pathlib.Path, name: str, ss: int = 2) -> pathlib.Path:
    """The scene's folder, rendered once and cached under `root` (a build directory)."""
    spec = {**scenes(), **check_scenes()}[name]
    return made_once(scene_dir(root, name, spec, ss), lambda d: generate(spec, d, ss=ss))


def ensure_all(root: pathlib.Path) -> list[pathlib.Path]:
    """Every catalogue and check scene under `root`, the largest first (tools/test renders them ahead of pytest)."""
    names = sorted({**scenes(), **check_scenes()}.items(), key=lambda kv: -kv[1].rig.width * kv[1].rig.height)
    return [ensure(root, n) for n, _ in names]
