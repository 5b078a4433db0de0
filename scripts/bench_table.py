"""Regenerates the table in docs/benchmarks.md from docs/benchmarks.jsonl.

Everything above the marker line ``<!-- table -->`` (the prose) is kept; everything below
it is rewritten from the JSON lines that ``scripts/bench_physics.py`` appends.

  python scripts/bench_table.py [--jsonl docs/benchmarks.jsonl] [--md docs/benchmarks.md]
"""

import argparse
import json
import os

MARKER = '<!-- table -->'
PROSE = """# Benchmarks

Lines come from `scripts/bench_physics.py` (docs/benchmarks.jsonl holds every field);
compare numbers only within one measurement (one process on one machine).
"""
COLUMNS = (
  'date',
  'device',
  'pipeline',
  'backend',
  'N',
  'B',
  'dt',
  'substeps',
  'solver it/ls',
  'control-steps/s',
  'robot-steps/s',
  'compile s',
  'peak GPU GB',
  'flagged',
  'GPU/CPU',
  'command',
)


def _si(x):
  if x is None:
    return '–'
  for scale, suffix in ((1e9, 'G'), (1e6, 'M'), (1e3, 'k')):
    if abs(x) >= scale:
      return f'{x / scale:.3g}{suffix}'
  return f'{x:.3g}'


def _cell(text) -> str:
  return str(text).replace('|', '\\|').replace('\n', ' ')


def row_cells(r: dict) -> list:
  solver = f"{r.get('solver', '?')} {r.get('iterations', '?')}/{r.get('ls_iterations', '?')}"
  dt = f"{r['dt']:.4g}" if isinstance(r.get('dt'), (int, float)) else '–'
  head = [
    r.get('date', '')[:10],
    r.get('device', ''),
    f"{r.get('pipeline', '')} ({r['kind']})" if r.get('kind') else r.get('pipeline', ''),  # compile: cold/warm
    r.get('backend', ''),
    r.get('N', ''),
    r.get('B', ''),
    dt,
    r.get('substeps', ''),
    solver,
  ]
  cmd = f"`{r.get('command', '')}`"
  if 'error' in r or 'skipped' in r:
    what = f"error: {r['error'][:120]}" if 'error' in r else f"skipped: {r['skipped']}"
    return head + [what, '', '', '', '', '', cmd]
  peak = r.get('peak_gpu_bytes')
  if peak:
    peak = f'{peak / 1e9:.2f}'
  elif r.get('xla_bytes'):  # XLA's own count when the process-wide peak was set earlier
    peak = f"~{r['xla_bytes'] / 1e9:.2f}"
  else:
    peak = '–'
  frac = r.get('flagged_fraction')
  flagged = '–' if frac is None else ('0' if frac == 0 else f"**{frac:.1%}** {r.get('flag_counts', '')}")
  comp, ratio = r.get('compile_s'), r.get('ratio_gpu_over_cpu')
  return head + [
    _si(r.get('control_steps_per_s', r.get('robot_control_steps_per_s'))),  # bench_ppo: robots x env-steps
    _si(r.get('robot_steps_per_s')),
    '–' if comp is None else f'{comp:.1f}',
    peak,
    flagged,
    '–' if ratio is None else f'{ratio:.2f}',
    cmd,
  ]


def table(rows: list) -> str:
  lines = ['| ' + ' | '.join(COLUMNS) + ' |', '|' + '---|' * len(COLUMNS)]
  lines += ['| ' + ' | '.join(_cell(c) for c in row_cells(r)) + ' |' for r in rows]
  return '\n'.join(lines) + '\n'


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--jsonl', default='docs/benchmarks.jsonl')
  p.add_argument('--md', default='docs/benchmarks.md')
  args = p.parse_args(argv)
  with open(args.jsonl) as f:
    rows = [json.loads(line) for line in f if line.strip()]
  prose = PROSE
  if os.path.exists(args.md):
    with open(args.md) as f:
      text = f.read()
    prose = text.split(MARKER, 1)[0] if MARKER in text else text.rstrip('\n') + '\n\n'
  note = (
    '\nrobot-steps/s = physics steps × N × B / s; control-steps/s = 30 Hz steps × N × B / s. '
    'Peak GPU GB with ~: XLA\'s buffer count for the run (the process-wide peak was set by an '
    'earlier configuration). Flagged: share of scenes with a NaN or an overflowed contact '
    'budget (physics.EnvState.flags); such lines do not count. GPU/CPU: robot-steps/s over C '
    'MuJoCo (mujoco.rollout, all host cores) for the same N, B and options in the same run.\n\n'
  )
  text = prose.rstrip('\n') + '\n\n' + MARKER + '\n' + note + table(rows)  # before the file is opened:
  with open(args.md, 'w') as f:  # a line the table cannot show leaves the page as it was
    f.write(text)
  print(f'{args.md}: {len(rows)} rows')


if __name__ == '__main__':
  main()
