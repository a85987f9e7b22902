"""The parameter tables of docs/ros.md are the schema's (nodes/specs.py): regenerate them with
scripts/docs_tables.py after changing a parameter."""
from pathlib import Path

from dronetune_ros.nodes.specs import DOC_TABLES, render_docs

DOCS = Path(__file__).resolve().parents[1] / 'docs' / 'ros.md'


def test_the_docs_parameter_tables_are_generated_from_the_schema():
    text = DOCS.read_text()
    assert all(f'<!-- parameters {name}:' in text for name in DOC_TABLES)   # every table is there
    assert render_docs(text) == text, 'docs/ros.md differs from the schema: run scripts/docs_tables.py'


def test_a_changed_parameter_makes_the_docs_differ(monkeypatch):
    from dronetune_ros.nodes import specs
    monkeypatch.setitem(specs.SIMULATOR, 'batch_size', specs.replace(specs.SIMULATOR['batch_size'], default=64))
    assert render_docs(DOCS.read_text()) != DOCS.read_text()
