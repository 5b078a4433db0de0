"""The Ch3 analyses as named condition sets (``mjxswarm.analysis.condition_sets``): the configs
each set builds (Fig 3.10's steps, §3.4's sensor masks, Fig 3.12's α/β regions), names refused
before anything compiles, the sensor masks as arguments of one compiled program that give what
a program built with the mask gives, Table 3.3's count table against a hand count, and
``analyze evaluate --conditions`` -> ``analyze compare --count-by trial`` end to end on a tiny
hand-made ch3-step run."""

import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxswarm import analyze, runio
from mjxswarm.analysis import condition_sets, evaluate, table
from mjxswarm.evo import configs, program, seeding
from mjxswarm.experiments import presets, recipes
from mjxswarm.sim import scene as scene_lib, sensors

TINY = ('trials=2', 'population=3', 'robots=2', 'steps=4', 'physics.impl=jax')
RECIPE = recipes.Recipe('evolve', 'ch3-step', 'C', TINY)


def _config(setting='C', seeded=True, extra=()):
  return configs.apply_overrides(presets.preset('ch3-step', setting, seeded=seeded), list(extra))


def _last(config, condition):
  return configs.apply_overrides(config, list(condition.overrides)).stages[-1]


# ----------------------------------------------------------------------------- the sets


def test_steps_are_fig_3_10s_heights_and_faces_and_only_touch_the_evaluated_stage():
  config = _config()  # Env-1 then Env-2: the overrides must reach stage 1 only
  conds = condition_sets.condition_set('ch3-steps', config)
  assert [c.label for c in conds] == [f'step{i}' for i in range(1, 8)]
  arena = {c.label: _last(config, c).scene.arena for c in conds}
  assert arena['step1'] == config.stages[-1].scene.arena  # step 1 is Env-2's own 0.36 m step
  assert [arena[f'step{i}'].height for i in (1, 2, 3)] == [0.36, 0.45, 0.54]  # §3.3
  assert arena['step6'].face == 'acute' and arena['step7'].face == 'obtuse'
  # acute: the top edge overhangs the foot; obtuse: the face leans back like a ramp
  assert arena['step6'].face_foot > arena['step6'].x_face > arena['step7'].face_foot
  for i in (4, 5):  # "advanced tasks": the 0.36 m vertical step in another corridor (ours)
    a = arena[f'step{i}']
    assert (a.height, a.face) == (0.36, 'vertical') and a.width != config.stages[-1].scene.arena.width
  assert arena['step4'].width < 4.0 < arena['step5'].width
  for c in conds:
    cfg = configs.apply_overrides(config, list(c.overrides))
    assert cfg.stages[0] == config.stages[0]
    scene_lib.check_placement(cfg.stages[-1].scene)  # every start slot inside the corridor
    # what climbing counts stays where fitness_3 counts it (Eq 3.4)
    assert cfg.stages[-1].scene.arena.x_step == cfg.stages[-1].fitness_params.x_step == 16.5
  assert dict(conds[2].values) == {'step': '3'}


def test_ablation_masks_are_section_3_4s_settings():
  config = _config(seeded=False)  # one stage: the overrides carry no prefix
  conds = condition_sets.condition_set('ch3-ablation', config)
  assert [c.label for c in conds] == list(condition_sets.ABLATION)
  assert all(not o.startswith('stage') for c in conds for o in c.overrides)
  mask = {c.label: _last(config, c).sensors.mask for c in conds}
  for label, m in mask.items():
    assert m == sensors.ablation(label)
  assert mask['I'] == sensors.SensorMask()
  assert not mask['II'].camera and mask['II'].ir_front == 'all'
  assert (mask['III'].ir_front, mask['IV'].ir_front) == ('robots', 'objects')
  assert (mask['V'].ir_bottom, mask['VI'].ir_bottom) == ('robots', 'objects')
  assert (mask['VII'].ir_shell, mask['VIII'].ir_shell) == ('robots', 'objects')
  # IX: settings II-VIII together, i.e. the camera and every IR channel off
  ix = mask['IX']
  assert not ix.camera and not ix.ir_channels().any()


