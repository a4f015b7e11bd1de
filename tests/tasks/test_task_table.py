"""docs/tasks.md's summary table is the registry's (scripts/task_table.py), so the page cannot drift."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _task_table():
    spec = importlib.util.spec_from_file_location("task_table", ROOT / "scripts" / "task_table.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # a dataclass (the script's flags) resolves its module by name
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("block", ["task-table", "refused-cells", "variant-table"])
def test_docs_tables_match_the_registry(block):
    tt = _task_table()
    begin, end = tt.markers(block)
    page = (ROOT / "docs" / "tasks.md").read_text()
    shown = page.split(begin, 1)[1].split(end, 1)[0].strip()
    assert shown == tt.RENDERERS[block]().strip(), (
        f"docs/tasks.md's {block} is stale: run python scripts/task_table.py --write docs/tasks.md"
    )


def test_every_task_row_links_a_section_of_its_category_page():
    tt = _task_table()
    for line in tt.render().splitlines():
        if not line.startswith("| ["):
            continue
        link = line.split("](", 1)[1].split(")", 1)[0]
        page, anchor = link.split("#")
        headings = {
            h.lstrip("#").strip().lower()
            for h in (ROOT / "docs" / page).read_text().splitlines()
            if h.startswith("#")
        }
        assert anchor in headings, f"{page} has no heading '{anchor}' (the anchor #{anchor} links to it)"


def test_replace_block_needs_the_markers():
    tt = _task_table()
    assert tt.replace_block(f"a\n{tt.BEGIN}\nold\n{tt.END}\nb", "new") == f"a\n{tt.BEGIN}\nnew\n{tt.END}\nb"
    with pytest.raises(SystemExit, match="task-table"):
        tt.replace_block("no markers here", "new")
