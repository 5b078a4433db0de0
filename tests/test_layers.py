"""The package's import graph keeps its layers: every import goes down, the two learners
never import each other, and no module uses another module's private names."""
from __future__ import annotations

import ast
import pathlib

import mjxswarm

PKG = pathlib.Path(mjxswarm.__file__).parent
RANK = {'config': 0, 'cliargs': 0, 'runio': 0, 'sharding': 0, 'benchmarks': 0, 'sim': 1, 'measures': 2, 'evo': 3, 'rl': 3,
        'analysis': 4, 'experiments': 5, 'cli': 6, 'analyze': 6, '__main__': 6, '__init__': 6}


def _modules():
  for path in sorted(PKG.rglob('*.py')):
    rel = path.relative_to(PKG).with_suffix('')
    yield '.'.join(('mjxswarm',) + rel.parts).removesuffix('.__init__'), rel.parts[0], path


def _imports(tree):
  """(module imported, names taken from it, line) of every mjxswarm import in ``tree``."""
  for node in ast.walk(tree):
    if isinstance(node, ast.ImportFrom) and node.module and node.module.split('.')[0] == 'mjxswarm':
      for alias in node.names:
        # `from mjxswarm.sim import physics` imports a module; `from mjxswarm.sim.physics import Env` a name
        yield node.module, alias.name, node.lineno
    elif isinstance(node, ast.Import):
      for alias in node.names:
        if alias.name.split('.')[0] == 'mjxswarm':
          yield alias.name, None, node.lineno


def _layer(dotted: str, alias=None) -> str:
  parts = dotted.split('.')
  if len(parts) == 1:  # `from mjxswarm import sharding` (a module) or `import Env` (an export)
    return alias if alias in RANK else '__init__'
  return parts[1]


def test_every_module_has_a_layer():
  assert {top.removesuffix('.py') for _, top, _ in _modules()} <= set(RANK)


def test_imports_go_down_the_layers_and_learners_stay_apart():
  bad = []
  for name, top, path in _modules():
    layer = top.removesuffix('.py')
    for target, alias, line in _imports(ast.parse(path.read_text())):
      other = _layer(target, alias)
      if other == layer or (other == '__init__' and layer in ('cli', '__main__')):
        continue
      if RANK[other] > RANK[layer] or {layer, other} == {'evo', 'rl'}:
        bad.append(f'{path.relative_to(PKG.parent)}:{line} ({layer}) imports {target} ({other})')
  assert not bad, '\n'.join(bad)


def test_no_module_imports_another_modules_private_names():
  bad = []
  for name, _, path in _modules():
    tree = ast.parse(path.read_text())
    modules = {}  # local name -> mjxswarm module it is bound to
    for target, alias, line in _imports(tree):
      if alias is not None and alias.startswith('_') and not alias.startswith('__'):
        bad.append(f'{path.relative_to(PKG.parent)}:{line} imports {target}.{alias}')
    for node in ast.walk(tree):
      if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith('mjxswarm'):
        for a in node.names:
          modules[a.asname or a.name] = f'{node.module}.{a.name}'
    for node in ast.walk(tree):
      if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
          and node.value.id in modules and node.attr.startswith('_') and not node.attr.startswith('__')
          and modules[node.value.id] != name):
        bad.append(f'{path.relative_to(PKG.parent)}:{node.lineno} uses {node.value.id}.{node.attr}')
  assert not bad, '\n'.join(bad)


def test_the_checker_sees_a_violation(tmp_path):
  """The rules above catch what they are meant to (a checker that cannot fail checks nothing)."""
  src = 'from mjxswarm.rl import ppo\nfrom mjxswarm.evo.fitness import _private\nfrom mjxswarm import runio\n'
  found = list(_imports(ast.parse(src)))
  assert [(_layer(t, a), a) for t, a, _ in found] == [('rl', 'ppo'), ('evo', '_private'), ('runio', 'runio')]
  assert RANK['rl'] == RANK['evo'] and RANK['sim'] < RANK['measures'] < RANK['evo'] < RANK['experiments']


def test_every_subpackage_is_installed():
  """pyproject.toml lists its packages by hand: a new subpackage must be on the list, or a
  non-editable install would lack it."""
  import tomllib

  listed = set(tomllib.loads((PKG.parent / 'pyproject.toml').read_text())['tool']['setuptools']['packages'])
  found = {'.'.join(('mjxswarm',) + p.parent.relative_to(PKG).parts) for p in PKG.rglob('__init__.py')}
  assert found <= listed, sorted(found - listed)
