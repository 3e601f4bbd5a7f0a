"""Stereo calibration with checks: per-camera then stereo calibration,
outlier views rejected with their reason, coverage and rectification checks.

Steps (each reason a view can be rejected is named where it is decided):
1. detect the board in both images (rejected: "board not found in the
   left/right image", "blurred: ..."); ChArUco views keep the corner ids
   both cameras saw;
2. the corner order must agree between the two cameras (rejected: "corner
   order differs between the cameras"), since a chessboard seen turned by
   180 degrees in one camera is found with its corners reversed;
3. per-camera calibrateCamera, then stereoCalibrate refining everything
   (CALIB_USE_INTRINSIC_GUESS);
4. the view with the largest per-view error is rejected while it exceeds
   max(3 x the median, 1 px) ("per-view error ... px"), then 3 again;
5. for a chessboard the model is chosen by what predicts views left out of
   the fit (HOLDOUT_FOLDS folds, each held-out view's pose from solvePnP
   with the fold's intrinsics), not by the RMS of the views fitted:
   release-object calibration (the board's shape estimated too) or plain
   calibrateCamera; both errors go into the report and calib.yml (`model`,
   `heldout_rms_px_release_object`, `heldout_rms_px_plain`);
6. the standard deviation of every parameter by a delete-a-group jackknife
   (JACKKNIFE_GROUPS solves of the chosen model, each without one group of
   views; Efron and Stein, Ann. Statist. 9, 1981): the scatter of what the
   views say, board and detection errors included, not only the fit's
   residual; propagated to the rectified focal length and the baseline
   (`f_rect_std_px`, `baseline_std_m`, which the volume's uncertainty
   budget reads) and written as `*_std` keys.
"""

from __future__ import annotations

import datetime
from dataclasses import dataclass, field

import cv2
import numpy as np

from ..errors import ExitCode, StereoweighError
from .boards import Board, Detection

MIN_VIEWS = 6
BLUR_MIN = 0.2           # corner sharpness (see _sharpness) below this: blurred (sharp: 0.28-0.48, sigma-2 blur: 0.18)
OUTLIER_FACTOR = 3.0
OUTLIER_FLOOR_PX = 1.0
CRIT = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 200, 1e-10)


class CalibrationError(StereoweighError):
    """Too few usable views to calibrate; the message gives each rejection."""

    default_exit = ExitCode.CALIBRATION


@dataclass
class View:
    name: str
    left: np.ndarray
    right: np.ndarray
    det_l: Detection | None = None
    det_r: Detection | None = None
    ids: np.ndarray | None = None
    reason: str = ""        # why it was rejected ("" = used)
    error_px: tuple = (0.0, 0.0)


@dataclass
class Result:
    size: tuple
    K1: np.ndarray
    D1: np.ndarray
    K2: np.ndarray
    D2: np.ndarray
    R: np.ndarray
    T: np.ndarray
    rms_px: float
    views: list
    board: Board
    mono_rms: tuple = (0.0, 0.0)
    rect: dict = field(default_factory=dict)
    coverage: dict = field(default_factory=dict)
    rvecs: list = field(default_factory=list)
    tvecs: list = field(default_factory=list)
    model: dict = field(default_factory=dict)   # the model chosen and the held-out errors that chose it
    std: dict = field(default_factory=dict)     # standard deviations of the parameters (jackknife_std)

    @property
    def used(self):
        return [v for v in self.views if not v.reason]

    @property
    def rejected(self):
        return [v for v in self.views if v.reason]


def _sharpness(gray: np.ndarray, det: Detection) -> float:
    """Mean gradient magnitude at the corners relative to the local contrast:
    about 0.5 for a sharp board, falling as blur spreads the edges."""
    g = gray.astype(np.float32)
    gx, gy = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3) / 8, cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3) / 8
    mag = np.hypot(gx, gy)
    h = max(2, int(det.spacing_px / 3))
    vals = []
    for x, y in det.corners:
        xi, yi = int(round(x)), int(round(y))
        win = g[max(0, yi - h):yi + h + 1, max(0, xi - h):xi + h + 1]
        m = mag[max(0, yi - h):yi + h + 1, max(0, xi - h):xi + h + 1]
        contrast = float(win.max() - win.min())
        if contrast > 10:
            vals.append(float(np.percentile(m, 95)) / contrast)
    return float(np.median(vals)) if vals else 0.0


