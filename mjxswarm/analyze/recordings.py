"""``mjxswarm analyze record``, ``figures`` and ``video``: replays saved as .npz, and the
pictures and films drawn from them, from runs and from tables."""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import time
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np
from mjxswarm.analyze.common import PathLike, best_by, best_genomes, genome_file, log, per_rows, read_tables, recipe_of


# --------------------------------------------------------------------------- recordings
RECORDING_KEYS = ('qpos', 'leds', 'terms', 'flags', 'recipe', 'trial', 'seed', 'evaluation', 'steps', 'genome', 'label')
"""What ``analyze record`` writes: qpos (T+1, nq), leds (T+1, N, 2), terms (JSON), flags, the
recipe (JSON), trial (-1: a genome file's), seed, evaluation (``--evaluation K`` of
``--evaluations N`` as ``[K, N]``; ``[-1, 0]``: the key ``seed`` itself), steps, the genome
and its label."""


def _replay_key(args):
  """The replay's PRNG key: ``seed`` itself, or with ``--evaluation K --evaluations N`` the key
  of row K of ``analyze evaluate --seed SEED --evaluations N``."""
  import jax

  from mjxswarm.analysis import evaluate

  k, n = args.evaluation, args.evaluations
  if k is None and n is None:
    return jax.random.key(args.seed)
  if k is None or n is None:
    raise ValueError(
      '--evaluation K and --evaluations N go together: the placement of row K of '
      '`analyze evaluate --seed SEED --evaluations N`'
    )
  if n < 1 or not 0 <= k < n:
    raise ValueError(f'--evaluation {k}; allowed 0..{n - 1} (--evaluations {n})')
  return evaluate.placement_keys(args.seed, n)[k]


def _narrow(config, trial: int):
  """The sweep-free config of ``trial`` (``config`` itself without a sweep)."""
  from mjxswarm.evo import configs

  return configs.trial_config(config, trial) if config.sweep and trial >= 0 else config


def _among(text: Optional[str], n: int) -> Optional[Tuple[int, int]]:
  if text is None:
    return None
  lo, colon, hi = text.partition(':')
  if not (colon and lo.strip().isdigit() and hi.strip().isdigit() and 0 <= int(lo) < int(hi) <= n):
    raise ValueError(f'--among {text!r}: expected LO:HI with 0 <= LO < HI <= {n} (the run has {n} trials)')
  return int(lo), int(hi)


def trial_genome(
  run: pathlib.Path, config: Any, trial: Optional[int], among: Optional[str] = None
) -> Tuple[int, Any, np.ndarray]:
  """(trial, its config, genome): the best-so-far genome of ``trial`` (None: the trial with the
  best best-so-far fitness, among trials LO..HI-1 with ``among='LO:HI'``)."""
  best = best_genomes(run)
  span = _among(among, len(best))
  if trial is None:
    if not (run / 'best_fitness.npy').is_file():
      raise ValueError(f'{run}: no best_fitness.npy to pick the best trial from; name one with --trial')
    fit = np.load(run / 'best_fitness.npy').reshape(-1).astype(float)
    lo, hi = span or (0, len(fit))
    trial = lo + int(np.argmax(np.where(np.isfinite(fit[lo:hi]), fit[lo:hi], -np.inf)))
  if not 0 <= trial < len(best):
    raise ValueError(f'--trial {trial}; allowed 0..{len(best) - 1}')
  return trial, _narrow(config, trial), best[trial]


def _genome_to_record(args) -> Tuple[Any, Any, int, np.ndarray, str]:
  """(recipe, sweep-free config, trial, genome, label) of ``record``/``video``'s source."""
  head = args.source.partition(':')[0]
  path = pathlib.Path(head)
  if path.is_dir():
    recipe = recipe_of(path, args)
    if recipe.kind != 'evolve':
      raise ValueError(f'{path}: a {recipe.kind} run; recordings are of evolved genomes or PPO policies')
    trial, cfg, genome = trial_genome(path, recipe.config(), args.trial, args.among)
    return recipe, cfg, trial, genome, f'{path.name}:{trial}'
  if head.endswith('.npy'):
    if args.preset is None:
      raise ValueError(f'{args.source}: a .npy genome needs --preset (and --setting, --set) to say its config')
    if args.trial is not None or args.among is not None:
      raise ValueError('--trial/--among pick a run directory\'s trial; pick a row of a .npy file as FILE.npy:ROW')
    recipe = recipe_of(None, args, 'evolve')
    genomes, labels = genome_file(args.source)
    if len(labels) != 1:
      raise ValueError(f'{args.source}: {len(labels)} genomes; record one (FILE.npy:ROW)')
    config = recipe.config()
    return recipe, _narrow(config, 0), -1, np.asarray(genomes).reshape(-1), labels[0]
  raise ValueError(f'{args.source}: neither a run directory nor a .npy file')


