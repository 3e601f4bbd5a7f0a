"""Commissioning and service commands against the real daemon (simulated
hardware): tare, check, diag status / snapshot / selftest / watch."""

import json
import shutil

import cv2
import pytest

from conftest import ROOT
from stereoweigh.sim import catalog
from test_appliance import SCENES
from test_service import LossyLink, box, cli, link  # noqa: F401 (fixtures)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    """The lab scene with the hopper empty: the replay camera shows the tare pair."""
    src = catalog.ensure(SCENES, "lab-3l")
    dst = tmp_path_factory.mktemp("empty") / "lab-3l-empty"
    shutil.copytree(src, dst)
    for side in ("left", "right"):
        shutil.copy(dst / "tare" / f"{side}.png", dst / "load" / f"{side}.png")
    return dst


@pytest.fixture(scope="module")
def sphere_scene(tmp_path_factory):
    src = catalog.ensure(SCENES, "sphere-0.2m")
    dst = tmp_path_factory.mktemp("sphere") / "sphere"
    shutil.copytree(src, dst)
    return dst


def test_tare_reports_the_mount_and_is_stored(scene, link, box):  # noqa: F811
    lk = link()
    box(lk, tare_images=False)
    r = cli("tare", "--port", lk.host_path, "--count", "3")
    assert r.returncode == 0, r.stdout + r.stderr
    spec = json.loads((scene / "truth.json").read_text())["spec"]["rig"]
    line = r.stdout.splitlines()[1]
    height = float(line.split("box ")[1].split(" m")[0])
    tilt = float(line.split("tilt ")[1].split(" deg")[0])
    coverage = float(line.split("interest ")[1].split(" %")[0])
    assert abs(height / spec["height_m"] - 1) < 0.005, (height, spec["height_m"])
    assert abs(tilt - spec["tilt_deg"]) < 0.3
    assert coverage > 80
    st = cli("diag", "status", "--port", lk.host_path, "--json")
    assert st.returncode == 0, st.stderr
    assert "tare_missing" not in json.loads(st.stdout)["status_names"]
    log = cli("diag", "log", "--port", lk.host_path, "--verify", "--tail", "0")
    assert log.returncode == 0 and " tare [service]" in log.stdout


def test_check_measures_a_reference_sphere_within_half_a_per_cent(sphere_scene, link, daemon, tmp_path):  # noqa: F811
    from test_appliance import Daemon
    lk = link()
    d = Daemon([str(daemon)], sphere_scene, tmp_path, period=0.0,
               extra={"service": {"device": lk.box_path}, "data_dir": str(tmp_path / "data")})
    try:
        r = cli("check", "--port", lk.host_path, "--sphere", "0.2")
        assert r.returncode == 0, r.stdout + r.stderr
        err = float(r.stdout.split("error ")[1].split(" %")[0])
        print(r.stdout.strip())
        assert abs(err) < 0.5
        # a wrong nominal size is reported as a drift, exit 1
        r = cli("check", "--port", lk.host_path, "--sphere", "0.203")
        assert r.returncode == 1 and "recalibrate" in r.stderr
    finally:
        assert d.stop() == 0


def test_snapshot_selftest_and_status_over_the_service_port(link, box, tmp_path):  # noqa: F811
    lk = link()
    box(lk)  # the lab scene with its load, tare from the configuration
    out = tmp_path / "snap"
    r = cli("diag", "snapshot", "--port", lk.host_path, "--out", out, "--trigger")
    assert r.returncode == 0, r.stdout + r.stderr
    raw = cv2.imread(str(out / "raw_left.png"), cv2.IMREAD_UNCHANGED)
    h, w = raw.shape[:2]
    expect = {"raw_left": (h, w), "raw_right": (h, w), "rectified": (h, 2 * w), "disparity": (h, w), "height": (h, w)}
    for name, shape in expect.items():
        img = cv2.imread(str(out / f"{name}.png"), cv2.IMREAD_UNCHANGED)
        assert img is not None and img.shape[:2] == shape, name
        assert img.std() > 5, f"{name} is blank"
    disp = cv2.imread(str(out / "disparity.png"))
    assert (disp.reshape(-1, 3).max(1) > 0).mean() > 0.7  # mostly known disparities, in colour
    st = cli("diag", "selftest", "--port", lk.host_path)
    assert st.returncode == 0 and "self-test passed" in st.stdout, st.stdout + st.stderr
    s = cli("diag", "status", "--port", lk.host_path)
    assert s.returncode == 0 and "measurement 1:" in s.stdout, s.stdout + s.stderr


