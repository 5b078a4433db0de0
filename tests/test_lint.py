"""The package, its tests and scripts pass the lint configured in pyproject.toml (ruff:
undefined and unused names and imports, syntax errors), and the package and scripts are
formatted as ``ruff format`` writes them (2-space indent, 120 columns, quotes as written)."""
from __future__ import annotations

import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).parents[1]


def test_ruff_check_is_clean():
  if shutil.which('ruff') is None and subprocess.run([sys.executable, '-m', 'ruff', '--version'],
                                                     capture_output=True).returncode != 0:
    pytest.fail("ruff is not installed; it is in the test extra: pip install -e '.[test]'")
  r = subprocess.run([sys.executable, '-m', 'ruff', 'check', '--output-format', 'concise',
                      'mjxswarm', 'tests', 'scripts'], cwd=ROOT, capture_output=True, text=True)
  assert r.returncode == 0, r.stdout + r.stderr


def test_ruff_format_is_clean():
  r = subprocess.run([sys.executable, '-m', 'ruff', 'format', '--check', 'mjxswarm', 'scripts'],
                     cwd=ROOT, capture_output=True, text=True)
  assert r.returncode == 0, 'run `ruff format mjxswarm scripts`:\n' + r.stdout + r.stderr


def test_docs_stay_small():
  """docs/ holds reference pages and small figures only: under 5 MB in all, no file over 1 MB
  (checkpoints, long CSVs and big GIFs stay out of git)."""
  files = [p for p in (ROOT / 'docs').rglob('*') if p.is_file()]
  sizes = {str(p.relative_to(ROOT)): p.stat().st_size for p in files}
  assert sum(sizes.values()) < 5_000_000, sorted(sizes.items(), key=lambda kv: -kv[1])[:5]
  big = {k: v for k, v in sizes.items() if v > 1_000_000}
  assert not big, big


def test_experiment_recipes_parse_and_call_scripts_that_exist():
  """Every shell recipe in scripts/experiments parses (``bash -n``) and every
  ``python scripts/X.py`` it runs is a script of the repository (a recipe runs for hours on a
  GPU; a typo must not surface there)."""
  import re
  recipes = sorted((ROOT / 'scripts' / 'experiments').glob('*.sh'))
  assert recipes
  missing = []
  for path in recipes:
    r = subprocess.run(['bash', '-n', str(path)], capture_output=True, text=True)
    assert r.returncode == 0, f'{path.name}: {r.stderr}'
    for script in re.findall(r'python3? (scripts/[\w/]+\.py)', path.read_text()):
      if not (ROOT / script).is_file():
        missing.append(f'{path.name}: {script}')
  assert not missing, missing
