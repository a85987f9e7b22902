#!/usr/bin/env python3
"""Rewrite the parameter tables of the docs (docs/ros.md, robust.md, plants.md) from the schema, their
only source; test/test_docs_tables.py fails while a file differs from what this writes."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from dronetune_ros.nodes.specs import DOC_FILES, render_docs  # noqa: E402

for name in DOC_FILES:
    path = ROOT / 'docs' / name
    path.write_text(render_docs(path.read_text()))
