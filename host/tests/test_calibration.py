"""Calibration: real pairs against the plain OpenCV run, synthetic rigs
against their known truth, corrupted views rejected with their reason."""

import json
import pathlib

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from stereoweigh.calib.boards import Board
from stereoweigh.calib.stereo import View, calibrate
from stereoweigh.cli import main
from stereoweigh.sim.board_render import render_rig_views
from stereoweigh.sim.rigs import RIGS, calibration_errors

ROOT = pathlib.Path(__file__).resolve().parents[2]
CHESS = ROOT / "tests" / "data" / "calib" / "chessboard_9x6"
N_VIEWS = 20  # as the random rigs (tools/bench calib); with 15 the lab rig's rotation came out at 0.055 deg

# The calibration targets (docs/host-tools.md): focal length and baseline to 0.2 %, principal point to
# 1 px, rotation to 0.05 deg.
F_REL, PP_PX, B_REL, ROT_DEG = 0.002, 1.0, 0.002, 0.05


def test_classic_pairs_beat_the_plain_opencv_run_and_the_report_is_written(tmp_path):
    out, rep = tmp_path / "calib.yml", tmp_path / "report"
    r = CliRunner().invoke(main, ["calibrate", str(CHESS), "--board", "chessboard:9x6:0.025", "--out", str(out),
                                  "--report", str(rep)])
    assert r.exit_code == 0, r.output
    fs = cv2.FileStorage(str(out), cv2.FILE_STORAGE_READ)
    rms = fs.getNode("rms_px").real()
    per_view = fs.getNode("per_view_errors").mat()
    assert fs.getNode("K1").mat().shape == (3, 3) and fs.getNode("D1").mat().shape == (1, 5)
    assert fs.getNode("T").mat().shape == (3, 1)
    reference = json.loads((CHESS / "meta.json").read_text())["reference_result"]["stereo_rms_px"]
    assert rms < 0.40 and rms < reference, rms
    assert per_view.shape == (14, 2)
    print(f"chessboard_9x6: stereo RMS {rms:.3f} px (plain OpenCV {reference} px)")
    print("\n".join(line for line in r.output.splitlines() if line.startswith(("model:", "uncertainty:"))))
    # every parameter's standard deviation, and the two the volume's budget reads
    for key, shape in (("K1_std", (1, 4)), ("D1_std", (1, 5)), ("K2_std", (1, 4)), ("D2_std", (1, 5)),
                       ("R_std_deg", (1, 3)), ("T_std", (1, 3))):
        assert fs.getNode(key).mat().shape == shape, key
    f_std, b_std = fs.getNode("f_rect_std_px").real(), fs.getNode("baseline_std_m").real()
    assert 0 < f_std < 0.01 * fs.getNode("K1").mat()[0, 0] and 0 < b_std < 0.01 * np.linalg.norm(fs.getNode("T").mat())
    assert "uncertainty: f_rect" in r.output
    # the report's pictures exist, have the size drawn and are not blank
    sizes = {"errors.png": (350, 800), "coverage.png": (300, 800), "residuals.png": (450, 600),
             "rectified.png": (480, 1280)}
    for name, (h, w) in sizes.items():
        img = cv2.imread(str(rep / name), cv2.IMREAD_GRAYSCALE)
        assert img is not None, name
        assert img.shape == (h, w), (name, img.shape)
        assert img.std() > 10, f"{name} is blank"
    assert all(n in (rep / "index.html").read_text() for n in sizes)


@pytest.fixture(scope="module")
def rendered():
    cache = {}

    def get(name, n=N_VIEWS):
        if name not in cache:
            rig, spec, deform = RIGS[name]
            board = Board.parse(spec)
            cache[name] = (rig, board, render_rig_views(rig, board, n, seed=3, deform=deform))
        return cache[name]
    return get


@pytest.fixture(scope="module")
def calibrated(rendered):
    """The calibration of each rendered rig's views, computed once for the tests that read it."""
    cache = {}

    def get(name):
        if name not in cache:
            rig, board, views = rendered(name)
            cache[name] = calibrate(board, [View(str(i), l, r) for i, (l, r) in enumerate(views)])
        return cache[name]
    return get


def errors(res, rig):
    """(focal length, principal point, baseline, rotation) errors: relative, px, relative, degrees."""
    e = calibration_errors(res.K1, res.D1, res.K2, res.D2, res.R, res.T, rig)
    return e["f_pct"] / 100, e["pp_px"], e["b_pct"] / 100, e["rot_deg"]


@pytest.mark.parametrize("name", ["lab", "wide-k1-0.3", "board-error-1mm"])
def test_calibration_recovers_the_truth_of_synthetic_rigs(rendered, calibrated, name):
    rig, board, views = rendered(name)
    res = calibrated(name)
    assert not res.rejected, [(v.name, v.reason) for v in res.rejected]
    f, pp, b, ang = errors(res, rig)
    print(f"{name}: f {100 * f:.3f} %, principal point {pp:.2f} px, baseline {100 * b:.3f} %, rotation {ang:.4f} deg, "
          f"RMS {res.rms_px:.3f} px")
    assert f < F_REL and pp < PP_PX and b < B_REL and ang < ROT_DEG


