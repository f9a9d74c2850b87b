"""The Python examples of the API pages run as written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
PAGES = ["api/demonstrations.md"]


@pytest.mark.parametrize("page", PAGES)
def test_api_page_examples_run(page: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / page).read_text(), flags=re.S)
    assert blocks, f"{page} has no Python example"
    monkeypatch.chdir(tmp_path)  # examples write relative paths
    for block in blocks:
        exec(compile(block, f"{page}", "exec"), {"__name__": "__docs__"})
