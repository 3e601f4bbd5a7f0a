"""A parameter set: every field of the schema with a value the schema accepts.

The schema is generated from firmware/service/declarations/param_schema.json
(see param_schema.py); the rules here mirror the firmware's validator, and
the tests hold the two against each other with the same sets.
"""

from __future__ import annotations

import datetime
import json
import math
import pathlib
import re

from ..param_schema import DECLARATION
from . import container
from .container import SetError

SCHEMA_VERSION = DECLARATION["schema_version"]
FIELDS = {f["key"]: f for f in DECLARATION["fields"]}


def check(key: str, value) -> None:
    f = FIELDS.get(key)
    if f is None:
        raise SetError(f"unknown setting {key!r}")
    t = f["type"]
    num = lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)  # noqa: E731
    m = re.fullmatch(r"f64\[(\d+)\]", t)
    if m:
        n = int(m.group(1))
        if not isinstance(value, list) or len(value) != n or not all(num(v) for v in value):
            raise SetError(f"{key}: expected {n} numbers, got {json.dumps(value)}")
        if "min" in f and not all(f["min"] <= v <= f["max"] for v in value):
            raise SetError(f"{key}: {json.dumps(value)} has a value outside {f['min']} .. {f['max']}")
        return
    if t == "sha256":
        if not (isinstance(value, str) and (value == "" or re.fullmatch(r"[0-9a-f]{64}", value))):
            raise SetError(f"{key}: expected 64 lower-case hex digits or \"\", got {json.dumps(value)}")
    elif t == "bool":
        if not isinstance(value, bool):
            raise SetError(f"{key}: expected true or false, got {json.dumps(value)}")
    elif t == "enum":
        if value not in f["values"]:
            raise SetError(f"{key}: {json.dumps(value)} is not one of {', '.join(f['values'])}")
    else:
        if not num(value) or (t == "int" and not isinstance(value, int)):
            raise SetError(f"{key}: expected {'an integer' if t == 'int' else 'a number'}, got {json.dumps(value)}")
        if "min" in f and not f["min"] <= value <= f["max"]:
            raise SetError(f"{key}: {value} outside {f['min']} .. {f['max']}")


class ParamSet:
    def __init__(self, settings: dict | None = None, set_id: str = ""):
        self.settings = {k: f["default"] for k, f in FIELDS.items()}
        self.id = set_id
        for k, v in (settings or {}).items():
            check(k, v)
            self.settings[k] = v

    # -- files --------------------------------------------------------------
    @classmethod
    def from_bytes(cls, b: bytes) -> "ParamSet":
        c = container.decode(b)
        if c.schema_version > SCHEMA_VERSION:
            raise SetError(f"set {c.id!r} has schema version {c.schema_version}; this tool knows up to "
                           f"{SCHEMA_VERSION}: update the host tools")
        if c.schema_version < 1:
            raise SetError("schema version 0 is not a parameter set")
        try:
            doc = json.loads(c.payload)
        except ValueError as e:
            raise SetError(f"payload is not JSON: {e}") from None
        if not isinstance(doc, dict) or not isinstance(doc.get("settings"), dict):
            raise SetError("payload has no settings object")
        return cls(doc["settings"], c.id)

    def payload(self) -> bytes:
        return json.dumps({"settings": self.settings}, sort_keys=True, separators=(",", ":")).encode()

    def to_bytes(self, set_id: str | None = None) -> bytes:
        self.id = set_id or self.id or default_id(self)
        return container.encode(self.id, SCHEMA_VERSION, self.payload())

    # -- changes ------------------------------------------------------------
    def with_(self, key: str, value) -> "ParamSet":
        check(key, value)
        s = dict(self.settings)
        s[key] = value
        return ParamSet(s)

    def diff(self, other: "ParamSet") -> list[str]:
        return [k for k in FIELDS if self.settings[k] != other.settings[k]]

    @staticmethod
    def metrological(key: str) -> bool:
        return FIELDS[key]["metrological"]


def default_id(p: ParamSet) -> str:
    """set-YYYYMMDD-<first 8 hex of the payload's SHA-256>: readable and unique per content."""
    import hashlib

    day = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%d")
    return f"set-{day}-{hashlib.sha256(p.payload()).hexdigest()[:8]}"


def calibration_settings(path: pathlib.Path) -> dict:
    """The calibration.* settings from a calib.yml (FORMATS.md)."""
    import cv2

    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    if not fs.isOpened():
        raise SetError(f"cannot read calibration {path}")

    def mat(name, n):
        node = fs.getNode(name)
        if node.empty():
            raise SetError(f"{path}: missing key {name!r}")
        m = node.mat()
        if m is None or m.size != n:
            raise SetError(f"{path}: {name} must have {n} numbers")
        return [float(x) for x in m.reshape(-1)]

    out = {"calibration.image_width": int(fs.getNode("image_width").real()),
           "calibration.image_height": int(fs.getNode("image_height").real()),
           "calibration.K1": mat("K1", 9), "calibration.D1": mat("D1", 5),
           "calibration.K2": mat("K2", 9), "calibration.D2": mat("D2", 5),
           "calibration.R": mat("R", 9), "calibration.T": mat("T", 3)}
    rms = fs.getNode("rms_px")
    if not rms.empty():
        out["calibration.rms_px"] = float(rms.real())
    fs.release()
    return out


def build(calib: pathlib.Path, settings: dict | None = None, set_id: str | None = None) -> ParamSet:
    """A set from a calibration, the given settings, and defaults for the rest."""
    s = calibration_settings(calib)
    for k, v in (settings or {}).items():
        if k.startswith("calibration.") and k != "calibration.rms_px":
            raise SetError(f"{k}: the calibration comes from --calib, not from the settings file")
        s[k] = v
    p = ParamSet(s)
    p.id = set_id or default_id(p)
    return p