def test_charuco_boards_are_detected_and_calibrate(rendered):
    """ChArUco (OpenCV's aruco module), held to the chessboard's bounds."""
    rig, board, views = rendered("charuco")
    res = calibrate(board, [View(str(i), l, r) for i, (l, r) in enumerate(views)])
    f, pp, b, ang = errors(res, rig)
    print(f"charuco: f {100 * f:.3f} %, pp {pp:.2f} px, baseline {100 * b:.3f} %, rotation {ang:.4f} deg")
    assert f < F_REL and pp < PP_PX and b < B_REL and ang < ROT_DEG


@pytest.mark.parametrize("name, bound_px", [("lab", 0.08), ("charuco", 0.12)])
def test_detected_corners_are_where_the_rendered_board_put_them(rendered, name, bound_px):
    """Every detected corner against its true image position (the rendered pose through the true
    lens). A corner window reaching into a ChArUco board's markers pulled its corners to 0.29 px
    RMS (a chessboard's: 0.045 px)."""
    from stereoweigh.sim.board_render import rig_poses, visible
    rig, board, views = rendered(name)
    obj = board.object_points().astype(np.float64)
    err = []
    for (left, right), ((rl, tl), (rr, tr)) in zip(views, rig_poses(rig, board, len(views), seed=3)):
        for img, cam, rv, tv in ((left, rig.left, rl, tl), (right, rig.right, rr, tr)):
            det = board.detect(img)
            if not visible(cam, board, rv, tv, 0.0):  # a view for the other camera only
                continue
            assert det is not None
            p, _ = cv2.projectPoints(obj[det.ids], np.asarray(rv, float), np.asarray(tv, float), cam.K, cam.D)
            e = np.linalg.norm(det.corners - p.reshape(-1, 2), axis=1)
            if board.kind == "chessboard":  # found from either end: the order is the calibration's to check
                e = min(e, np.linalg.norm(det.corners[::-1] - p.reshape(-1, 2), axis=1), key=lambda a: (a ** 2).sum())
            err.append(e)
    rms = float(np.sqrt((np.concatenate(err) ** 2).mean()))
    print(f"{name}: detected corners {rms:.3f} px RMS from the truth")
    assert rms < bound_px


def test_corrupted_views_are_rejected_with_their_reason_and_change_nothing(rendered, calibrated):
    rig, board, views = rendered("lab")
    clean = [View(str(i), l, r) for i, (l, r) in enumerate(views)]
    l0, r0 = views[0]
    l1, r1 = views[1]
    l2, _ = views[2]
    bad = [
        View("turned", l0, np.ascontiguousarray(np.rot90(r0, 2))),       # wrong corner order in one camera
        View("blurred", cv2.GaussianBlur(l1, (0, 0), 3.0), r1),           # a blurred frame
    ]
    res = calibrate(board, clean + bad)
    reasons = {v.name: v.reason for v in res.rejected}
    assert set(reasons) == {"turned", "blurred"}, reasons
    assert "corner order" in reasons["turned"]
    assert "blurred" in reasons["blurred"]
    f, pp, b, ang = errors(res, rig)
    assert f < F_REL and pp < PP_PX and b < B_REL and ang < ROT_DEG
    ref = calibrated("lab")  # the clean views alone
    assert abs(res.K1[0, 0] - ref.K1[0, 0]) < 1e-6 * ref.K1[0, 0]  # the same views were used
    # a view of the left camera only is used for the left camera's intrinsics, and says so
    one = View("one-camera", l2, np.full_like(l2, 150))
    res = calibrate(board, [View(str(i), l, r) for i, (l, r) in enumerate(views)] + [one])
    assert one.reason == "" and "left camera only" in one.note and "right image" in one.note
    assert np.isfinite(one.error_px[0]) and np.isnan(one.error_px[1])
    assert res.K1[0, 0] != ref.K1[0, 0]
    # the rig from each camera's own views with the intrinsics kept: the rotation is no longer
    # refined with them (0.048 deg refined, 0.054 kept on this rig), held to twice its target
    f, pp, b, ang = errors(res, rig)
    assert f < F_REL and pp < PP_PX and b < B_REL and ang < 2 * ROT_DEG


def test_bad_board_specs_get_one_clear_sentence(tmp_path):
    r = CliRunner().invoke(main, ["calibrate", str(CHESS), "--board", "chess:9x6", "--out", str(tmp_path / "c.yml")])
    assert r.exit_code == 2 and "expected chessboard:COLSxROWS:SQUARE_M" in r.output


def _rig_seed():
    """A random rig per run (stereoweigh.sim.rigs.random_rig), printed; SW_CALIB_SEED replays one."""
    import os
    import secrets
    seed = int(os.environ.get("SW_CALIB_SEED") or secrets.randbelow(2**31))
    print(f"\nrandom rig: SW_CALIB_SEED={seed}")
    return seed


