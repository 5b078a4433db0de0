"""``mjxswarm analyze report``: a markdown page of one run."""

from __future__ import annotations

import argparse
import json
import pathlib
from typing import List

import numpy as np
from mjxswarm.analyze.common import load_sources, log
from mjxswarm.analyze.evaluating import evaluate_source, evaluation_checks, evaluation_warnings, save_series
from mjxswarm.analyze.recordings import Recorded, series_figures, trial_genome


# --------------------------------------------------------------------------- report
def _md_facts(config, recipe) -> str:
  rows = [('preset', recipe.preset), ('setting', recipe.setting or '(default)')]
  rows += [('overrides', ' '.join(f'`{o}`' for o in recipe.overrides) or '(none)')]
  if recipe.sweep:
    rows.append(('sweep', ' '.join(f'`{o}`' for o in recipe.sweep)))
  if recipe.kind == 'evolve':
    rows += [
      ('strategy', f'{config.strategy} (λ = {config.population}, trials = {config.trials})'),
      ('controller', f'{config.controller} ({config.make_controller().genome_size} parameters)'),
    ]
    for i, st in enumerate(config.stages):
      rows.append(
        (
          f'stage {i}',
          f'{st.name}: {type(st.scene.arena).__name__}, {st.scene.robots} robots, {st.generations} generations, '
          f'T = {st.steps}, M = {st.evaluations}, fitness {st.fitness}',
        )
      )
  else:
    if config.settings:
      rows.append(('settings', f'{", ".join(config.settings)} side by side ({config.trainings} trainings)'))
    rows += [('seeds', str(config.seeds)), ('updates', str(config.ppo.updates))]
  return '\n'.join(['| | |', '|---|---|'] + [f'| {a} | {b} |' for a, b in rows])


