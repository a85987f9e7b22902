"""Every module of the package imports: a name moved without its importers fails here, not in a node
process a test waits for."""
import importlib
import pkgutil

import pytest

import dronetune_ros

MODULES = sorted(m.name for m in pkgutil.walk_packages(dronetune_ros.__path__, 'dronetune_ros.'))


def test_the_package_has_its_layers():
    for package in ('commands', 'tuning', 'nodes', 'pool', 'schema', 'model', 'optim', 'scenarios', 'plants'):
        assert f'dronetune_ros.{package}' in MODULES


@pytest.mark.parametrize('name', MODULES)
def test_every_module_imports(name):
    importlib.import_module(name)
