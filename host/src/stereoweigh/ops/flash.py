"""Flashing a parameter set over the service port: upload keyed by the
file's SHA-256 (resumable by offset), whole-image verify, commit.

Pieces adapt to the link: they halve after a lost answer and grow back
after clean ones (a noisy cable still gets through, a clean one is fast).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

from ..errors import ExitCode
from ..transport import frames as fr
from ..transport.service import ServiceClient, ServiceError

MIN_PIECE, MAX_PIECE = 32, 2048
PIECE_TIMEOUT_S = 0.3     # a piece is answered in milliseconds; a lost frame should cost little
PIECE_RETRIES = 40        # for the small requests (begin, verify, commit, identify)
PIECE_TRIES_BEFORE_SHRINKING = 1
LOST_PIECES_BEFORE_GIVING_UP = 20
COMMIT_TIMEOUT_S = 3.0    # write, fsync, read back, rename: tens of milliseconds on an SD card


@dataclass
class FlashReport:
    before: dict
    after: dict
    resumed_at: int
    size: int
    retries: int = 0
    pieces: int = 0
    notes: list = field(default_factory=list)


def identify(c: ServiceClient, retries: int = PIECE_RETRIES) -> dict:
    r = c.call("identify", retries=retries, timeout_s=PIECE_TIMEOUT_S * 2)
    r["set_sha256"] = r["set_sha256"].hex()
    return r


def flash(c: ServiceClient, data: bytes, progress=None) -> FlashReport:
    before = identify(c)
    sha = hashlib.sha256(data).digest()
    offset = c.call("upload_begin", size=len(data), sha256=sha, retries=PIECE_RETRIES,
                    timeout_s=PIECE_TIMEOUT_S)["offset"]
    rep = FlashReport(before, {}, offset, len(data))
    piece, lost_in_a_row = MAX_PIECE // 8, 0
    if progress:
        progress(offset, len(data))
    while offset < len(data):
        try:
            offset = c.call("upload_chunk", offset=offset, data=data[offset:offset + piece],
                            retries=PIECE_TRIES_BEFORE_SHRINKING, timeout_s=PIECE_TIMEOUT_S)["offset"]
            lost_in_a_row = 0
            piece = min(MAX_PIECE, piece * 2)
        except ServiceError as e:
            if e.code == fr.ERROR_CODES["bad_offset"]:
                # The box has more than we think (an answer was lost after it took the piece).
                offset = c.call("upload_begin", size=len(data), sha256=sha, retries=PIECE_RETRIES,
                                timeout_s=PIECE_TIMEOUT_S)["offset"]
            elif e.code == 0:
                lost_in_a_row += 1
                if lost_in_a_row > LOST_PIECES_BEFORE_GIVING_UP:
                    raise
                piece = max(MIN_PIECE, piece // 2)
            else:
                raise
        rep.pieces += 1
        if progress:
            progress(offset, len(data))
    v = c.call("upload_verify", retries=PIECE_RETRIES, timeout_s=COMMIT_TIMEOUT_S)
    if v["sha256"] != sha:
        raise ServiceError("the box holds an image with a different SHA-256: flash again", exit_code=ExitCode.DAMAGED)
    c.call("commit", retries=PIECE_RETRIES, timeout_s=COMMIT_TIMEOUT_S)
    rep.after = identify(c)
    rep.retries = c.retried
    return rep


def read_log(c: ServiceClient) -> str:
    """Every event-log line, exactly as the box stores it."""
    lines, seq = [], 1
    while True:
        r = c.call("log_read", from_seq=seq, max=3000, retries=PIECE_RETRIES, timeout_s=PIECE_TIMEOUT_S * 2)
        got = r["lines"].splitlines(keepends=True)
        if not got:
            break
        lines += got
        seq += len(got)
        if seq > r["last_seq"] + 1000:  # a log with duplicated lines cannot go on forever
            break
    return "".join(lines)