def test_a_missing_or_silent_port_gets_one_sentence_and_its_exit_code(link, tmp_path):  # noqa: F811
    r = cli("box", "identify", "--port", "/dev/ttyNOPE0")
    assert r.returncode == 4 and "cable" in r.stderr and "Traceback" not in r.stderr
    lk = link()  # nobody on the other end
    r = cli("box", "identify", "--port", lk.host_path, timeout=120)
    assert r.returncode == 3 and "no answer" in r.stderr and "Traceback" not in r.stderr
    # a wrong device: something that answers, but not in the protocol (a modem, a Modbus RTU port)
    import os
    import threading
    fd = os.open(lk.box_path, os.O_RDWR | os.O_NOCTTY)
    stop = threading.Event()

    def modem():
        while not stop.is_set():
            try:
                if os.read(fd, 256):
                    os.write(fd, b"\r\nERROR\r\n")
            except OSError:
                break
    t = threading.Thread(target=modem, daemon=True)
    t.start()
    r = cli("box", "identify", "--port", lk.host_path, timeout=120)
    stop.set()
    os.write(lk.box_m, b"x")  # wake the reader
    os.close(fd)
    assert r.returncode == 9 and "not in the stereoweigh service protocol" in r.stderr, r.stderr
    bad = tmp_path / "future.swps"
    from stereoweigh.params import container
    from stereoweigh.params.paramset import ParamSet
    bad.write_bytes(container.encode("future", 99, ParamSet().payload()))
    r = cli("flash", bad, "--port", lk.host_path)
    assert r.returncode == 7 and "update the host tools" in r.stderr


def test_live_calibration_collects_views_from_the_box(link, daemon, tmp_path):  # noqa: F811
    """The replay camera shows a recorded sequence of board views (a technician moving the board)."""
    import numpy as np
    from stereoweigh.calib.boards import Board
    from stereoweigh.sim.board_render import render_rig_views
    from stereoweigh.sim.rigs import RIGS
    from test_appliance import Daemon
    rig, spec, _ = RIGS["lab"]
    board = Board.parse(spec)
    src = catalog.ensure(SCENES, "lab-3l")
    scene = tmp_path / "boardscene"
    shutil.copytree(src, scene)
    (scene / "sequence").mkdir()
    views = render_rig_views(rig, board, 10, seed=5)
    for i, (l, r) in enumerate(views):
        cv2.imwrite(str(scene / "sequence" / f"left_{i:03d}.png"), l)
        cv2.imwrite(str(scene / "sequence" / f"right_{i:03d}.png"), r)
        if i == 3:  # the technician held still once: a repeat
            cv2.imwrite(str(scene / "sequence" / f"left_{i:03d}b.png"), l)
            cv2.imwrite(str(scene / "sequence" / f"right_{i:03d}b.png"), r)
    lk = link()
    d = Daemon([str(daemon)], scene, tmp_path, period=0.0,
               extra={"service": {"device": lk.box_path}, "data_dir": str(tmp_path / "data")})
    try:
        out = tmp_path / "calib.yml"
        r = cli("calibrate", tmp_path / "views", "--board", spec, "--out", out, "--live", "--port", lk.host_path,
                "--views", "8", "--max-captures", "11")
        assert r.returncode == 0, r.stdout + r.stderr
        assert "good views so far 8/8" in r.stdout and "a repeat" in r.stdout
        fs = cv2.FileStorage(str(out), cv2.FILE_STORAGE_READ)
        K1 = fs.getNode("K1").mat()
        assert abs(K1[0, 0] / rig.left.K[0, 0] - 1) < 0.002
        assert np.isfinite(fs.getNode("rms_px").real()) and fs.getNode("rms_px").real() < 0.2
    finally:
        assert d.stop() == 0


def test_watch_shows_live_values_in_a_table(link, box):  # noqa: F811
    lk = link()
    d = box(lk)
    r = cli("diag", "watch", "--modbus", f"127.0.0.1:{d.port}", "--count", "2", "--interval", "0.2")
    assert r.returncode == 0, r.stdout + r.stderr
    for k in ("volume_m3", "mass_kg", "audit_counter", "param_generation"):
        assert k in r.stdout
