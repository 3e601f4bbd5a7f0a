"""Code, docs and tests speak of the project as it is: no work log, no
citations of an issue tracker that is not in the repository."""

import re
import subprocess

from conftest import ROOT

# Built from pieces so that this file does not match itself.
PATTERNS = [re.compile(p, re.I) for p in (
    r"\bissue\s*#?\d+",                       # "issue 3", "issue #12"
    r"\b(?:the|this|that)\s+[\w-]+\s+" + "issue" + r"\b",   # "the volume issue"
    r"\b" + "accept" + r"ance\s+(?:point\s+)?\d+\b",        # "acceptance 2"
    r"\b(?:this|last|previous|next)\s+(?:work\s+)?" + "sess" + r"ion\b",
    r"\bwork[- ]?" + "log" + r"\b",
    r"/" + "issues" + r"/\d+",
)]
SKIP = ("tests/data/", "tests/e2e/test_no_work_log.py")
TEXT = (".py", ".cpp", ".hpp", ".h", ".md", ".txt", ".cmake", ".sh", ".json", ".toml", ".yml", ".dts", ".service")


def tracked_text():
    names = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for n in names:
        if n.startswith(SKIP) or not (n.endswith(TEXT) or n.startswith("tools/")):
            continue
        path = ROOT / n
        if path.is_file():
            yield n, path.read_text(errors="replace")


def findings(text):
    return [m.group(0) for p in PATTERNS for m in p.finditer(text)]


def test_the_patterns_catch_what_they_are_for():
    for phrase in ("as issue 3 asks", "see Issue #12", "the volume " + "issue", "Acceptance " + "2 of it",
                   "done in the last " + "session", "https://example.org/x/issues/4"):
        assert findings(phrase), phrase
    for fine in ("a hopper's issues with dust", "the acceptance run over 40 seeds", "pytest's session scope"):
        assert not findings(fine), fine


def test_no_tracked_file_reads_like_a_work_log():
    hits = [f"{n}: {h!r}" for n, text in tracked_text() for h in findings(text)]
    assert not hits, "\n".join(hits)
