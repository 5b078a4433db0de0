"""Scripted-climb feasibility sweep (C MuJoCo, CPU): what fraction of randomised placements a
scripted gait with pitch feedback gets onto a robot or up the 0.36 m step, per scenario,
step face, shell, carapace, ramp and gait kind (mjxswarm.analysis.climbing).  Writes one JSON line per case.

  python scripts/climb_feasibility.py --out runs/climb --jobs 16                # every gait, 3 seeds
  python scripts/climb_feasibility.py --out runs/climb --every 3 --seeds 2 --scenarios alone stones-2 on-stones-2
  python scripts/climb_feasibility.py --out runs/climb --carapace 0 0.3         # with and without
  python scripts/climb_feasibility.py --out runs/climb --carapace 0.3 --ramp 0 0.3   # a ramp behind the carapace
  # the Ch3 controller's widest gait (climbing.OscillatorGait), one row per SWING:LIFT:FREQ
  python scripts/climb_feasibility.py --out runs/climb --scenarios onto --joint-range narrow --carapace 0.3 \
    --shells normal --oscillators 0.35:0.3:2 0.35:0.9:2 --seeds 16
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing
import pathlib
import time

from mjxswarm.analysis import climbing
from mjxswarm.evo.controllers.gaits import OscillatorConfig
from mjxswarm.sim import robot

_PROBES = {}


def oscillator_gait(spec: str) -> climbing.OscillatorGait:
  """``'SWING:LIFT:FREQ'`` (rad, rad, Hz) -> the oscillator gait at full perceptron output."""
  try:
    swing, lift, freq = (float(v) for v in spec.split(':'))
  except ValueError:
    raise ValueError(f'--oscillators {spec!r}; expected SWING:LIFT:FREQ, e.g. 0.35:0.3:2') from None
  return climbing.OscillatorGait(OscillatorConfig(freq=freq, swing=swing, lift=lift))


def _gaits(kind: str, every: int) -> list:
  if kind.startswith('osc:'):
    return [oscillator_gait(kind[4:])]
  return list(climbing.gait_sample(kind, every))


def _attempts(task):
  """Worker: every seed of one gait in one case; the probe is built once per process."""
  case, gait_index, seeds, steps, every = task
  name, carapace, ramp, shell, kind, face, joint_range = case
  if case not in _PROBES:
    rc = robot.RobotConfig(shell=shell, joint_range=joint_range, carapace=carapace, ramp=ramp)
    _PROBES[case] = climbing.build_probe(name, rc, face='vertical' if face == '-' else face)
  gait = _gaits(kind, every)[gait_index]
  return case, [climbing.attempt(_PROBES[case], gait, s, steps) for s in range(seeds)]


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  p.add_argument('--out', required=True, help='output directory (feasibility.jsonl)')
  p.add_argument('--scenarios', nargs='+', default=list(climbing.SCENARIOS), choices=climbing.SCENARIOS)
  p.add_argument('--faces', nargs='+', default=['vertical', 'acute'], choices=['vertical', 'acute', 'obtuse'])
  p.add_argument('--shells', nargs='+', default=sorted(robot.SHELLS), choices=sorted(robot.SHELLS))
  p.add_argument(
    '--carapace',
    type=float,
    nargs='+',
    default=[0.0],
    help='RobotConfig.carapace half-widths (0: none; 0.3 = robot.CARAPACE_CLIMB)',
  )
  p.add_argument(
    '--ramp', type=float, nargs='+', default=[0.0], help='RobotConfig.ramp lengths (0: none; needs a carapace)'
  )
  p.add_argument('--joint-range', default='wide', choices=sorted(robot.JOINT_RANGES))
  p.add_argument('--kinds', nargs='+', default=list(climbing.GAITS), choices=climbing.GAITS)
  p.add_argument(
    '--oscillators',
    nargs='+',
    metavar='SWING:LIFT:FREQ',
    help='instead of --kinds: the Ch3 tripod oscillator at full output (climbing.OscillatorGait), '
    'one case per amplitude setting; Ch3 preset: 0.35:0.3:2',
  )
  p.add_argument(
    '--every', type=int, default=1, help='use every k-th gait of the grid (climbing.gait_sample: a shuffled order)'
  )
  p.add_argument('--seeds', type=int, default=3, help='placements per gait')
  p.add_argument('--steps', type=int, default=600, help='control steps per attempt (30 Hz)')
  p.add_argument('--jobs', type=int, default=1, help='worker processes')
  p.add_argument(
    '--strip',
    metavar='PNG',
    help='instead of a sweep: draw one attempt (the first case and gait, placement --strip-seed) as a frame strip',
  )
  p.add_argument('--strip-seed', type=int, default=0)
  p.add_argument('--strip-every', type=int, default=100, help='control steps between frames')
  p.add_argument(
    '--strip-camera',
    default='track',
    help="'track' (follows the climber), 'face' (a fixed side view of the face) or a rollout_frames camera",
  )
  a = p.parse_args(argv)
  if min(a.every, a.seeds, a.steps, a.jobs) < 1:
    p.error('--every, --seeds, --steps and --jobs must be >= 1')
  try:
    for c, r in itertools.product(a.carapace, a.ramp):
      robot.RobotConfig(carapace=c, ramp=r)  # refuse a bad value before any work
  except ValueError as e:
    p.error(str(e))
  kinds = a.kinds
  if a.oscillators:
    try:
      for spec in a.oscillators:
        oscillator_gait(spec)  # refuse a bad spec before any work
    except ValueError as e:
      p.error(str(e))
    kinds = [f'osc:{spec}' for spec in a.oscillators]
  if a.strip:
    return draw(a, kinds[0])
  out = pathlib.Path(a.out)
  out.mkdir(parents=True, exist_ok=True)
  path = out / 'feasibility.jsonl'
  cases = [
    (name, c, r, shell, kind, face, a.joint_range)
    for name, c, r, shell, kind in itertools.product(a.scenarios, a.carapace, a.ramp, a.shells, kinds)
    for face in (['-'] if name == 'onto' else a.faces)
  ]
  n_gaits = {case: len(_gaits(case[4], a.every)) for case in cases}
  tasks = [(case, g, a.seeds, a.steps, a.every) for case in cases for g in range(n_gaits[case])]
  results = {case: [] for case in cases}
  t0 = time.time()
  with multiprocessing.get_context('spawn').Pool(a.jobs) if a.jobs > 1 else _Serial() as pool:
    for case, rs in pool.imap_unordered(_attempts, tasks):
      results[case].append(rs)
      if len(results[case]) < n_gaits[case]:
        continue
      name, c, ramp, shell, kind, face, jr = case
      counts = climbing.tally(name, results[case])
      row = dict(
        scenario=name,
        face=face,
        shell=shell,
        carapace=c,
        ramp=ramp,
        joint_range=jr,
        gait=kind,
        gaits=n_gaits[case],
        seeds=a.seeds,
        steps=a.steps,
        **{k: v for k, v in counts.items() if k != 'scenario'},
        elapsed_s=round(time.time() - t0, 1),
      )
      with path.open('a') as f:
        f.write(json.dumps(row) + '\n')
      print(json.dumps(row), flush=True)


def draw(a, kind: str) -> None:
  """One attempt of the first case drawn as a strip (``--strip``), its outcome printed."""
  from mjxswarm.analysis import video
  from mjxswarm.sim import render

  name, face = a.scenarios[0], a.faces[0]
  rc = robot.RobotConfig(shell=a.shells[0], joint_range=a.joint_range, carapace=a.carapace[0], ramp=a.ramp[0])
  probe = climbing.build_probe(name, rc, face=face)
  r = climbing.attempt(probe, _gaits(kind, a.every)[0], a.strip_seed, a.steps, record=True)
  camera, view = a.strip_camera, {}
  if camera == 'track':
    camera = f'track:{probe.climber}'
  elif camera == 'face':  # a fixed side view of the last 1.5 m before the face
    camera, view = 'swarm', dict(lookat=[probe.x_face - 0.7, 0.0, 0.2], distance=2.8, azimuth=90.0, elevation=-12.0)
  frames = video.rollout_frames(probe.scene, r.pop('qpos'), camera=camera, every=a.strip_every, size=(400, 300), **view)
  render.render_strip(list(frames), a.strip)
  print(json.dumps(dict(scenario=name, face=face, gait=kind, seed=a.strip_seed, strip=a.strip, **r)))


class _Serial:
  """``Pool``'s imap_unordered in this process (``--jobs 1``)."""

  def __enter__(self):
    return self

  def __exit__(self, *exc):
    return False

  def imap_unordered(self, fn, tasks):
    return map(fn, tasks)


if __name__ == '__main__':
  main()