def _policy_run(args) -> Optional[Tuple[pathlib.Path, Any]]:
  """``(run, recipe)`` when ``args.source`` is a PPO run directory, else None."""
  path = pathlib.Path(args.source.partition(':')[0])
  if not path.is_dir() or args.preset is not None:
    return None
  recipe = recipe_of(path, args)
  return (path, recipe) if recipe.kind == 'train' else None


def _record_policy(args, run: pathlib.Path, recipe: Any):
  """One episode of a PPO run's policy: the seed ``--trial`` (default: the highest mean info_r1
  over the last 20 % of its updates, as ``ch7_reevaluate.sh`` picks), on the placement of
  ``--seed`` (or of ``--evaluation K`` of ``analyze evaluate``'s episodes: they are split from
  the seed's key as an evolution's re-evaluation's are).  The same tuple as :func:`_replay`
  (genome None)."""
  import jax

  from mjxswarm.rl import evaluation, train

  if args.among is not None:
    raise ValueError('--among picks among an evolution\'s trials; a PPO run\'s seed is --trial')
  if ':' in args.source:
    raise ValueError(f'{args.source}: a PPO run\'s seed is --trial, not RUN_DIR:SEED')
  key = _replay_key(args)
  config = recipe.config()
  trainings = config.trainings
  trial = best_by(run, 'info_r1', list(range(trainings))) if args.trial is None else args.trial
  if not 0 <= trial < trainings:
    raise ValueError(f'--trial {trial}: the run has {trainings} trainings; allowed 0..{trainings - 1}')
  net, obs_stats, update = train.load_policy(config, run)
  net, obs_stats = jax.tree.map(lambda x: x[trial], (net, obs_stats))
  setting = config.training_settings[trial] if config.settings else None
  label = f'{run.name}:{trial}'
  t0 = time.perf_counter()
  rec = evaluation.record_policy(config, net, obs_stats, key, args.steps, setting=setting)
  log(
    f'{label} (update {update}): {len(rec["qpos"]) - 1} steps in {time.perf_counter() - t0:.1f} s (compilation included)'
  )
  terms = {'return': float(rec['reward'].sum()), 'r1': float(rec['r1'].mean()), 'r2': float(rec['r2'].mean())}
  return recipe, config, trial, label, None, rec['qpos'], rec['leds'], terms, int(rec['flagged'])


def _scene_config(config):
  """The scene a recording of ``config`` ran in: an evolution's last stage's, a PPO task's."""
  stages = getattr(config, 'stages', None)
  return stages[-1].scene if stages else config.task.scene


def _replay(args):
  """Replays ``args.source``'s genome, or runs its PPO policy for one episode: (recipe, config,
  trial, label, genome, qpos, leds, terms, flags)."""

  from mjxswarm.evo import program

  policy = _policy_run(args)
  if policy is not None:
    return _record_policy(args, *policy)
  key = _replay_key(args)
  recipe, cfg, trial, genome, label = _genome_to_record(args)
  t0 = time.perf_counter()
  qpos, leds, terms, flags = program.Replay(cfg, steps=args.steps)(genome, key)
  log(f'{label}: {len(qpos) - 1} steps replayed in {time.perf_counter() - t0:.1f} s (compilation included)')
  return recipe, cfg, trial, label, genome, qpos, leds, terms, flags


