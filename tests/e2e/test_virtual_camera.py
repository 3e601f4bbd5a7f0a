"""The libcamera backend against libcamera itself: the box's build (aarch64, under qemu) in the box's Debian 13
root, two cameras of libcamera 0.4's *virtual* pipeline handler, the volume read over Modbus.

The virtual cameras serve a scene's load images as frames (`frames: path:` of a `virtual.yaml` written here,
grayscale JPEG at quality 100, NV12 out: the Y plane is the JPEG's luma). The reference is `stereoweighd measure`
of the same binary on those JPEGs decoded to PNG by OpenCV (within 2e-5 of the volume: the two decoders' luma
differs by a grey level on some pixels). Differences from the box's cameras, stated:
- the virtual cameras free-run and are not triggered: a request completes when the pipeline fills it, so the two
  frames' timestamps differ by the time one frame takes to make under qemu (the skew limit is opened to its
  maximum, 100 ms, here; the box's cameras share one trigger pulse);
- libcamera 0.4's virtual pipeline does not fill the buffers' FrameMetadata (status, sequence, bytesused read 0):
  the backend then relies on the request's status and counts the frames itself;
- these machines' kernel has no dma-buf provider: tests/box/udmabuf_shim.c stands in for /dev/udmabuf.
Two faults of the backend's own (its spec's `fault_drop_at`, `fault_stop_at`; libcamera's virtual cameras cannot
be made to fail): a camera that stops answering (its completion unheard) is a camera timeout, counted, and both
cameras are restarted, the next trigger measuring again; a camera stopped as the Raspberry Pi pipeline's own
timeout stops it refuses the next request, and is restarted and asked again within the same capture."""

import json
import os
import pathlib
import shutil
import subprocess
import uuid

import cv2
import pytest

from conftest import ROOT
from stereoweigh import modbus_map as mm
from stereoweigh.sim import catalog
from stereoweigh.transport.modbus import ModbusBox
from test_appliance import Daemon, wait_for

SCENES = ROOT / "build" / "scenes"


@pytest.fixture
def virtual_rig():
    """(the command that runs the box's daemon in the root with the virtual cameras, the work directory, the
    scene); everything under build/, which the root sees at the same path."""
    sysroot = os.environ.get("SW_BOX_SYSROOT", "")
    daemon = ROOT / "build" / "box" / "firmware" / "app" / "stereoweighd"
    shim = ROOT / "build" / "box" / "tests" / "libsw_udmabuf_shim.so"
    if not (pathlib.Path(sysroot, "usr").is_dir() and daemon.exists() and shim.exists()):
        if os.environ.get("SW_REQUIRE_BUILD"):
            pytest.fail(f"no Debian 13 root '{sysroot}', box build {daemon} or shim {shim} (tools/test makes them)")
        pytest.skip("no Debian 13 root (SW_BOX_SYSROOT) or box build")
    work = ROOT / "build" / "box-check" / f"virtual-{uuid.uuid4().hex[:8]}"
    (work / "pipeline").mkdir(parents=True)
    scene = catalog.ensure(SCENES, "lab-3l")
    for side in ("left", "right"):
        im = cv2.imread(str(scene / "load" / f"{side}.png"), cv2.IMREAD_GRAYSCALE)
        cv2.imwrite(str(work / f"{side}.jpg"), im, [cv2.IMWRITE_JPEG_QUALITY, 100])
    h, w = im.shape
    cams = {f"Virtual{side.capitalize()}": {
        "supported_formats": [{"width": w, "height": h, "frame_rates": [30]}],
        "frames": {"path": str(work / f"{side}.jpg")},
        "location": "CameraLocationFront" if side == "left" else "CameraLocationBack",
        "model": f"stereoweigh {side}"} for side in ("left", "right")}
    (work / "pipeline" / "virtual.yaml").write_text(json.dumps(cams))  # JSON is YAML
    # the root's own virtual.yaml stays as it is: ours is mounted over its folder for this process only
    script = ("mkdir -p /usr/share/libcamera/pipeline/virtual && "
              f"mount --bind {work / 'pipeline'} /usr/share/libcamera/pipeline/virtual && "
              f"exec qemu-aarch64 -E LD_PRELOAD={shim} -cpu cortex-a76 {daemon} \"$@\"")
    cmd = [str(ROOT / "tools" / "trixie"), "run", "sh", "-c", script, "sh"]
    yield cmd, work, scene, (w, h)
    shutil.rmtree(work, ignore_errors=True)


def test_the_libcamera_backend_measures_from_virtual_cameras_and_recovers_a_camera_that_stops(
        virtual_rig, aarch64_cmd):
    cmd, work, scene, (w, h) = virtual_rig
    ref_scene = work / "scene"  # the JPEGs as the cameras serve them, for `measure`
    shutil.copytree(scene, ref_scene)
    for side in ("left", "right"):
        cv2.imwrite(str(ref_scene / "load" / f"{side}.png"), cv2.imread(str(work / f"{side}.jpg"), cv2.IMREAD_GRAYSCALE))
    ref = json.loads(subprocess.run([*aarch64_cmd, "measure", str(ref_scene), "--json", "--material", "medium"],
                                    capture_output=True, text=True, check=True).stdout)
    (work / "trigger_mode").write_text("1\n")
    spec = (f"libcamera:VirtualLeft,VirtualRight:width={w},height={h},trigger_mode_file={work / 'trigger_mode'},"
            "fault_drop_at=2,fault_stop_at=4")
    d = Daemon(cmd, scene, work, period=0, extra={
        "camera": spec, "capture": {"timeout_ms": 5000, "skew_limit_us": 100000, "retries": 2},
        "event_log": str(work / "events.log")})
    try:
        with ModbusBox("127.0.0.1", d.port) as box:
            box.write("command", mm.COMMANDS["trigger"])
            first = wait_for(box, lambda v: v["seq"] >= 1, timeout=120)
            box.write("command", mm.COMMANDS["trigger"])  # the left camera's answer is not heard
            fault = wait_for(box, lambda v: v["count_camera_timeout"] >= 1, timeout=60)
            box.write("command", mm.COMMANDS["trigger"])
            again = wait_for(box, lambda v: v["seq"] >= 2, timeout=120)
            box.write("command", mm.COMMANDS["trigger"])  # the left camera stopped before this one
            stopped = wait_for(box, lambda v: v["seq"] >= 3, timeout=120)
    finally:
        assert d.stop() == 0
    log = d.log_path.read_text()
    print(f"virtual cameras: volume {first['volume_m3']:.9f} m3 over Modbus, measure {ref['volume_m3']:.9f} m3")
    # libcamera's JPEG-to-NV12 path and OpenCV's decoder round the luma alike but for a grey level here and
    # there: 3.4e-6 of the volume apart here; a frame taken wrongly (a stride, a plane, the sides) is far out
    assert abs(first["volume_m3"] / ref["volume_m3"] - 1) < 2e-5 and abs(first["mass_kg"] / ref["mass_kg"] - 1) < 2e-5
    assert first["status"] & (1 << mm.STATUS_BITS["valid"])
    assert mm.FAULTS[fault["fault_code"]] == "camera_timeout" and fault["seq"] == 1
    assert "VirtualLeft: no frame in time; both cameras restarted (1 restarts)" in log
    assert again["volume_m3"] == first["volume_m3"] and again["fault_code"] == 0
    assert "a camera refused a request; both cameras restarted (2 restarts)" in log
    assert stopped["volume_m3"] == first["volume_m3"] and stopped["count_camera_timeout"] == 1