def test_alpha_beta_split_the_corridor_before_the_face_and_follow_the_step():
  config = _config()
  conds = condition_sets.condition_set('ch3-alpha-beta', config)
  assert [c.label for c in conds] == ['I', 'alpha', 'beta']
  arena = config.stages[-1].scene.arena
  x = condition_sets.split_x(config)
  # α is the long stretch from the start, β the short one just in front of the face (Fig 3.12);
  # robots re-placed after a climb start in α
  assert arena.x_face - arena.replace_back < x < arena.x_face
  assert x - arena.x_start > arena.x_face - x
  off = {c.label: _last(config, c).sensors.mask.camera_off_x for c in conds}
  assert off == {'I': None, 'alpha': (-math.inf, x), 'beta': (x, math.inf)}
  moved = _config(extra=['stage1.scene.arena.x_face=14', 'stage1.scene.arena.replace_back=4'])
  assert condition_sets.split_x(moved) == pytest.approx(x - 1.0)


def test_a_named_set_combines_with_vary_and_fixed():
  config = _config(seeded=False)
  named = condition_sets.condition_set('ch3-alpha-beta', config)
  both = condition_sets.combine(named, evaluate.conditions(['fitness.k2=0,1'], ['steps=5']))
  assert [c.label for c in both] == ['I fitness.k2=0', 'alpha fitness.k2=0', 'beta fitness.k2=0'] + [
    'I fitness.k2=1',
    'alpha fitness.k2=1',
    'beta fitness.k2=1',
  ]
  assert both[1].overrides[:2] == ('steps=5', 'fitness.k2=0') and both[1].overrides[2:] == named[1].overrides
  assert dict(both[4].values) == {'sensors': 'alpha', 'fitness.k2': '1'}
  assert condition_sets.combine(named, evaluate.conditions()) == named


def test_bad_names_and_arenas_are_refused_with_the_allowed_ones():
  with pytest.raises(ValueError, match=r"allowed: \['ch3-steps', 'ch3-ablation', 'ch3-alpha-beta'\]"):
    condition_sets.condition_set('ch3-step')
  corridor = presets.preset('ch4-exp1', '1-A')
  for name in ('ch3-steps', 'ch3-alpha-beta'):
    with pytest.raises(ValueError, match="'corridor' arena"):
      condition_sets.condition_set(name, corridor)
  # the --help of analyze evaluate names every set
  text = analyze.parser()._subparsers._group_actions[0].choices['evaluate'].format_help()
  assert all(n in ' '.join(text.split()) for n in condition_sets.NAMES)


def test_config_overrides_read_a_region_into_an_optional_field():
  cfg = configs.apply_overrides(_config(seeded=False), ['sensors.mask.camera_off_x=-inf,12'])
  assert cfg.stages[0].sensors.mask.camera_off_x == (-math.inf, 12.0)
  with pytest.raises(ValueError, match='camera_off_x'):
    configs.apply_overrides(_config(seeded=False), ['sensors.mask.camera_off_x=12,-inf'])


# ----------------------------------------------------------------------------- Table 3.3 counts


def _hand_table():
  """Two trials of two controllers, conditions I / II / III, 20 evaluations each, every
  condition I's values shifted by 0 (no change) or +-15 (a significant rise or fall)."""
  k = np.arange(20, dtype=float)
  rows = []
  plan = {  # controller: (trial, II shift, III shift)
    'c0': (0, -15.0, 0.0),
    'c1': (0, 0.0, 15.0),
    'c2': (1, -15.0, -15.0),
    'c3': (1, -15.0, 0.0),
  }
  for name, (trial, d2, d3) in plan.items():
    for cond, shift in (('I', 0.0), ('II', d2), ('III', d3)):
      for i, v in enumerate(k + shift):
        rows.append((name, trial, cond, i, v))
  cols = list(zip(*rows))
  t = table.make_table(
    dict(controller=cols[0], trial=cols[1], condition=cols[2], evaluation=cols[3], fitness_3=cols[4])
  )
  # hand count of significant decreases: II: c0 (trial 0), c2 and c3 (trial 1); III: c2
  return t, {'0': {'II': 1, 'III': 0}, '1': {'II': 2, 'III': 1}, 'Total': {'II': 3, 'III': 1}}


