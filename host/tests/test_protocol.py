"""The host's side of the shared test vectors, the container and the log chain."""

import hashlib
import json
import pathlib
import subprocess
import sys

import pytest

from stereoweigh.ops import event_log
from stereoweigh.params import container
from stereoweigh.params.container import SetError
from stereoweigh.params.paramset import ParamSet
from stereoweigh.transport import frames as fr

ROOT = pathlib.Path(__file__).resolve().parents[2]
VECTORS = ROOT / "tests" / "data" / "protocol_vectors.json"


def value(f, v):
    return bytes.fromhex(v["hex"]) if f["t"] in ("bytes", "hash") else v


def test_python_encodes_and_decodes_every_vector_byte_for_byte():
    d = json.loads(VECTORS.read_text())
    assert d["protocol_version"] == fr.PROTOCOL_VERSION
    for v in d["vectors"]:
        m = fr.BY_TYPE[v["type"]]
        spec = m["request"] if v["kind"] == "request" else m["response"]
        vals = {f["name"]: value(f, v["fields"][f["name"]]) for f in spec}
        payload = fr.encode_fields(spec, vals)
        assert payload.hex() == v["payload_hex"], v["message"]
        wire = fr.encode_frame(fr.Frame(v["type"], v["flags"], v["request_id"], payload))
        assert wire.hex() == v["frame_hex"], v["message"]
        (got,) = fr.FrameReader().feed(bytes.fromhex(v["frame_hex"]))
        assert fr.decode_fields(spec, got.payload) == vals


def test_the_vectors_file_is_current(tmp_path):
    out = tmp_path / "v.json"
    subprocess.run([sys.executable, str(ROOT / "tools" / "gen" / "protocol_vectors.py"), str(out)], check=True)
    assert out.read_text() == VECTORS.read_text(), "run tools/gen/protocol_vectors.py tests/data/protocol_vectors.json"


@pytest.mark.parametrize("kind,module,doc", [("schema", "param_schema.py", "params.md"),
                                             ("protocol", "protocol_decl.py", "protocol.md")])
def test_generated_declarations_are_current(tmp_path, kind, module, doc):
    gen = ROOT / "tools" / "gen" / "service_decl.py"
    for what, committed in (("python", ROOT / "host" / "src" / "stereoweigh" / module), ("docs", ROOT / "docs" / doc)):
        out = tmp_path / f"{kind}.{what}"
        subprocess.run([sys.executable, str(gen), kind, what, str(out)], check=True)
        assert out.read_text() == committed.read_text(), f"run tools/gen/service_decl.py {kind} {what} {committed}"


def test_cobs_round_trips_and_a_flipped_bit_is_caught():
    import random
    rng = random.Random(3)
    for n in (0, 1, 253, 254, 255, 600):
        data = bytes(rng.choice((0, 1, 255)) for _ in range(n))
        enc = fr.cobs_encode(data)
        assert 0 not in enc and fr.cobs_decode(enc) == data
    wire = fr.encode_frame(fr.Frame(33, 0, 5, b"payload"))
    for i in range(len(wire) - 1):
        bad = bytearray(wire)
        bad[i] ^= 0x04
        assert fr.FrameReader().feed(bytes(bad)) == [] or fr.FrameReader().feed(bytes(bad))[0].payload != b"payload"


def test_container_refuses_every_truncation_and_a_newer_schema():
    b = ParamSet({"matcher.p1": 9}, "t1").to_bytes()
    assert ParamSet.from_bytes(b).settings["matcher.p1"] == 9
    for n in range(len(b)):
        with pytest.raises(SetError):
            ParamSet.from_bytes(b[:n])
    newer = container.encode("future", 99, ParamSet().payload())
    with pytest.raises(SetError, match="update the host tools"):
        ParamSet.from_bytes(newer)


def test_settings_are_checked_against_the_schema():
    with pytest.raises(SetError, match="unknown setting"):
        ParamSet({"matcher.p9": 1})
    with pytest.raises(SetError, match="outside"):
        ParamSet({"matcher.p1": 0})
    with pytest.raises(SetError, match="integer"):
        ParamSet({"matcher.p1": 1.5})
    with pytest.raises(SetError, match="3 numbers"):
        ParamSet({"calibration.T": [1, 2]})


def test_log_chain_edit_and_delete_are_found():
    prev, lines = "0" * 64, []
    for seq in range(1, 6):
        body = json.dumps({"seq": seq, "type": "t", "prev": prev, "metrological": seq % 2 == 1})
        h = hashlib.sha256(body.encode()).hexdigest()
        lines.append(f"{body}\t{h}\n")
        prev = h
    c = event_log.check("".join(lines))
    assert c.ok and c.entries == 5 and c.audit_counter == 3
    edited = lines[:]
    edited[2] = edited[2].replace('"type": "t"', '"type": "u"')
    c = event_log.check("".join(edited))
    assert not c.ok and c.first_bad_seq == 3
    c = event_log.check("".join(lines[:1] + lines[2:]))
    assert not c.ok and c.first_bad_seq == 2
    c = event_log.check("".join(lines)[:-5])
    assert not c.ok and c.torn_tail and c.entries == 4