def cmd_record(args: argparse.Namespace) -> int:
  """One replay of an evolved genome (or one episode of a PPO run's policy), saved for figures
  and videos made elsewhere."""
  out = pathlib.Path(args.out)
  if out.suffix != '.npz':
    raise ValueError(f'--out {out}: a recording is an .npz file')
  recipe, cfg, trial, label, genome, qpos, leds, terms, flags = _replay(args)
  out.parent.mkdir(parents=True, exist_ok=True)
  np.savez_compressed(
    out,
    qpos=qpos,
    leds=leds,
    terms=json.dumps(terms),
    flags=flags,
    recipe=json.dumps(dataclasses.asdict(recipe)),
    trial=trial,
    seed=args.seed,
    evaluation=np.array([-1, 0] if args.evaluation is None else [args.evaluation, args.evaluations]),
    steps=len(qpos) - 1,
    label=label,
    **({} if genome is None else {'genome': np.asarray(genome, np.float32)}),
  )
  log(f'{label}: flags {flags}; ' + ', '.join(f'{k} {v:.4g}' for k, v in sorted(terms.items())))
  print(out)
  return 0


class Recorded(NamedTuple):
  """A recording read back: its arrays, its sweep-free config and the scene it ran in."""

  name: str  # the file's stem
  label: str
  data: Dict[str, Any]  # the .npz's entries (JSON text decoded: terms, recipe)
  config: Any
  scene: Any  # mjxswarm.sim.scene.Scene (C MuJoCo model and index; nothing compiled)


def _stored_recipe(path: pathlib.Path, z, args, kind: str):
  from mjxswarm.experiments import recipes

  if args.preset is not None:
    return recipe_of(None, args, kind)
  if 'recipe' not in z:
    raise ValueError(f'{path}: holds no recipe; name its config with --preset (and --setting, --set)')
  recipe = recipes.Recipe(**json.loads(str(z['recipe'])))
  if recipe.kind != kind:
    raise ValueError(f'{path}: the recipe of a {recipe.kind} run; expected a {kind} run\'s')
  return dataclasses.replace(recipe, overrides=recipe.overrides + tuple(args.set))


def _npz(path: PathLike, need: Sequence[str], what: str) -> Tuple[pathlib.Path, Dict[str, Any]]:
  path = pathlib.Path(path)
  try:
    with np.load(path, allow_pickle=False) as z:
      data = {k: z[k] for k in z.files}
  except (OSError, ValueError) as e:
    raise ValueError(f'{path}: not readable as .npz ({e})') from None
  missing = [k for k in need if k not in data]
  if missing:
    raise ValueError(f'{path}: no {", ".join(missing)}; not {what}')
  return path, data


def read_recording(path: PathLike, args: argparse.Namespace) -> Recorded:
  """A recording of ``analyze record`` (or any .npz with qpos, and leds; ``--preset``
  names the config of one without a recipe), with its scene rebuilt from the recipe."""
  from mjxswarm.sim import scene as scene_lib

  path, z = _npz(path, ('qpos',), 'a recording (analyze record writes one)')
  stored = json.loads(str(z['recipe'])).get('kind') if 'recipe' in z and args.preset is None else None
  recipe = _stored_recipe(path, z, args, 'train' if stored == 'train' else 'evolve')
  trial = int(z['trial']) if 'trial' in z else -1
  config = recipe.config() if recipe.kind == 'train' else _narrow(recipe.config(), trial)
  sc = scene_lib.build_scene(_scene_config(config))
  if z['qpos'].ndim != 2 or z['qpos'].shape[1] != sc.model.nq:
    raise ValueError(
      f'{path}: qpos of shape {z["qpos"].shape}; its config\'s scene has nq = {sc.model.nq} (another --preset/--set?)'
    )
  for k in ('terms', 'recipe'):
    if k in z:
      z[k] = json.loads(str(z[k]))
  if getattr(args, 'last', None) is not None:
    z = last_steps(z, args.last)
  label = str(z['label']) if 'label' in z else path.stem
  return Recorded(path.stem, label, z, config, sc)


def last_steps(data: Dict[str, Any], last: int) -> Dict[str, Any]:
  """A recording's arrays (``qpos``: the reset state and one per step; ``leds``: one row per
  state or per step) cut to its last ``last`` control steps and the state before them, its
  label saying so (``figures --last``: the trajectories of the last steps, Ch5 Fig 5.10)."""
  if isinstance(last, bool) or not isinstance(last, int) or last < 1:
    raise ValueError(f'--last {last!r}: must be an int >= 1 (control steps)')
  out = dict(data)
  total = len(out['qpos'])
  keep = min(last + 1, total)
  out['qpos'] = out['qpos'][-keep:]
  if 'leds' in out and np.ndim(out['leds']) >= 1:
    out['leds'] = out['leds'][total - keep :]  # per state: the last `keep`; per step: the last `keep` - 1
  out['steps'] = np.asarray(keep - 1)
  out['label'] = np.asarray(f'{out.get("label", "recording")} (last {keep - 1} steps)')
  return out


