#!/usr/bin/env python3
"""Rewrite the parameter tables of docs/ros.md from the schema (dronetune_ros/nodes/specs.py), their only
source; test/test_docs_tables.py fails while the file differs from what this writes."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from dronetune_ros.nodes.specs import render_docs  # noqa: E402

path = ROOT / 'docs' / 'ros.md'
path.write_text(render_docs(path.read_text()))
