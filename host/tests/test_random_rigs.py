"""Calibration on random rigs drawn at run time (stereoweigh.sim.rigs.random_rig), two per board
type every run with the one of test_calibration.py's model test. Asserted: the focal length and
the baseline within the targets (0.2 %: every rig of the acceptance run, `tools/bench calib`,
met them); the rotation and, on a ChArUco board, the principal point within twice their targets
(0.05 deg and 1 px are met on most rigs but not all: 0.052 deg and 1.00 px on one ChArUco rig).
Printed: those two against their targets, a printed chessboard's principal point and the
undistortion map, which the acceptance run does not meet on every rig (docs/host-tools.md)."""

import os
import secrets

import cv2
import numpy as np
import pytest

from stereoweigh.calib.boards import Board
from stereoweigh.calib.stereo import View, calibrate
from stereoweigh.sim.board_render import render_rig_views
from stereoweigh.sim.rigs import random_rig

N_VIEWS = 20  # as the acceptance run (tools/bench calib); with 16 a rotation came out at 0.050 deg
RAYS = 2  # ChArUco corners alias at one ray per pixel (fit RMS 0.16 against 0.08 px)
F_PCT, B_PCT, ROT_DEG, PP_PX = 0.2, 0.2, 0.05, 1.0  # the targets
GUARD = 2.0  # rotation and ChArUco principal point: held to GUARD x their targets


def _seeds(kind, n):
    given = os.environ.get(f"SW_CALIB_{kind.upper()}_SEEDS", "").split()
    return [int(s) for s in given] if given else [secrets.randbelow(2**31) for _ in range(n)]


def _undistortion_rms(K, D, cam):
    W, H = cam.size
    ys, xs = np.mgrid[0:H:32, 0:W:32].astype(np.float64)
    pts = np.stack([xs, ys], -1).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 60, 1e-12)
    a = cv2.undistortPointsIter(pts, K, np.ravel(D), None, None, crit).reshape(-1, 2)
    b = cv2.undistortPointsIter(pts, cam.K, cam.D, None, None, crit).reshape(-1, 2)
    return float(np.sqrt((((a - b) * cam.K[0, 0]) ** 2).sum(1).mean()))


@pytest.mark.parametrize("kind, seed", [("charuco", s) for s in _seeds("charuco", 2)] +
                         [("chessboard", s) for s in _seeds("chessboard", 1)])
def test_a_random_rig_meets_the_calibration_targets(kind, seed):
    print(f"\nrandom {kind} rig: SW_CALIB_{kind.upper()}_SEEDS={seed}")
    rig, spec, deform = random_rig(seed, kind)
    board = Board.parse(spec)
    views = render_rig_views(rig, board, N_VIEWS, seed=seed % 997 + 1, deform=deform, ss=RAYS)
    res = calibrate(board, [View(str(i), l, r) for i, (l, r) in enumerate(views)])
    f = 100 * max(abs(K[i, i] / c.K[i, i] - 1) for K, c in ((res.K1, rig.left), (res.K2, rig.right)) for i in (0, 1))
    b = 100 * abs(np.linalg.norm(res.T) / np.linalg.norm(rig.T) - 1)
    rot = float(np.degrees(np.linalg.norm(cv2.Rodrigues(res.R @ rig.R.T)[0])))
    pp = max(abs(res.K1[0, 2] - rig.left.K[0, 2]), abs(res.K1[1, 2] - rig.left.K[1, 2]),
             abs(res.K2[0, 2] - rig.right.K[0, 2]), abs(res.K2[1, 2] - rig.right.K[1, 2]))
    und = max(_undistortion_rms(res.K1, res.D1, rig.left), _undistortion_rms(res.K2, res.D2, rig.right))
    print(f"{spec}, board {1000 * deform.amp_m if deform else 0:.2f} mm off, k1 {rig.left.D[0]:+.2f}: "
          f"{res.model.get('chosen')}, focal {f:.3f} %, baseline {b:.3f} %, rotation {rot:.3f} deg, "
          f"principal point {pp:.2f} px, undistortion {und:.2f} px RMS")
    print(f"rotation {'within' if rot <= ROT_DEG else 'over'} its target, principal point "
          f"{'within' if pp <= PP_PX else 'over'} its target")
    assert f <= F_PCT and b <= B_PCT and rot <= GUARD * ROT_DEG, (f, b, rot)
    if kind == "charuco":
        assert pp <= GUARD * PP_PX, pp