def test_compare_count_by_trial_gives_table_3_3s_layout_and_the_hand_count(tmp_path):
  t, hand = _hand_table()
  path = table.write_csv(tmp_path / 'evaluation.csv', t)
  out = tmp_path / 'cmp'
  base = ['compare', str(path), '--value', 'fitness_3', '--by', 'controller', '--reference', 'I']
  base += ['--count-by', 'trial', '--correction', 'none']
  assert analyze.main(base + ['--alternative', 'less', '--out', str(out)]) == 0
  got = table.read_csv(out / 'fitness_3_count_table.csv')
  assert list(got) == ['trial', 'II', 'III']
  rows = {str(r).replace('.0', ''): {c: int(got[c][i]) for c in ('II', 'III')} for i, r in enumerate(got['trial'])}
  assert rows == hand
  md = (out / 'fitness_3_stats.md').read_text()
  assert '| trial | II | III |' in md and '| Total | 3 | 1 |' in md
  assert 'one-sided, lower' in md
  # two-sided: c1's rise in III is significant but is no decrease, so the counts stay
  assert analyze.main(base + ['--out', str(tmp_path / 'two')]) == 0
  two = table.read_csv(tmp_path / 'two' / 'fitness_3_count_table.csv')
  assert [int(v) for v in two['III']] == [0, 1, 1]


def test_count_by_needs_a_reference_and_a_column(tmp_path, capsys):
  path = table.write_csv(tmp_path / 'evaluation.csv', _hand_table()[0])
  base = ['compare', str(path), '--value', 'fitness_3', '--by', 'controller']
  assert analyze.main(base + ['--count-by', 'trial']) == 2
  assert 'against a --reference' in capsys.readouterr().err
  assert analyze.main(base + ['--reference', 'I', '--count-by', 'run']) == 2
  assert 'no such column' in capsys.readouterr().err


# ----------------------------------------------------------------------------- end to end


def _hand_run(run_dir, config, theta):
  """A run directory with a final GA population ``theta`` (trials, population, dim) and best
  genomes ``theta[:, 0]``, as an evolution's checkpoint would hold (no evolution runs)."""
  run_dir.mkdir()
  state = seeding.population_from_genomes(config, theta[:, 0])
  runio.save_tree(run_dir / 'checkpoint.msgpack', state.replace(population=jnp.asarray(theta)))
  (run_dir / 'config.json').write_text(json.dumps(runio.as_json(config.facts())))
  np.save(run_dir / 'best_genomes.npy', theta[:, 0])
  RECIPE.save(run_dir)


@pytest.fixture(scope='module')
def ablated(tmp_path_factory):
  """``analyze evaluate RUN --top 2 --conditions ch3-ablation`` of a tiny two-stage ch3-step
  run (2 trials x 3 individuals, 2 robots, 4 steps), 3 placements, then Table 3.3's compare."""
  tmp = tmp_path_factory.mktemp('ch3')
  config = RECIPE.config()
  dim = config.make_controller().genome_size
  theta = np.random.default_rng(0).normal(0.0, 0.5, (2, 3, dim)).astype(np.float32)
  run = tmp / 'run'
  _hand_run(run, config, theta)
  out = tmp / 'ablation'
  args = ['evaluate', str(run), '--top', '2', '--screen-evaluations', '2', '--conditions', 'ch3-ablation']
  assert analyze.main(args + ['--evaluations', '3', '--batch', '4', '--out', str(out)]) == 0
  cmp = tmp / 'cmp'
  args = ['compare', str(out / 'evaluation.csv'), '--value', 'fitness_3', '--by', 'controller']
  args += ['--reference', 'I', '--count-by', 'trial', '--correction', 'none', '--alternative', 'less']
  assert analyze.main(args + ['--out', str(cmp)]) == 0
  meta = json.loads((out / 'evaluation.json').read_text())
  return config, table.read_csv(out / 'evaluation.csv'), meta, table.read_csv(cmp / 'fitness_3_count_table.csv')


@pytest.mark.slow
def test_evaluate_conditions_runs_every_setting_in_one_compiled_program(ablated):
  """About 40 s on a 2-core CPU: the screening program and the one ablation program."""
  config, t, meta, _ = ablated
  assert meta['condition_set'] == 'ch3-ablation'
  assert [c['label'] for c in meta['conditions']] == list(condition_sets.ABLATION)
  assert meta['conditions'][1]['overrides'] == ['stage1.sensors.mask.camera=false']
  labels = sorted(set(t['controller']))
  assert len(labels) == 4  # the top 2 of each trial
  assert sorted({int(x) for x in t['trial']}) == [0, 1]
  for (cond,), sub in table.group_by(t, ['condition']):
    assert table.rows(sub) == 4 * 3 and set(sub['sensors']) == {cond}
  assert len({str(c) for c in t['condition']}) == len(condition_sets.ABLATION)
  compiled = [x['compiled'] for x in meta['timings']]
  assert compiled == [True] + [False] * (len(condition_sets.ABLATION) - 1)
  assert np.isfinite(t['total']).all()


