"""Commissioning and service operations over the service port: settings,
seal, tare, field check, snapshot, self-test, status. Plain functions; the
CLI prints."""

from __future__ import annotations

import json
import pathlib
import time

import cv2
import numpy as np

from ..errors import ExitCode
from ..transport.service import ServiceClient, ServiceError, image_kinds

KINDS = image_kinds("measurement")


def wait_for_measurement(c: ServiceClient, after_seq: int, timeout_s: float = 60) -> dict:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        r = c.call("last_result")
        if r["seq"] > after_seq:
            return r
        time.sleep(0.2)
    raise ServiceError(f"no new measurement within {timeout_s:.0f} s: see diag status for the fault", exit_code=ExitCode.NO_ANSWER)


def download_image(c: ServiceClient, kind: int) -> tuple[bytes, int]:
    data, off, seq = b"", 0, 0
    while True:
        r = c.call("image", kind=kind, seq=seq, offset=off, max=3500)
        seq = r["seq"]
        data += r["data"]
        off += len(r["data"])
        if off >= r["total"]:
            return data, seq


def _decode(png: bytes) -> np.ndarray:
    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ServiceError("the box sent an image that is not a PNG", exit_code=ExitCode.DAMAGED)
    return img


def colour(gray: np.ndarray) -> np.ndarray:
    """0 = unknown (black), 1..255 the box's scale, in a perceptual colour map."""
    out = cv2.applyColorMap(gray, cv2.COLORMAP_TURBO)
    out[gray == 0] = 0
    return out


def snapshot(c: ServiceClient, out: pathlib.Path, trigger: bool = False) -> dict[str, pathlib.Path]:
    """Raw pair, rectified pair with epipolar lines, disparity and height map in colour, as PNG files."""
    if trigger:
        seq = c.call("last_result")["seq"]
        c.call("trigger")
        wait_for_measurement(c, seq)
    out.mkdir(parents=True, exist_ok=True)
    imgs, seqs = {}, set()
    for name, kind in KINDS.items():
        png, seq = download_image(c, kind)
        imgs[name] = _decode(png)
        seqs.add(seq)
    if len(seqs) != 1:
        raise ServiceError("a new measurement arrived during the snapshot: run it again", exit_code=ExitCode.REFUSED)
    files = {}

    def save(name, img):
        files[name] = out / f"{name}.png"
        cv2.imwrite(str(files[name]), img)
    save("raw_left", imgs["raw_left"])
    save("raw_right", imgs["raw_right"])
    pair = cv2.cvtColor(np.hstack([imgs["rect_left"], imgs["rect_right"]]), cv2.COLOR_GRAY2BGR)
    for y in range(16, pair.shape[0], 32):  # corresponding points lie on these rows
        cv2.line(pair, (0, y), (pair.shape[1] - 1, y), (0, 200, 0), 1)
    save("rectified", pair)
    save("disparity", colour(imgs["disparity"]))
    save("height", colour(imgs["height"]))
    (out / "snapshot.json").write_text(json.dumps({"seq": seqs.pop(), "files": {k: v.name for k, v in files.items()}}))
    return files


def selftest(c: ServiceClient) -> tuple[bool, dict]:
    r = c.call("selftest", timeout_s=5.0)
    return bool(r["ok"]), json.loads(r["report"])


def tare(c: ServiceClient, count: int) -> dict:
    return c.call("take_tare", count=count, timeout_s=15.0 + 10.0 * count, retries=1)


def check(c: ServiceClient, diameter_m: float) -> dict:
    return c.call("check_sphere", diameter_m=diameter_m, timeout_s=65.0, retries=1)


def get_setting(c: ServiceClient, key: str) -> str:
    """One setting of the set in force, as JSON text."""
    return c.call("get_setting", key=key)["value"]


def set_setting(c: ServiceClient, key: str, value: str) -> str:
    """Change one setting (value as JSON text): a new set on trial; returns its id."""
    return c.call("set_setting", key=key, value=value, timeout_s=3.0)["set_id"]


def seal(c: ServiceClient) -> None:
    c.call("seal")


def unseal(c: ServiceClient, key: str) -> None:
    c.call("unseal", key=key)


def confirm(c: ServiceClient) -> str:
    """Confirm the set on trial; returns its id."""
    return c.call("confirm", timeout_s=3.0)["set_id"]


def rollback(c: ServiceClient) -> str:
    """Back to the previous set; returns the id of the set now in force."""
    return c.call("rollback", timeout_s=3.0)["set_id"]


def status(c: ServiceClient, trigger: bool = False) -> tuple[dict, dict]:
    """The box's identity and its last result (after a new measurement if `trigger`)."""
    from .flash import identify

    if trigger:
        seq = c.call("last_result")["seq"]
        c.call("trigger")
        wait_for_measurement(c, seq)
    return identify(c), c.call("last_result")
