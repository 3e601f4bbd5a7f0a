"""Image pairs in a folder: left*/right* with matching suffixes (left01.jpg/right01.jpg, left_07.png/right_07.png)."""

from __future__ import annotations

import pathlib
import re

import cv2

from .stereo import View

EXT = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm"}


def find_pairs(d: pathlib.Path) -> tuple[list[View], list[str]]:
    """(views, problems): a left image without its right one is a problem, named."""
    lefts, rights = {}, {}
    for p in sorted(d.iterdir()):
        if p.suffix.lower() not in EXT:
            continue
        m = re.fullmatch(r"(left|right)(.*)", p.stem, re.IGNORECASE)
        if m:
            (lefts if m[1].lower() == "left" else rights)[m[2] + p.suffix.lower()] = p
    problems = [f"{lefts[k].name} has no right image" for k in lefts if k not in rights]
    problems += [f"{rights[k].name} has no left image" for k in rights if k not in lefts]
    views = []
    for k in sorted(set(lefts) & set(rights)):
        l, r = cv2.imread(str(lefts[k]), cv2.IMREAD_GRAYSCALE), cv2.imread(str(rights[k]), cv2.IMREAD_GRAYSCALE)
        if l is None or r is None:
            problems.append(f"{lefts[k].name}/{rights[k].name}: cannot read")
            continue
        views.append(View(lefts[k].stem[4:].lstrip("_-") or lefts[k].stem, l, r))
    return views, problems