def _order_agrees(board: Board, a: Detection, b: Detection, ids: np.ndarray) -> bool:
    """The first-to-last corner direction and the row direction point the same way in both images
    (a side-by-side rig sees the board with the same orientation, within far less than 90 degrees)."""
    ia = {int(i): k for k, i in enumerate(a.ids)}
    ib = {int(i): k for k, i in enumerate(b.ids)}
    first, last = int(ids[0]), int(ids[-1])
    va = a.corners[ia[last]] - a.corners[ia[first]]
    vb = b.corners[ib[last]] - b.corners[ib[first]]
    cos = float(va @ vb / (np.linalg.norm(va) * np.linalg.norm(vb) + 1e-9))
    return cos > 0.5


def _points(board: Board, views):
    obj = board.object_points()
    O, L, R = [], [], []
    for v in views:
        ia = {int(i): k for k, i in enumerate(v.det_l.ids)}
        ib = {int(i): k for k, i in enumerate(v.det_r.ids)}
        O.append(obj[v.ids].astype(np.float32))
        L.append(np.array([v.det_l.corners[ia[int(i)]] for i in v.ids], np.float32).reshape(-1, 1, 2))
        R.append(np.array([v.det_r.corners[ib[int(i)]] for i in v.ids], np.float32).reshape(-1, 1, 2))
    return O, L, R


def _view_errors(O, L, R, K1, D1, K2, D2, Rm, T, rvecs, tvecs):
    errs = []
    for o, l, r, rv, tv in zip(O, L, R, rvecs, tvecs):
        pl, _ = cv2.projectPoints(o, rv, tv, K1, D1)
        R2 = Rm @ cv2.Rodrigues(rv)[0]
        pr, _ = cv2.projectPoints(o, cv2.Rodrigues(R2)[0], Rm @ tv.reshape(3) + T.reshape(3), K2, D2)
        errs.append((float(np.sqrt(((pl - l) ** 2).sum(-1).mean())), float(np.sqrt(((pr - r) ** 2).sum(-1).mean()))))
    return errs


HOLDOUT_FOLDS = 4


def _to_nominal_scale(new_obj, nominal) -> np.ndarray:
    """The released board scaled about its first corner so that its corners' RMS distance from
    their centroid is the drawing's. calibrateCameraRO takes the scale from the distance of two
    fixed corners, which a print error of a millimetre over 0.3 m puts 0.3 % off, and the
    baseline with it; the scale of all corners averages the print errors out (seed 22 of the
    random rigs: baseline 0.107 % off with two corners, 0.023 % with all)."""
    new_obj = new_obj.reshape(-1, 3).astype(np.float64)
    nominal = np.asarray(nominal, np.float64).reshape(-1, 3)
    spread = lambda q: np.sqrt(((q - q.mean(0)) ** 2).sum(1).mean())  # noqa: E731
    return (new_obj * (spread(nominal) / spread(new_obj))).astype(np.float32)


def _mono(O, P, size, release, cols):
    """(K, D, board points) of one camera; the board's own shape estimated too when `release`."""
    if release:
        _, K, D, _, _, new_obj = cv2.calibrateCameraRO(O, P, size, cols - 1, None, None)[:6]
        return K, D, _to_nominal_scale(new_obj, O[0])
    _, K, D, _, _ = cv2.calibrateCamera(O, P, size, None, None)
    return K, D, None


def heldout_error(board, views, size, release: bool) -> float:
    """RMS reprojection error (px) of views left out of the fit, over HOLDOUT_FOLDS folds and both
    cameras: each held-out view's pose from solvePnP with the fold's intrinsics (and, released, its
    estimate of the board). What decides the model is how it predicts views it has not seen."""
    O, L, R = _points(board, views)
    idx = np.arange(len(views))
    sq, n = 0.0, 0
    for k in range(HOLDOUT_FOLDS):
        test, train = idx[k::HOLDOUT_FOLDS], np.setdiff1d(idx, idx[k::HOLDOUT_FOLDS])
        for P in (L, R):
            K, D, obj = _mono([O[i] for i in train], [P[i] for i in train], size, release, board.cols)
            for i in test:
                o = obj if obj is not None else O[i]
                ok, rv, tv = cv2.solvePnP(o, P[i], K, D)
                rv, tv = cv2.solvePnPRefineLM(o, P[i], K, D, rv, tv)
                proj, _ = cv2.projectPoints(o, rv, tv, K, D)
                sq += float(((proj - P[i]) ** 2).sum())
                n += len(o)
    return float(np.sqrt(sq / max(1, n)))


