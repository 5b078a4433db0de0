"""recipe.json: a run's preset, setting and overrides rebuild exactly the config the command
line made (no compilation)."""

import dataclasses

import pytest

from mjxswarm import cli
from mjxswarm.evo import configs
from mjxswarm.experiments import presets, recipes


def test_a_saved_recipe_rebuilds_the_same_config(tmp_path):
  r = recipes.Recipe(
    'evolve', 'ch4-exp1', '1-C', ('steps=30', 'fitness.k2=0.5'), ('es.sigma_init=0.01,0.02',), trials=2, seeded=False
  )
  r.save(tmp_path)
  back = recipes.Recipe.load(tmp_path)
  assert back == r
  made = back.config()
  want = configs.apply_overrides(
    dataclasses.replace(presets.preset('ch4-exp1', '1-C', seeded=False), trials=2), ['steps=30', 'fitness.k2=0.5']
  )
  want = dataclasses.replace(want, sweep=(('es.sigma_init', ('0.01', '0.02')),), trials=4)
  assert made == want
  assert back.config(['steps=40']).stages[-1].steps == 40  # extra overrides come after the recipe's


def test_train_recipes_set_the_seeds():
  r = recipes.Recipe('train', 'ch7-line', 'D', ('episode_steps=100',), trials=3)
  c = r.config()
  assert c.seeds == 3 and c.task.episode_steps == 100


def test_bad_recipes_are_refused(tmp_path):
  with pytest.raises(ValueError, match='Recipe.kind'):
    recipes.Recipe('fly', 'ch4-exp0')
  with pytest.raises(ValueError, match='ch7-line'):
    recipes.Recipe('evolve', 'ch7-line')
  with pytest.raises(ValueError, match='no recipe.json'):
    recipes.Recipe.load(tmp_path)
  (tmp_path / 'recipe.json').write_text('{"kind": "evolve"}')
  with pytest.raises(ValueError, match='not a recipe'):
    recipes.Recipe.load(tmp_path)


def test_evolve_writes_the_recipe_of_its_command_line(tmp_path, monkeypatch):
  """`mjxswarm evolve` saves the recipe before it runs (the evolution itself is patched out)."""
  from mjxswarm.evo import evolve

  def stop(config, out, **kw):
    raise SystemExit(7)

  monkeypatch.setattr(evolve, 'evolve', stop)
  out = tmp_path / 'run'
  args = ['evolve', 'ch4-exp0', '--setting', '0-A', '--trials', '2', '--set', 'steps=25', '--out', str(out)]
  with pytest.raises(SystemExit):
    cli.main(args + ['--sweep', 'fitness.k1=1,2'])
  r = recipes.Recipe.load(out)
  assert (r.preset, r.setting, r.trials, r.overrides, r.sweep) == ('ch4-exp0', '0-A', 2, ('steps=25',), ('fitness.k1=1,2',))
  assert r.config().trials == 4



def test_a_resumed_run_keeps_its_recipe_and_an_unwritable_folder_names_out(tmp_path):
  first = recipes.Recipe('evolve', 'demo', overrides=('steps=10',))
  first.save(tmp_path)
  recipes.Recipe('evolve', 'demo', overrides=('steps=20',)).save(tmp_path, resume=True)
  assert recipes.Recipe.load(tmp_path) == first
  (tmp_path / 'file').write_text('')
  with pytest.raises(ValueError, match='argument --out'):
    first.save(tmp_path / 'file' / 'run')