def read_series(path: PathLike, args: argparse.Namespace) -> Recorded:
  """A policy's factors over time (``analyze evaluate --series``), with the scene its
  episodes ran in (the rough task's with ``rough``)."""
  from mjxswarm.analysis import evaluate
  from mjxswarm.sim import scene as scene_lib

  path, z = _npz(path, ('xy',) + evaluate.FACTORS, 'a series (analyze evaluate --series writes one)')
  config = _stored_recipe(path, z, args, 'train').config()
  task = config.rough_task if bool(z.get('rough', False)) and config.rough_task is not None else config.task
  sc = scene_lib.build_scene(task.scene)
  label = str(z['label']) if 'label' in z else path.stem
  return Recorded(path.stem, label, z, config, sc)


# --------------------------------------------------------------------------- figures
def _marks(text: Optional[str]) -> Optional[List[int]]:
  if text is None:
    return None
  try:
    marks = [int(v) for v in text.split(',') if v.strip()]
  except ValueError:
    raise ValueError(f'--marks {text!r}: expected steps, e.g. 400,800') from None
  if any(m < 0 for m in marks):
    raise ValueError(f'--marks {text!r}: steps are >= 0')
  return marks


def _overturn_axis(roll_pitch_deg: np.ndarray) -> str:
  """Which angle is past :func:`stepinfo.overturned`'s limit at a robot's first overturned step:
  'roll' (over its side), 'pitch' (over its nose or tail) or 'both'."""
  from mjxswarm.measures import stepinfo

  roll, pitch = np.abs(np.radians(roll_pitch_deg)) > stepinfo.OVERTURN_RAD
  return 'both' if roll and pitch else 'roll' if roll else 'pitch'


def _recording_figures(recs: List[Recorded], out: pathlib.Path, marks) -> List[pathlib.Path]:
  """Per recording its robots' paths over the arena and a heat map; the torso roll and pitch
  of every recording over time (mean ± sd over its robots); recordings.csv: per recording
  and robot the path's end, the torso's steadiness, flipped (|roll| or |pitch| past 90° at some
  step, :func:`mjxswarm.measures.stepinfo.overturned`), on_back_at_end (at the last step),
  first_overturn_step and overturned_by (roll, pitch or both at that step; empty if never),
  the flags and the fitness terms."""
  from mjxswarm.analysis import figures, maps, plotting, table, torso
  from mjxswarm.measures import stepinfo

  written, rows, axes = [], [], None
  for r in recs:
    qpos = np.asarray(r.data['qpos'])
    roots = np.asarray(r.scene.index.root_qpos)
    xy = torso.torso_xy(qpos, roots)
    model = r.scene.model
    written.append(maps.trajectories(xy, out / f'{r.name}_trajectories.png', model=model, every=marks, title=r.label))
    written.append(maps.heat_map(xy, out / f'{r.name}_heat_map.png', model=model, title=f'{r.label}: occupancy'))
    rp = np.stack([torso.torso_roll_pitch(qpos, int(k)) for k in roots])  # (robots, T, 2)
    axes = figures.factor_series(
      {'torso roll (deg)': rp[..., 0], 'torso pitch (deg)': rp[..., 1]}, label=r.name, ax=axes, columns=2
    )
    terms = r.data.get('terms', {})
    for i, k in enumerate(roots):
      row = dict(recording=r.name, controller=r.label, robot=i, flags=int(r.data.get('flags', 0)))
      row.update(torso.torso_stats(qpos, int(k)))
      over = np.asarray(stepinfo.overturned(*np.radians(rp[i]).T))
      row['flipped'] = int(over.any())
      row['on_back_at_end'] = int(over[-1])
      row['first_overturn_step'] = int(np.argmax(over)) if over.any() else np.nan
      row['overturned_by'] = _overturn_axis(rp[i, np.argmax(over)]) if over.any() else ''
      row.update({t: float(v) for t, v in sorted(terms.items())})
      rows.append(row)
  if axes is not None:
    axes = axes if isinstance(axes, list) else [axes]
    axes[0].figure.suptitle('torso roll and pitch (mean ± sd over robots)', fontsize=10)
    path = out / 'torso.png'
    axes[0].figure.savefig(path, dpi=plotting.DPI)
    written.append(path)
    cols = list(dict.fromkeys(k for row in rows for k in row))
    text = ('recording', 'controller', 'overturned_by')
    t = table.make_table({c: [row.get(c, '' if c in text else np.nan) for row in rows] for c in cols})
    written.append(table.write_csv(out / 'recordings.csv', t))
  return written