def _solve(board, views, size, release: bool):
    O, L, R = _points(board, views)
    if release:
        # Release the object (Strobl & Hirzinger, "More accurate pinhole camera
        # calibration with imperfect planar target", ICCV Workshops 2011): the
        # board's own corner positions are estimated too, keeping the first and
        # the last corner of the first row fixed, then scaled to the drawing by
        # all its corners (_to_nominal_scale). A board printed 1 mm off moved
        # the principal point by 10 px without it.
        fixed = board.cols - 1
        e1, K1, D1, _, _, new_obj = cv2.calibrateCameraRO(O, L, size, fixed, None, None)[:6]
        _, K2, D2, _, _ = cv2.calibrateCamera(O, R, size, None, None)  # a start for the non-planar points
        O = [_to_nominal_scale(new_obj, O[0])] * len(O)
        e2, K2, D2, _, _ = cv2.calibrateCamera(O, R, size, K2, D2, flags=cv2.CALIB_USE_INTRINSIC_GUESS)
    else:
        e1, K1, D1, _, _ = cv2.calibrateCamera(O, L, size, None, None)
        e2, K2, D2, _, _ = cv2.calibrateCamera(O, R, size, None, None)
    rms, K1, D1, K2, D2, Rm, T, _, _, rvecs, tvecs, _ = cv2.stereoCalibrateExtended(
        O, L, R, K1, D1, K2, D2, size, None, None, flags=cv2.CALIB_USE_INTRINSIC_GUESS, criteria=CRIT)
    errs = _view_errors(O, L, R, K1, D1, K2, D2, Rm, T, rvecs, tvecs)
    return dict(rms=float(rms), K1=K1, D1=D1, K2=K2, D2=D2, R=Rm, T=T, mono=(float(e1), float(e2)),
                errs=errs, rvecs=list(rvecs), tvecs=list(tvecs))


JACKKNIFE_GROUPS = 6


def rectified_focal(K1, D1, K2, D2, size) -> float:
    """The rectified focal length as the firmware forms it (rectification.cpp): the smaller fy,
    shrunk for barrel distortion as OpenCV does."""
    w, h = size
    f = np.inf
    for K, D in ((K1, D1), (K2, D2)):
        fc, k1 = float(K[1, 1]), float(np.ravel(D)[0])
        if k1 < 0:
            fc *= 1 + k1 * (w * w + h * h) / (4 * fc * fc)
        f = min(f, fc)
    return f


def _parameters(s, size) -> dict:
    """The quantities whose uncertainty is reported, from one solve."""
    K1, K2 = s["K1"], s["K2"]
    return {"K1": np.array([K1[0, 0], K1[1, 1], K1[0, 2], K1[1, 2]]), "D1": np.ravel(s["D1"])[:5],
            "K2": np.array([K2[0, 0], K2[1, 1], K2[0, 2], K2[1, 2]]), "D2": np.ravel(s["D2"])[:5],
            "R_deg": np.degrees(cv2.Rodrigues(s["R"])[0].ravel()), "T": np.ravel(s["T"]),
            "f_rect_px": np.array([rectified_focal(s["K1"], s["D1"], s["K2"], s["D2"], size)]),
            "baseline_m": np.array([float(np.linalg.norm(s["T"]))])}


def jackknife_std(board, used, size, release: bool) -> dict:
    """Step 6: standard deviations of _parameters, delete-a-group jackknife over the used views.
    Each solve is a whole one (a subset solve started from the full solution stops near it: the
    principal points' deviations came out 3 to 9 times under their errors)."""
    g = min(JACKKNIFE_GROUPS, len(used))
    idx = np.arange(len(used))
    runs = []
    for k in range(g):
        keep = [used[i] for i in np.setdiff1d(idx, idx[k::g])]
        if len(keep) < MIN_VIEWS - 1:
            continue
        runs.append(_parameters(_solve(board, keep, size, release), size))
    if len(runs) < 3:
        return {}
    out = {}
    for key in runs[0]:
        a = np.stack([r[key] for r in runs])
        out[key] = np.sqrt((len(runs) - 1) / len(runs) * ((a - a.mean(0)) ** 2).sum(0))
    return out


