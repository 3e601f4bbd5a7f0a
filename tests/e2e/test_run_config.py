"""The run configuration: one declaration (firmware/app/declarations/run_config.json),
its reference page, and the daemon's verdict on a file (valid, adjusted, refused)."""

import json
import os
import re
import subprocess
import sys

import pytest

from conftest import ROOT

DECL = json.loads((ROOT / "firmware" / "app" / "declarations" / "run_config.json").read_text())
PARAMS = {f["key"]: f for f in json.loads((ROOT / "firmware" / "service" / "declarations" / "param_schema.json").read_text())["fields"]}
EXIT_CONFIG = 20


def default(field):
    return PARAMS[field["param"]]["default"] if "param" in field else field.get("default")


def nested(flat: dict) -> dict:
    out: dict = {}
    for key, v in flat.items():
        *path, leaf = key.split(".")
        node = out
        for p in path:
            node = node.setdefault(p, {})
        node[leaf] = v
    return out


def check(daemon, tmp_path, cfg, name="c.json"):
    f = tmp_path / name
    f.write_text(cfg if isinstance(cfg, str) else json.dumps(cfg))
    p = subprocess.run([str(daemon), "check-config", "--config", str(f), "--json"], capture_output=True, text=True,
                       timeout=20)
    return p.returncode, (json.loads(p.stdout) if p.stdout.strip() else {"stderr": p.stderr})


def minimal(tmp_path):
    return {"camera": "replay:/nowhere", "calibration": "calib.yml", "data_dir": str(tmp_path)}


def test_the_reference_page_is_generated_from_the_declaration(tmp_path):
    out = tmp_path / "run_config.md"
    subprocess.run([sys.executable, str(ROOT / "tools" / "gen" / "service_decl.py"), "config", "docs", str(out)],
                   check=True)
    assert out.read_text() == (ROOT / "docs" / "run_config.md").read_text(), \
        "run tools/gen/service_decl.py config docs docs/run_config.md"


def test_a_file_of_only_the_required_keys_takes_every_declared_default(daemon, tmp_path):
    rc, r = check(daemon, tmp_path, minimal(tmp_path))
    assert rc == 0 and r["status"] in ("valid", "adjusted"), r
    declared = {f["key"]: f for f in DECL["fields"]}
    assert set(r["values"]) == set(declared)
    for key, f in declared.items():
        if f.get("required"):
            continue
        adjusted = any(n.startswith(key + ":") for n in r["notes"])
        assert adjusted or r["values"][key] == default(f), key


def test_every_fault_of_a_file_is_named_at_once(daemon, tmp_path):
    cfg = {"camera": "replay:/nowhere", "colour": 1, "modbus": {"port": 0, "rtu": {"parity": "X", "bogus": True}},
           "capture": {"retries": 11}, "schedule": {"on_gate_closed": "yes"}, "log": {"modules": {"camera": "debug"}}}
    rc, r = check(daemon, tmp_path, cfg)
    assert rc == EXIT_CONFIG and r["status"] == "refused"
    text = "\n".join(r["notes"])
    for named in ("unknown key 'colour'", "modbus.port", "modbus.rtu.parity", "unknown key 'modbus.rtu.bogus'",
                  "capture.retries", "schedule.on_gate_closed", "unknown key 'log.modules.camera'",
                  "missing key 'calibration'", "missing key 'data_dir'"):
        assert named in text, (named, text)
    assert len(r["notes"]) == 9, text


@pytest.mark.parametrize("broken", ["", "{", '{"camera": ', "[1, 2]", "null", '"text"'])
def test_a_file_that_is_not_a_json_object_is_refused(daemon, tmp_path, broken):
    rc, r = check(daemon, tmp_path, broken)
    assert rc == EXIT_CONFIG, r


def test_what_the_board_cannot_use_is_adjusted_and_said(daemon, tmp_path):
    cores = os.cpu_count()
    cfg = {**minimal(tmp_path), "threads": cores + 3, "service": {"baud": 20000}, "modbus": {"rtu": {"baud": 9601}}}
    rc, r = check(daemon, tmp_path, cfg)
    assert rc == 0 and r["status"] == "adjusted", r
    assert r["values"]["threads"] == cores
    assert r["values"]["service.baud"] == 19200 and r["values"]["modbus.rtu.baud"] == 9600
    assert sorted(n.split(":")[0] for n in r["notes"]) == ["modbus.rtu.baud", "service.baud", "threads"]
    rc, r = check(daemon, tmp_path, {**minimal(tmp_path), "threads": 1, "service": {"baud": 57600}})
    assert rc == 0 and r["status"] == "valid" and r["notes"] == []


def test_keys_that_go_together_are_refused_alone(daemon, tmp_path):
    rc, r = check(daemon, tmp_path, {**minimal(tmp_path), "tare": {"left": "l.png"}})
    assert rc == EXIT_CONFIG and "tare.left and tare.right" in r["notes"][0]


def test_a_random_valid_file_is_read_back_key_for_key(daemon, tmp_path):
    """Values drawn inside each declared range come back as given (the C++ reader misses no key)."""
    import random
    rng = random.Random()
    seed = rng.randrange(2**31)
    rng.seed(seed)
    flat = {}
    for f in DECL["fields"]:
        f = {**PARAMS[f["param"]], **f} if "param" in f else f
        if "adjust" in f:
            continue
        if f["type"] == "enum":
            flat[f["key"]] = rng.choice(f["values"])
        elif f["type"] == "bool":
            flat[f["key"]] = rng.random() < 0.5
        elif f["type"] == "int":
            flat[f["key"]] = rng.randint(int(f["min"]), int(f["max"]))
        elif f["type"] == "f64":
            flat[f["key"]] = round(rng.uniform(f["min"], f["max"]), 3)
        elif f["type"] in ("str", "path"):
            flat[f["key"]] = f"/x/{rng.randrange(10**6)}"
        elif f["type"] == "sha256":
            flat[f["key"]] = "%064x" % rng.getrandbits(256)
    rc, r = check(daemon, tmp_path, nested(flat))
    assert rc == 0 and r["status"] == "valid", (seed, r)
    for k, v in flat.items():
        assert r["values"][k] == v, (seed, k)


def test_the_readme_example_and_the_packaged_configuration_are_valid(daemon, tmp_path):
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"A small one:\n\n```json\n(.*?)```", readme, re.S).group(1)
    rc, r = check(daemon, tmp_path, block.replace("SCENE_DIR", str(tmp_path)))
    assert rc == 0 and r["status"] == "valid", r
    packaged = (ROOT / "packaging" / "stereoweighd.conf").read_text()
    rc, r = check(daemon, tmp_path, packaged)
    assert rc == 0 and r["status"] in ("valid", "adjusted"), r
    assert all(n.startswith("threads:") for n in r["notes"]), r["notes"]  # the box has more cores than CI


def test_the_packaged_configuration_repeats_no_default(tmp_path):
    """Defaults live in the declaration only: the box's file gives what differs on the box."""
    declared = {f["key"]: f for f in DECL["fields"]}

    def leaves(d, prefix=""):
        for k, v in d.items():
            yield from leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else [(prefix + k, v)]
    for key, v in leaves(json.loads((ROOT / "packaging" / "stereoweighd.conf").read_text())):
        assert v != default(declared[key]), f"{key} repeats its default {v!r}"
