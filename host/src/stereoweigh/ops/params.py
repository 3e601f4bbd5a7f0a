"""Parameter-set operations: build, show, diff, verify. Plain functions; the CLI prints."""

from __future__ import annotations

import hashlib
import json
import pathlib

from ..errors import ExitCode
from ..params import container
from ..params.container import SetError
from ..params.paramset import FIELDS, SCHEMA_VERSION, ParamSet, build as build_set


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def load_settings(path: pathlib.Path | None) -> dict:
    """A settings file: JSON, flat ("matcher.p1": 8) or nested ({"matcher": {"p1": 8}})."""
    if path is None:
        return {}
    try:
        return _flatten(json.loads(path.read_text()))
    except (OSError, ValueError) as e:
        raise SetError(f"settings file {path}: {e}") from None


def build(calib: pathlib.Path, settings: pathlib.Path | None, out: pathlib.Path, set_id: str | None) -> ParamSet:
    p = build_set(calib, load_settings(settings), set_id)
    out.write_bytes(p.to_bytes())
    return p


def read(path: pathlib.Path) -> ParamSet:
    try:
        b = path.read_bytes()
    except OSError as e:
        raise SetError(f"cannot read {path}: {e.strerror}") from None
    return ParamSet.from_bytes(b)


def verify(path: pathlib.Path) -> tuple[ExitCode, str]:
    """(exit code, one sentence): 0 only for an intact set of a schema this tool knows."""
    try:
        b = path.read_bytes()
    except OSError as e:
        return ExitCode.DAMAGED, f"cannot read {path}: {e.strerror}"
    try:
        c = container.decode(b)
        if c.schema_version > SCHEMA_VERSION:
            return ExitCode.NEWER_SCHEMA, (f"{path}: schema version {c.schema_version} is newer than this tool's "
                                       f"{SCHEMA_VERSION}: update the host tools")
        p = ParamSet.from_bytes(b)
    except SetError as e:
        return ExitCode.DAMAGED, f"{path}: {e}"
    return ExitCode.DONE, (f"{path}: intact parameter set {p.id!r}, schema {SCHEMA_VERSION}, "
               f"sha256 {hashlib.sha256(b).hexdigest()}")


def diff(a: ParamSet, b: ParamSet) -> list[tuple[str, object, object, bool]]:
    return [(k, a.settings[k], b.settings[k], FIELDS[k]["metrological"]) for k in a.diff(b)]