def calibrate(board: Board, views: list[View]) -> Result:
    if not views:
        raise CalibrationError("no image pairs")
    size = (views[0].left.shape[1], views[0].left.shape[0])
    for v in views:
        if v.left.shape != views[0].left.shape or v.right.shape != views[0].left.shape:
            v.reason = f"image size {v.left.shape[1]}x{v.left.shape[0]} differs from the first pair's"
            continue
        v.det_l, v.det_r = board.detect(v.left), board.detect(v.right)
        if v.det_l is None or v.det_r is None:
            v.reason = "board not found in the " + ("left and right images" if v.det_l is None and v.det_r is None
                                                    else "left image" if v.det_l is None else "right image")
            continue
        for side, img, det in (("left", v.left, v.det_l), ("right", v.right, v.det_r)):
            sh = _sharpness(img, det)
            if sh < BLUR_MIN:
                v.reason = f"blurred: corner sharpness {sh:.2f} in the {side} image (sharp boards give ~0.4)"
                break
        if v.reason:
            continue
        common = np.intersect1d(v.det_l.ids, v.det_r.ids)
        if len(common) < 8:
            v.reason = f"only {len(common)} corners seen by both cameras"
            continue
        v.ids = common
        if not _order_agrees(board, v.det_l, v.det_r, common):
            v.reason = "corner order differs between the cameras (board found turned in one of them)"
    used, s, model = _choose_model(board, views, size)
    for v, e in zip(used, s["errs"]):
        v.error_px = e
    res = Result(size, s["K1"], s["D1"].reshape(-1)[:5], s["K2"], s["D2"].reshape(-1)[:5], s["R"], s["T"].reshape(3),
                 s["rms"], views, board, s["mono"], rvecs=s["rvecs"], tvecs=s["tvecs"], model=model)
    res.rect = rectification_check(res)
    res.coverage = coverage_check(res)
    res.std = jackknife_std(board, used, size, model["chosen"] == "release-object")
    return res


def _choose_model(board, views, size):
    """Step 5: for a chessboard, release-object or plain, whichever predicts held-out views better
    (a board printed 0.65 mm off needs its shape estimated: 0.06 against 0.59 px held out; a true
    one does not, and releasing it moved a principal point by 0.9 px: 0.057 against 0.054 px)."""
    release = board.kind == "chessboard"
    used, s = _reject_outliers(board, views, size, release)
    model = {"chosen": "release-object" if release else "plain", "heldout_rms_px": {}}
    if not release:
        return used, s, model
    model["heldout_rms_px"] = {m: heldout_error(board, used, size, m == "release-object")
                               for m in ("release-object", "plain")}
    if model["heldout_rms_px"]["plain"] < model["heldout_rms_px"]["release-object"]:
        model["chosen"] = "plain"
        for v in views:  # the outliers of one model are not the other's
            if v.reason.startswith("per-view error"):
                v.reason = ""
        used, s = _reject_outliers(board, views, size, False)
    return used, s, model


def _reject_outliers(board, views, size, release):
    """Solve, reject the worst view while it exceeds the limit (step 4), solve again."""
    while True:
        used = [v for v in views if not v.reason]
        if len(used) < MIN_VIEWS:
            raise CalibrationError(f"only {len(used)} usable views, need {MIN_VIEWS}: " +
                                   "; ".join(f"{v.name}: {v.reason}" for v in views if v.reason))
        s = _solve(board, used, size, release)
        per = [max(e) for e in s["errs"]]
        limit = max(OUTLIER_FACTOR * float(np.median(per)), OUTLIER_FLOOR_PX)
        worst = int(np.argmax(per))
        if per[worst] <= limit:
            break
        used[worst].reason = f"per-view error {per[worst]:.2f} px > {limit:.2f} px (3 x the median or 1 px)"
    return used, s


