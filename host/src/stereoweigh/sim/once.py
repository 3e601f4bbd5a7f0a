"""A rendered folder made once, however many processes ask for it at the same time."""

from __future__ import annotations

import fcntl
import pathlib
from typing import Callable


def made_once(d: pathlib.Path, make: Callable[[pathlib.Path], object], done: str = "truth.json") -> pathlib.Path:
    """`d`, made by `make(d)` unless its `done` file (written last) exists. Processes that ask at once
    (tools/test's renderers, pytest's workers) wait on a lock file beside it for the one that makes it."""
    d = pathlib.Path(d)
    if (d / done).exists():
        return d
    d.parent.mkdir(parents=True, exist_ok=True)
    with open(d.parent / f".{d.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (d / done).exists():
            make(d)
    return d
