"""Checks an event log's hash chain on the host, independently of the box
(the rules of firmware/service/include/sw/service/event_log.hpp):
line = body TAB sha256(body) [TAB hmac] LF; body holds seq (1, 2, ...) and
prev (the previous line's hash, 64 zeros for the first). The third field
authenticates the entry with the box's device key, which the host does not
have: it checks the chain only."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

ZERO = "0" * 64


@dataclass
class LogCheck:
    ok: bool
    entries: int
    last_seq: int
    first_bad_seq: int = 0
    torn_tail: bool = False
    problem: str = ""
    audit_counter: int = 0


def check(text: str) -> LogCheck:
    c = LogCheck(True, 0, 0)
    prev = ZERO
    lines = text.split("\n")
    for i, line in enumerate(lines):
        last = i == len(lines) - 1
        if last and line == "":
            break

        def broken(why: str, torn: bool = False) -> LogCheck:
            c.ok, c.first_bad_seq, c.problem, c.torn_tail = False, c.last_seq + 1, why, torn
            return c
        if last:
            return broken(f"the last entry is incomplete ({len(line)} bytes without an end of line)", True)
        body, tab, rest = line.partition("\t")
        h, _, mac = rest.partition("\t")
        if not tab or len(h) != 64 or len(mac) not in (0, 64):
            return broken(f"entry after seq {c.last_seq} has no hash")
        if hashlib.sha256(body.encode()).hexdigest() != h:
            return broken(f"entry after seq {c.last_seq}: its hash does not match its content (edited)")
        try:
            j = json.loads(body)
        except ValueError:
            return broken(f"entry after seq {c.last_seq} is not JSON")
        if j.get("seq") != c.last_seq + 1 or j.get("prev") != prev:
            return broken(f"entry with seq {j.get('seq')} does not follow seq {c.last_seq} "
                          "(an entry was removed or reordered)")
        c.last_seq, prev = j["seq"], h
        c.entries += 1
        c.audit_counter += bool(j.get("metrological"))
    return c


def entries(text: str) -> list[dict]:
    out = []
    for line in text.splitlines():
        body = line.partition("\t")[0]
        try:
            out.append(json.loads(body))
        except ValueError:
            out.append({"seq": "?", "type": "(unreadable)", "details": line[:80]})
    return out