def cmd_report(args: argparse.Namespace) -> int:
  """A markdown page of one run: configuration, curves, re-evaluation with statistics, pictures."""
  import jax

  from mjxswarm.analysis import evaluate, figures, maps, stats, table, torso, video
  from mjxswarm.evo import program
  from mjxswarm.experiments import recipes

  run = pathlib.Path(args.run)
  recipe = recipes.Recipe.load(run)
  if args.video and recipe.kind != 'evolve':
    raise ValueError(f'--video: {run} is a {recipe.kind} run; videos are of evolved genomes (an evolve run)')
  if args.rough and recipe.kind != 'train':
    raise ValueError(f'--rough: {run} is an {recipe.kind} run; --rough is the rough task of a PPO run (D″)')
  config = recipe.config(args.set)
  out = pathlib.Path(args.out or run / 'report')
  out.mkdir(parents=True, exist_ok=True)
  conds = evaluate.conditions(args.vary, args.fixed)
  md = [f'# {run.name}: {recipe.preset} {recipe.setting or ""}'.rstrip(), '', '## Configuration', '']
  md += [_md_facts(config, recipe), '']
  if (run / 'summary.json').is_file():
    summ = json.loads((run / 'summary.json').read_text())
    env = summ.get('environment', {})
    md += [
      f'Ran {summ.get("generations_done", summ.get("updates_done", "?"))} generations/updates in '
      f'{summ.get("wall_s", float("nan")):.0f} s on {env.get("device", "?")} '
      f'(physics {env.get("physics_backend", "?")}).',
      '',
    ]
  md += ['## Learning curves', '']
  if recipe.kind == 'evolve':
    figures.curves(run, ['best_so_far', 'mean'], out / 'curves.png', title=run.name)
  else:
    figures.curves(run, 'reward', out / 'curves.png', x='update', title=run.name)
  md += ['![curves](curves.png)', '']
  args.sources, args.population, args.top = [str(run)], False, None
  src = load_sources(args)[0]
  ev = evaluate.Reevaluator(args.evaluations, args.seed, args.batch, log=log)
  tables, series = evaluate_source(src, conds, ev, args)
  result = table.concat(tables)
  table.write_csv(out / 'evaluation.csv', result)
  value = 'total' if recipe.kind == 'evolve' else 'return'
  group, by = ('controller', None) if len(conds) == 1 else ('condition', 'controller')
  res = stats.compare(result, value, group, by=by, reference=args.reference)
  if len(set(result['controller'])) > 1:  # every controller ran on the same placements: paired
    res['paired'] = stats.pairwise_paired(
      result, value, 'controller', pair='evaluation', by='condition' if len(conds) > 1 else None
    )
  md += [
    '## Re-evaluation',
    '',
    f'{args.evaluations} fresh placements (seed {args.seed}) per controller and condition; '
    f'conditions: {", ".join(c.label for c in conds)}. Table: [evaluation.csv](evaluation.csv).',
    '',
  ]
  for w in evaluation_warnings(result, evaluation_checks(result, policies=recipe.kind == 'train')):
    log(f'warning: {w}')
    md += [f'**Warning:** {w}.', '']
  for name in ('describe', 'kruskal', 'pairwise', 'paired', 'count'):
    if name in res:
      md += [f'### {name}', '', table.markdown(res[name]), '']
  figures.box_plot(result, value, group, by=by, pairwise=res['pairwise'], out=out / 'box.png')
  md += ['![box plot](box.png)', '']
  md += ['## Pictures', '']
  first = table.where(result, condition=conds[0].label)  # the best under the first condition
  means = {lab: np.nanmean(table.where(first, controller=lab)[value]) for lab in src.labels}
  best_label = max(means, key=lambda k: -np.inf if not np.isfinite(means[k]) else means[k])
  if recipe.kind == 'evolve':
    trial = src.trials[src.labels.index(best_label)]
    trial, cfg, genome = trial_genome(run, config, trial)
    if args.steps is not None:
      from mjxswarm.evo import configs

      cfg = configs.apply_overrides(cfg, [f'steps={args.steps}'])
    rep = program.Replay(cfg)
    qpos, leds, terms, flags = rep(genome, jax.random.key(args.seed))
    xy = torso.torso_xy(qpos, rep.env.scene.index.root_qpos)
    model = rep.env.scene.model
    maps.trajectories(xy, out / 'trajectories.png', model=model, every=max(1, len(qpos) // 5), title=best_label)
    maps.heat_map(xy, out / 'heat_map.png', model=model, title=best_label)
    md += [
      f'Replay of `{best_label}` (best mean {value} {means[best_label]:.4g}; this placement: total '
      f'{terms.get("total", float("nan")):.4g}, physics flags {flags}).',
      '',
      '![trajectories](trajectories.png) ![heat map](heat_map.png)',
      '',
    ]
    if args.video:
      paths = [out / 'replay.mp4', out / 'replay.gif']
      _, frames, fps = video.write_rollout(rep.env, qpos, leds, paths)
      md += [f'Video: [replay.mp4](replay.mp4) ({frames} frames, {fps:g} fps), ![replay](replay.gif)', '']
  else:
    from mjxswarm.sim import scene as scene_lib

    best = next(s for s in series if s.label == best_label and s.condition == conds[0])
    save_series(out / 'series.npz', best, args.seed, args.rough)
    cfg = evaluate.policy_config(src.config, conds[0])
    task = cfg.rough_task if args.rough and cfg.rough_task is not None else cfg.task
    shown = Recorded('policy', best_label, best.data, cfg, scene_lib.build_scene(task.scene))
    series_figures([shown], out, None, 3)
    md += [
      f'`{best_label}` (best mean {value} {means[best_label]:.4g}) in its {args.evaluations} episodes under '
      f'{conds[0].label!r}: the measurement factors over time (mean ± sd over the episodes; Ch7 Fig 7.8), the '
      'paths of its first episodes (Fig 7.7) and where the robots were. Series: [series.npz](series.npz).',
      '',
      '![factors](factors.png)',
      '',
      '![trajectories](policy_trajectories.png) ![heat map](policy_heat_map.png)',
      '',
    ]
  cmd = ' '.join(['mjxswarm analyze report', str(run)] + _argv_tail(args))
  md += ['## Reproduce', '', '```bash', cmd, '```', '']
  (out / 'report.md').write_text('\n'.join(md))
  print(out / 'report.md')
  return 0


def _argv_tail(args: argparse.Namespace) -> List[str]:
  tail = [f'--evaluations {args.evaluations}', f'--seed {args.seed}']
  tail += [f'--vary {v}' for v in args.vary] + [f'--fixed {v}' for v in args.fixed] + [f'--set {v}' for v in args.set]
  if args.steps is not None:
    tail.append(f'--steps {args.steps}')
  if args.video:
    tail.append('--video')
  if args.rough:
    tail.append('--rough')
  return tail
