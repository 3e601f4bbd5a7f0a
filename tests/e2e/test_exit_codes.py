"""The daemon's exit codes: one table in the code, the same in the README, and
each code what the command really exits with."""

import json
import subprocess

from conftest import ROOT


def table(daemon):
    return subprocess.run([str(daemon), "exit-codes"], capture_output=True, text=True, check=True).stdout


def test_the_readme_table_is_the_daemons(daemon):
    t = table(daemon)
    assert t in (ROOT / "README.md").read_text(), "README, Exit codes of stereoweighd: paste `stereoweighd exit-codes`"


def code_of(daemon, meaning_start):
    for line in table(daemon).splitlines()[2:]:
        code, meaning = (c.strip() for c in line.strip("|").split("|", 1))
        if meaning.startswith(meaning_start):
            return int(code)
    raise AssertionError(meaning_start)


def test_commands_exit_with_the_codes_of_the_table(daemon, tmp_path):
    missing = subprocess.run([str(daemon), "measure", str(tmp_path / "nowhere")], capture_output=True, text=True)
    assert missing.returncode == code_of(daemon, "`disparity`, `measure`: a file missing")
    bad_set = tmp_path / "x.swp"
    bad_set.write_bytes(b"not a set")
    r = subprocess.run([str(daemon), "params", "verify", str(bad_set)], capture_output=True, text=True)
    assert r.returncode == code_of(daemon, "`params verify`")
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps({"camera": "replay:/nowhere"}))
    r = subprocess.run([str(daemon), "check-config", "--config", str(cfg)], capture_output=True, text=True)
    assert r.returncode == code_of(daemon, "`run`, `check-config`")
    r = subprocess.run([str(daemon), "measure", "--no-such-option"], capture_output=True, text=True)
    assert r.returncode == code_of(daemon, "usage")