def series_figures(
  sers: List[Recorded], out: pathlib.Path, marks: Optional[List[int]], episodes: int
) -> List[pathlib.Path]:
  """Per series its first ``episodes`` episodes' paths over the arena (Ch7 Fig 7.7) and a heat
  map of all; factors.png: the measurement factors over time of every series, mean ± sd
  over its episodes (Fig 7.8)."""
  from mjxswarm.analysis import evaluate, figures, maps, plotting

  written, axes = [], None
  for s in sers:
    xy = np.transpose(np.asarray(s.data['xy'], float), (0, 2, 1, 3))  # (episodes, robots, T, 2)
    model = s.scene.model
    shown = xy[:episodes]
    written.append(
      maps.trajectories(
        shown,
        out / f'{s.name}_trajectories.png',
        model=model,
        every=marks,
        labels=[f'episode {e}' for e in range(len(shown))],
        title=s.label,
      )
    )
    written.append(maps.heat_map(xy, out / f'{s.name}_heat_map.png', model=model, title=f'{s.label}: occupancy'))
    axes = figures.factor_series({f: s.data[f] for f in evaluate.FACTORS}, label=s.name, ax=axes)
  if axes is not None:
    axes[0].figure.suptitle('measurement factors (mean ± sd over episodes)', fontsize=10)
    path = out / 'factors.png'
    axes[0].figure.savefig(path, dpi=plotting.DPI)
    written.append(path)
  return written


def _point_labels(items: Sequence[str]) -> Dict[str, str]:
  """``--point-label POINT=TEXT`` items, split at the last ``=`` (a sweep point holds one)."""
  out = {}
  for item in items:
    point, eq, text = item.rpartition('=')
    if not (eq and point and text):
      raise ValueError(f'--point-label {item!r}: expected POINT=TEXT, e.g. fitness.use_deltas=0=0-A')
    out[point] = text
  return out


def _relabel(t: Dict[str, np.ndarray], columns: Sequence[Optional[str]], labels: Dict[str, str], strict: bool):
  """``t`` with the values of the text ``columns`` that ``labels`` names replaced by their
  labels (a box plot's groups: ``--group sweep`` with ``--point-label fitness.k2=0=1-C``).
  ``strict``: a label that names no value of those columns is an error."""
  cols = [c for c in dict.fromkeys(columns) if c and c in t and np.asarray(t[c]).dtype.kind in 'US']
  seen = {str(v) for c in cols for v in t[c]}
  missing = [k for k in labels if k not in seen]
  if strict and missing:
    raise ValueError(
      f'--point-label {missing[0]}: no value of {" or ".join(cols) or "the --group column"} is {missing[0]!r}; '
      f'values: {", ".join(sorted(seen))}'
    )
  out = dict(t)
  for c in cols:
    out[c] = np.asarray([labels.get(str(v), str(v)) for v in t[c]])
  return out


