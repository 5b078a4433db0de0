"""Every public function of the package carries type annotations: each parameter (but
``self``/``cls``) and the return value of a module-level function whose name does not start
with ``_``, and of a public method of a public module-level class.  Pure AST: the package is
not imported."""
from __future__ import annotations

import ast
import pathlib

PKG = pathlib.Path(__file__).parents[1] / 'mjxswarm'
FUNCTIONS = (ast.FunctionDef, ast.AsyncFunctionDef)


def _missing(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> list[str]:
  """What ``fn`` lacks: its unannotated parameters (but ``self``/``cls``) and ``return``."""
  a = fn.args
  params = a.posonlyargs + a.args + a.kwonlyargs + [p for p in (a.vararg, a.kwarg) if p is not None]
  out = [p.arg for p in params if p.annotation is None and p.arg not in ('self', 'cls')]
  if fn.returns is None:
    out.append('return')
  return out


def _unannotated(tree: ast.Module, module: str, methods: bool = False) -> list[str]:
  """``module:function (what is missing)`` for each public top-level function of ``tree``
  (with ``methods``: each public method of a public top-level class) lacking an annotation."""
  found = []
  for node in tree.body:
    if isinstance(node, FUNCTIONS) and not methods and not node.name.startswith('_'):
      if _missing(node):
        found.append(f'{module}:{node.name} ({", ".join(_missing(node))})')
    elif isinstance(node, ast.ClassDef) and methods and not node.name.startswith('_'):
      for m in node.body:
        if isinstance(m, FUNCTIONS) and not m.name.startswith('_') and _missing(m):
          found.append(f'{module}:{node.name}.{m.name} ({", ".join(_missing(m))})')
  return found


def _modules():
  for path in sorted(PKG.rglob('*.py')):
    rel = path.relative_to(PKG.parent).with_suffix('')
    yield '.'.join(rel.parts).removesuffix('.__init__'), ast.parse(path.read_text(), str(path))


def test_public_functions_are_annotated():
  bad = [line for module, tree in _modules() for line in _unannotated(tree, module)]
  assert not bad, 'public functions without full type annotations:\n' + '\n'.join(bad)


def test_public_methods_of_public_classes_are_annotated():
  bad = [line for module, tree in _modules() for line in _unannotated(tree, module, methods=True)]
  assert not bad, 'public methods without full type annotations:\n' + '\n'.join(bad)


def test_the_checker_sees_a_violation():
  """The checker catches what it is meant to (a checker that cannot fail checks nothing)."""
  src = '''
def good(x: int, *args: int, y: str = '', **kw: float) -> None: ...
def no_return(x: int): ...
def no_param(x, y: int) -> int: ...
async def no_kwargs(**kw) -> None: ...
def _private(x): ...
class Public:
  def method(self, x) -> None: ...
  def ok(self) -> int: ...
  def __init__(self, x): ...
  @classmethod
  def make(cls) -> 'Public': ...
class _Private:
  def method(self, x): ...
'''
  tree = ast.parse(src)
  assert _unannotated(tree, 'm') == ['m:no_return (return)', 'm:no_param (x)', 'm:no_kwargs (kw)']
  assert _unannotated(tree, 'm', methods=True) == ['m:Public.method (x)']
  assert PKG.is_dir() and any(True for _ in _modules())