@pytest.mark.slow
def test_the_count_table_has_a_row_per_trial_and_a_total(ablated):
  _, t, _, counts = ablated
  assert list(counts) == ['trial'] + list(condition_sets.ABLATION[1:])
  assert [str(r).replace('.0', '') for r in counts['trial']] == ['0', '1', 'Total']
  for c in condition_sets.ABLATION[1:]:
    col = [int(v) for v in counts[c]]
    assert col[0] + col[1] == col[2] and 0 <= col[2] <= 4


@pytest.mark.slow
def test_a_mask_passed_to_the_shared_program_equals_the_mask_compiled_in(ablated):
  """Setting IX through the shared program (the mask an argument) gives what an episode whose
  sensors were built with IX gives (the mask compiled in), on the same placement; and IX
  changes the observations, so the check can fail."""
  config, t, _, _ = ablated
  cond = condition_sets.condition_set('ch3-ablation', config)[-1]
  cfg = configs.apply_overrides(config, list(cond.overrides))
  g = np.random.default_rng(0).normal(0.0, 0.5, (1, config.make_controller().genome_size)).astype(np.float32)
  ev = evaluate.Reevaluator(evaluations=1, seed=3, batch=1)
  shared = {c.label: ev(config, ['g'], g, c) for c in (condition_sets.condition_set('ch3-ablation', config)[0], cond)}
  assert [x.compiled for x in ev.timings] == [True, False]
  s = len(cfg.stages) - 1
  sc, env, sense, ctrl, fit = program.stage_parts(cfg, s, 1)
  assert sense.config.mask == sensors.ablation('IX')
  key = ev.keys()[0]
  state, acc, _ = jax.jit(
    lambda gg, k: program.episode(env, sense, ctrl, fit, cfg.stages[s].steps, gg, k, cfg.stages[s].fitness_params)
  )(jnp.asarray(g[0]), key)
  x = float(state.data.xpos[sc.index.torso_body][:, 0].mean())
  assert shared['IX']['x_final'][0] == pytest.approx(x, abs=1e-5)
  assert shared['IX']['x_final'][0] != pytest.approx(float(shared['I']['x_final'][0]), abs=1e-6)


def test_a_bad_set_name_fails_before_any_source_is_read_or_compiled(tmp_path, capsys, monkeypatch):
  def fail(*_):
    raise AssertionError('compiled')

  monkeypatch.setattr(evaluate.Reevaluator, '_program', fail)
  rc = analyze.main(['evaluate', str(tmp_path / 'missing'), '--conditions', 'ch3-ablations', '--out', str(tmp_path)])
  assert rc == 2
  err = capsys.readouterr().err
  assert "unknown condition set; allowed: ['ch3-steps', 'ch3-ablation', 'ch3-alpha-beta']" in err


def test_steps_on_a_run_without_a_step_fail_before_compiling(tmp_path, capsys, monkeypatch):
  def fail(*_):
    raise AssertionError('compiled')

  monkeypatch.setattr(evaluate.Reevaluator, '_program', fail)
  g = tmp_path / 'g.npy'
  cfg = presets.preset('ch4-exp1', '1-A')
  np.save(g, np.zeros((1, cfg.make_controller().genome_size), np.float32))
  args = ['evaluate', str(g), '--preset', 'ch4-exp1', '--setting', '1-A', '--conditions', 'ch3-steps']
  assert analyze.main(args + ['--out', str(tmp_path / 'o')]) == 2
  assert "'corridor' arena" in capsys.readouterr().err


@pytest.mark.slow
def test_one_robot_setting_d_gets_the_swarm_columns_as_nan(ablated):
  """Setting D's one-robot rows sit in one table beside C's swarm rows (Fig 3.8): the same
  columns, the measurement factors NaN."""
  _, t, _, _ = ablated
  d = configs.apply_overrides(presets.preset('ch3-step', 'D', seeded=False), ['steps=4', 'physics.impl=jax'])
  assert d.stages[-1].scene.robots == 1
  g = np.zeros((1, d.make_controller().genome_size), np.float32)
  cond = condition_sets.condition_set('ch3-ablation', d)[0]
  one = evaluate.Reevaluator(evaluations=1, batch=1)(d, ['d'], g, cond)
  assert list(one) == [c for c in t if c != 'trial']
  assert all(np.isnan(one[f]).all() for f in evaluate.FACTORS)
  assert np.isfinite(one['total']).all()