def cmd_figures(args: argparse.Namespace) -> int:
  """Curves of run directories, box plots of a table (with its pairwise tests), paths, heat
  maps and torso attitude of recordings, factors over time of PPO series."""
  from mjxswarm.analysis import figures, stats

  if not (args.sources or args.recording or args.series):
    raise ValueError('nothing to draw: give run directories, .csv tables, --recording or --series')
  runs = [pathlib.Path(s) for s in args.sources if pathlib.Path(s).is_dir()]
  tables = [pathlib.Path(s) for s in args.sources if s.endswith('.csv')]
  other = [s for s in args.sources if pathlib.Path(s) not in runs + tables]
  if other:
    raise ValueError(f'{other[0]}: neither a run directory nor a .csv table')
  marks = _marks(args.marks)
  labels = getattr(args, 'label', None)
  if labels is not None and len(labels) != len(runs):
    raise ValueError(f'--label: {len(labels)} given for {len(runs)} run directories; give one per run')
  point_labels = _point_labels(getattr(args, 'point_label', []))
  recs = [read_recording(p, args) for p in args.recording]  # read (and checked) before drawing
  sers = [read_series(p, args) for p in args.series]
  names = [r.name for r in recs + sers]
  for name in names:
    if names.count(name) > 1:
      raise ValueError(f'--recording/--series: two files named {name}.npz; their figures would overwrite each other')
  out = pathlib.Path(args.out)
  out.mkdir(parents=True, exist_ok=True)
  written = []
  if runs:
    x = args.x or ('update' if (runs[0] / 'metrics.csv').read_text().startswith('update') else 'generation')
    column = args.column or (['reward'] if x == 'update' else ['best_so_far', 'mean'])
    written.append(
      figures.curves(
        runs,
        column,
        out / 'curves.png',
        labels=labels,
        x=x,
        point_labels=point_labels,
        panels=args.panels,
        smooth=args.smooth,
        stage=args.stage,
      )
    )
  if tables:  # several tables are one (their shared columns), as in ``compare``
    t, values = read_tables(tables, args.value, 'figures', getattr(args, 'source_column', None))
    t = per_rows(t, values, getattr(args, 'per', None), [args.group, args.by], 'figures')
    stem = tables[0].stem if len(tables) == 1 else 'tables'
    if args.group not in t:
      raise ValueError(f'--group {args.group}: no such column; columns: {", ".join(t)}')
    if point_labels:
      t = _relabel(t, [args.group, args.by], point_labels, strict=not runs)
    numeric = np.issubdtype(np.asarray(t[args.group]).dtype, np.number)
    order = np.unique(t[args.group]).tolist() if numeric else None  # numbers ascending, else as they come
    for value in values:
      pairs = stats.pairwise_mannwhitney(t, value, args.group, by=args.by, correction=args.correction)
      written.append(
        figures.box_plot(
          t, value, args.group, by=args.by, order=order, pairwise=pairs, out=out / f'{stem}_{value}_box.png'
        )
      )
  written += _recording_figures(recs, out, marks)
  written += series_figures(sers, out, marks, args.episodes)
  for w in written:
    print(w)
  return 0


# --------------------------------------------------------------------------- video
def _size(text: str) -> Tuple[int, int]:
  w, x, h = text.lower().partition('x')
  if not (x and w.isdigit() and h.isdigit() and int(w) > 0 and int(h) > 0):
    raise ValueError(f'--size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 640x360')
  return int(w), int(h)


def cmd_video(args: argparse.Namespace) -> int:
  """An mp4, GIF or image strip of an evolved genome's replay (or of a recording)."""
  from mjxswarm.analysis import video

  if (args.source is None) == (args.recording is None):
    raise ValueError('give a RUN_DIR (or FILE.npy) to replay, or --recording FILE.npz; one of them')
  size = _size(args.size)
  out = pathlib.Path(args.out)
  paths = [out] + ([out.with_suffix('.gif')] if args.gif else [])
  if args.recording is not None:
    if args.trial is not None or args.among is not None or args.steps is not None:
      raise ValueError('--trial/--among/--steps choose a replay; a --recording is drawn as it was recorded')
    rec = read_recording(args.recording, args)
    scene, qpos, leds, label = rec.scene, rec.data['qpos'], rec.data.get('leds'), rec.label
    terms, flags = rec.data.get('terms', {}), int(rec.data.get('flags', 0))
  else:
    from mjxswarm.sim import scene as scene_lib

    _, cfg, _, label, _, qpos, leds, terms, flags = _replay(args)
    scene = scene_lib.build_scene(_scene_config(cfg))
  stop = len(qpos) if args.stop is None else min(args.stop, len(qpos))
  if not 0 <= args.start < stop:
    raise ValueError(f'--start {args.start} / --stop {args.stop}: allowed 0 <= start < stop <= {len(qpos)}')
  qpos = np.asarray(qpos)[args.start : stop]
  leds = None if leds is None else np.asarray(leds)[args.start : stop]
  overrides = {k: getattr(args, k) for k in ('azimuth', 'elevation', 'distance') if getattr(args, k) is not None}
  _, frames, fps = video.write_rollout(
    scene, qpos, leds, paths, args.camera, args.every, size=size, per_row=args.per_row, **overrides
  )
  log(f'{label}: {frames} frames at {fps:g} fps; terms {terms}; flags {flags}')
  for path in paths:
    print(path)
  return 0