def _pp_error(res, rig):
    return max(abs(res.K1[0, 2] - rig.left.K[0, 2]), abs(res.K1[1, 2] - rig.left.K[1, 2]),
               abs(res.K2[0, 2] - rig.right.K[0, 2]), abs(res.K2[1, 2] - rig.right.K[1, 2]))


def test_the_model_is_chosen_by_views_left_out_of_the_fit():
    """One random rig, its board true and printed 0.4 % too wide (0.2 % too short): held-out views choose plain calibration
    for the true board (releasing its shape gives freedom that the principal point takes) and
    release-object for the distorted one (plain calibration then bends the lens to fit the board).
    One ray per pixel (the choice does not depend on it; the CI budget does)."""
    from stereoweigh.sim.board_render import BoardDeformation
    from stereoweigh.sim.rigs import random_rig
    seed = _rig_seed()
    rig, spec, _ = random_rig(seed, "chessboard")
    board = Board.parse(spec)
    for amp, want in ((0.0, "plain"), (0.004, "release-object")):
        views = render_rig_views(rig, board, 16, seed=seed % 997 + 1, deform=BoardDeformation(stretch=(amp, -amp / 2), bow_m=0.1 * amp, seed=seed), ss=1)
        res = calibrate(board, [View(str(i), l, r) for i, (l, r) in enumerate(views)])
        held = res.model["heldout_rms_px"]
        print(f"board stretched {100 * amp:.1f} %: held out {held}, chose {res.model['chosen']}, "
              f"principal point {_pp_error(res, rig):.2f} px")
        assert res.model["model"].release == (want == "release-object"), held
        if amp == 0:
            _assert_the_deviations_cover_the_errors(res, rig)


def _assert_the_deviations_cover_the_errors(res, rig):
    """The jackknife's standard deviations against the true rig: f_rect within 4 sigma, the baseline
    within 4 sigma and 0.05 % (one rig per run is checked for a deviation far too small; on six rigs
    f_rect was within 1.5 sigma on all, the baseline within 2 sigma on four and at 2.4 and 4.3 sigma
    on two, 0.03 % and 0.06 %: what every view shares, the jackknife cannot see)."""
    from stereoweigh.calib.stereo import rectified_focal
    s = res.std
    f_err = rectified_focal(res.K1, res.D1, res.K2, res.D2, res.size) - rectified_focal(
        rig.left.K, rig.left.D, rig.right.K, rig.right.D, res.size)
    b_err = float(np.linalg.norm(res.T) - np.linalg.norm(rig.T))
    print(f"f_rect error {f_err:+.3f} px, std {s['f_rect_px'][0]:.3f}; baseline error {1e6 * b_err:+.1f} um, "
          f"std {1e6 * s['baseline_m'][0]:.1f}")
    assert abs(f_err) <= 4 * s["f_rect_px"][0] + 0.02
    assert abs(b_err) <= 4 * s["baseline_m"][0] + 5e-4 * float(np.linalg.norm(rig.T))


def test_sim_boards_writes_pairs_the_truth_and_the_board(tmp_path):
    """`stereoweigh sim boards --random SEED`: pairs `calibrate` reads, the rig's truth and its board."""
    from stereoweigh.calib.pairs import find_pairs
    from stereoweigh.sim.rigs import random_rig
    seed = _rig_seed()
    r = CliRunner().invoke(main, ["sim", "boards", "--random", str(seed), "--views", "2", "--rays", "1",
                                  "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    views, problems = find_pairs(tmp_path)
    assert len(views) == 2 and not problems, problems
    rig, spec, _ = random_rig(seed, "chessboard")
    assert (tmp_path / "board.txt").read_text().strip() == spec
    board = Board.parse(spec)
    assert board.detect(views[0].left) is not None and board.detect(views[0].right) is not None
    fs = cv2.FileStorage(str(tmp_path / "truth_calib.yml"), cv2.FILE_STORAGE_READ)
    assert np.allclose(fs.getNode("K1").mat(), rig.left.K) and np.allclose(fs.getNode("T").mat().ravel(), rig.T)
    assert views[0].left.shape == (rig.left.size[1], rig.left.size[0])


def test_views_that_miss_the_image_corners_are_reported(monkeypatch):
    """A lens model is extrapolated where no corner was seen: with every board at the centre the
    calibration says so, in the model line and as a warning, and the held-out views still choose
    between k3 estimated and held at 0."""
    import stereoweigh.sim.board_render as br
    rig, spec, deform = RIGS["wide-k1-0.3"]
    board = Board.parse(spec)
    monkeypatch.setattr(br, "PLACES", ((0.5, 0.5),))
    views = render_rig_views(rig, board, 8, seed=4, deform=deform, ss=1)
    res = calibrate(board, [View(str(i), l, r) for i, (l, r) in enumerate(views)])
    assert res.model["k3"].startswith("extrapolated") and "corner cell" in res.model["k3"], res.model
    assert any("extrapolated to the image corners" in w for w in res.coverage["warnings"])
    assert set(res.model["heldout_rms_px"]) == {"plain", "plain-no-k3", "release-object", "release-object-no-k3"}
    assert (res.D1[4] == 0) == res.model["chosen"].endswith("no-k3")
