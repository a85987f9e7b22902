"""The parameter tables of the docs (docs/ros.md, robust.md, plants.md) are the schema's: regenerate
them with scripts/docs_tables.py after changing a parameter."""
from pathlib import Path

from dronetune_ros.nodes.specs import DOC_FILES, doc_tables, render_docs

DOCS = Path(__file__).resolve().parents[1] / 'docs'


def test_the_docs_parameter_tables_are_generated_from_the_schema():
    texts = {name: (DOCS / name).read_text() for name in DOC_FILES}
    everything = '\n'.join(texts.values())
    assert all(f'<!-- parameters {name}:' in everything for name in doc_tables())   # every table is there
    for name, text in texts.items():
        assert render_docs(text) == text, f'docs/{name} differs from the schema: run scripts/docs_tables.py'


def test_a_changed_parameter_makes_the_docs_differ(monkeypatch):
    from dronetune_ros.nodes import specs
    monkeypatch.setitem(specs.SIMULATOR, 'batch_size', specs.replace(specs.SIMULATOR['batch_size'], default=64))
    assert render_docs((DOCS / 'ros.md').read_text()) != (DOCS / 'ros.md').read_text()


def test_a_changed_scenario_key_or_plant_option_makes_the_docs_differ(monkeypatch):
    from dronetune_ros.plants.rotorpy import RotorPyPlant
    from dronetune_ros.scenarios import spec
    monkeypatch.setitem(spec.SCENARIO_KEYS, 'wind_speed', spec.replace(spec.SCENARIO_KEYS['wind_speed'], unit='km/h'))
    assert render_docs((DOCS / 'robust.md').read_text()) != (DOCS / 'robust.md').read_text()
    monkeypatch.setitem(RotorPyPlant.OPTIONS, 'rtol', spec.replace(RotorPyPlant.OPTIONS['rtol'], default=1e-4))
    assert render_docs((DOCS / 'plants.md').read_text()) != (DOCS / 'plants.md').read_text()
