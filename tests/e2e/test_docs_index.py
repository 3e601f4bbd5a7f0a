"""docs/README.md indexes every doc in docs/, and only those."""

import re

from conftest import ROOT


def test_every_doc_is_indexed():
    index = (ROOT / "docs" / "README.md").read_text()
    linked = set(re.findall(r"\]\(([a-z0-9_-]+\.md)\)", index))
    present = {p.name for p in (ROOT / "docs").glob("*.md")} - {"README.md"}
    assert linked == present, {"not indexed": sorted(present - linked), "indexed but missing": sorted(linked - present)}
