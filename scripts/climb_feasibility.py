"""Scripted-climb feasibility sweep (C MuJoCo, CPU): what fraction of randomised placements a
scripted gait with pitch feedback gets onto a robot or up the 0.36 m step, per scenario,
step face, shell and gait kind (mjxswarm.climbing).  Writes one JSON line per case.

  python scripts/climb_feasibility.py --out runs/climb            # the full sweep
  python scripts/climb_feasibility.py --out runs/climb --every 3 --seeds 2 --scenarios alone stones-2
"""
from __future__ import annotations

import argparse
import itertools
import json
import pathlib
import time

from mjxswarm import climbing, robot


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  p.add_argument('--out', required=True, help='output directory (feasibility.jsonl)')
  p.add_argument('--scenarios', nargs='+', default=list(climbing.SCENARIOS), choices=climbing.SCENARIOS)
  p.add_argument('--faces', nargs='+', default=['vertical', 'acute'], choices=['vertical', 'acute', 'obtuse'])
  p.add_argument('--shells', nargs='+', default=sorted(robot.SHELLS), choices=sorted(robot.SHELLS))
  p.add_argument('--joint-range', default='wide', choices=sorted(robot.JOINT_RANGES))
  p.add_argument('--carapace', type=float, nargs='+', default=[0.0],
                 help='RobotConfig.carapace half-widths to sweep (0: none; 0.3 = CARAPACE_CLIMB)')
  p.add_argument('--kinds', nargs='+', default=list(climbing.GAITS), choices=climbing.GAITS)
  p.add_argument('--every', type=int, default=1, help='use every k-th gait of the grid')
  p.add_argument('--seeds', type=int, default=3, help='placements per gait')
  p.add_argument('--steps', type=int, default=600, help='control steps per attempt (30 Hz)')
  a = p.parse_args(argv)
  if a.every < 1 or a.seeds < 1 or a.steps < 1:
    p.error('--every, --seeds and --steps must be >= 1')
  out = pathlib.Path(a.out)
  out.mkdir(parents=True, exist_ok=True)
  path = out / 'feasibility.jsonl'
  for name, carapace, shell, kind in itertools.product(a.scenarios, a.carapace, a.shells, a.kinds):
    for face in (['-'] if name == 'onto' else a.faces):
      t0 = time.time()
      rc = robot.RobotConfig(shell=shell, joint_range=a.joint_range, carapace=carapace)
      probe = climbing.build_probe(name, rc, face='vertical' if face == '-' else face)
      gaits = climbing.gait_grid(kind)[::a.every]
      r = climbing.feasibility(probe, gaits, seeds=range(a.seeds), steps=a.steps)
      r.update(face=face, shell=shell, carapace=carapace, joint_range=a.joint_range, gait=kind, gaits=len(gaits),
               steps=a.steps, seconds=round(time.time() - t0, 1))
      with path.open('a') as f:
        f.write(json.dumps(r) + '\n')
      print(json.dumps(r), flush=True)


if __name__ == '__main__':
  main()
