"""The docs say what the code does: the contract table is the contract's, and every link leads somewhere."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]


@pytest.mark.graph
def test_the_contract_table_in_the_docs_is_the_contracts():
    table = subprocess.run([sys.executable, str(REPO / "scripts" / "contract_table.py")], capture_output=True, text=True, check=True).stdout
    assert table.strip() and table in (REPO / "docs" / "contract.md").read_text()


def _links(text: str) -> list[str]:
    return [target for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text) if "://" not in target]


def broken_links(path: Path) -> list[str]:
    """Relative links of a Markdown file that lead to no file or folder."""
    return [t for t in _links(path.read_text()) if not (path.parent / t).exists()]


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_every_relative_link_leads_to_a_file(path):
    assert broken_links(path) == []


def test_a_broken_link_is_found(tmp_path):
    page = tmp_path / "page.md"
    (tmp_path / "there.md").write_text("x")
    page.write_text("[ok](there.md) [web](https://example.org/x) [gone](missing.md#part) [anchor](there.md#a)")
    assert broken_links(page) == ["missing.md"]