def rectification_check(r: Result) -> dict:
    """Vertical disparity of the matched corners after rectification (0 for a perfect calibration)."""
    R1, R2, P1, P2, Q, _, _ = cv2.stereoRectify(r.K1, r.D1, r.K2, r.D2, r.size, r.R, r.T, alpha=0)
    dys = []
    O, L, Rr = _points(r.board, r.used)
    for l, rr in zip(L, Rr):
        ul = cv2.undistortPoints(l, r.K1, r.D1, R=R1, P=P1).reshape(-1, 2)
        ur = cv2.undistortPoints(rr, r.K2, r.D2, R=R2, P=P2).reshape(-1, 2)
        dys.append(ul[:, 1] - ur[:, 1])
    dy = np.concatenate(dys)
    return {"mean_abs_dy_px": float(np.abs(dy).mean()), "max_abs_dy_px": float(np.abs(dy).max()),
            "rms_dy_px": float(np.sqrt((dy ** 2).mean())), "R1": R1, "R2": R2, "P1": P1, "P2": P2}


COVERAGE_GRID = (6, 4)


def coverage_check(r: Result) -> dict:
    """Corners over the field of view (a 6x4 grid of cells, per camera) and the spread of board tilts."""
    gx, gy = COVERAGE_GRID
    out = {}
    for side in ("left", "right"):
        hist = np.zeros((gy, gx), int)
        for v in r.used:
            c = (v.det_l if side == "left" else v.det_r).corners
            ix = np.clip((c[:, 0] / r.size[0] * gx).astype(int), 0, gx - 1)
            iy = np.clip((c[:, 1] / r.size[1] * gy).astype(int), 0, gy - 1)
            np.add.at(hist, (iy, ix), 1)
        out[side] = hist
    tilts = [float(np.degrees(np.arccos(abs(cv2.Rodrigues(rv)[0][2, 2])))) for rv in r.rvecs]
    empty = int((out["left"] == 0).sum())
    out["tilts_deg"] = tilts
    out["cells_empty_left"] = empty
    out["warnings"] = []
    if empty:
        out["warnings"].append(f"{empty} of {gx * gy} cells of the left view hold no corner: "
                               "show the board near the edges and corners too")
    if tilts and max(tilts) - min(tilts) < 20:
        out["warnings"].append(f"board tilts span only {max(tilts) - min(tilts):.0f} degrees: tilt it more "
                               "(the focal length is poorly determined without)")
    return out


# calib.yml's names of the standard deviations (FORMATS.md), and whether each is one number:
# K*_std fx fy cx cy (px); D*_std k1 k2 p1 p2 k3; R_std_deg the rotation vector's components;
# T_std (the unit of the square size).
STD_KEYS = {"K1": ("K1_std", False), "D1": ("D1_std", False), "K2": ("K2_std", False), "D2": ("D2_std", False),
            "R_deg": ("R_std_deg", False), "T": ("T_std", False), "f_rect_px": ("f_rect_std_px", True),
            "baseline_m": ("baseline_std_m", True)}


def to_yaml(r: Result, path) -> None:
    """calib.yml as FORMATS.md defines it (T in metres when the square size is in metres)."""
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", int(r.size[0]))
    fs.write("image_height", int(r.size[1]))
    for k, m in (("K1", r.K1), ("D1", r.D1.reshape(1, 5)), ("K2", r.K2), ("D2", r.D2.reshape(1, 5)),
                 ("R", r.R), ("T", r.T.reshape(3, 1))):
        fs.write(k, np.asarray(m, np.float64))
    fs.write("rms_px", float(r.rms_px))
    if r.model:
        fs.write("model", r.model["chosen"])
        for m, e in r.model["heldout_rms_px"].items():
            fs.write("heldout_rms_px_" + m.replace("-", "_"), float(e))
    for k, v in r.std.items():
        name, scalar = STD_KEYS[k]
        fs.write(name, float(v[0]) if scalar else np.asarray(v, np.float64).reshape(1, -1))
    fs.write("per_view_errors", np.array([v.error_px for v in r.used], np.float64).reshape(-1, 2))
    fs.write("board", r.board.spec.replace(":", " ", 1))
    fs.write("created", datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"))
    fs.release()
