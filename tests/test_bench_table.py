"""scripts/bench_table.py rewrites the table below the marker of docs/benchmarks.md from the
JSON lines, keeps the prose above it, and leaves the page as it was when a line cannot be shown."""

from __future__ import annotations

import json
import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'scripts'))
import bench_table  # noqa: E402

LINE = dict(date='2026-12-25T09:00:00', device='NVIDIA H200', pipeline='evolve-run', backend='warp', N=20, B=960,
            dt=1 / 60, substeps=2, solver='cg', iterations=16, ls_iterations=8, control_steps_per_s=1.363e6,
            robot_steps_per_s=2.726e6, compile_s=19.1, flagged_fraction=0.0, command='mjxswarm evolve ch5-path')


def test_table_is_rewritten_below_the_marker_and_a_bad_line_leaves_the_page(tmp_path):
  md, jsonl = tmp_path / 'b.md', tmp_path / 'b.jsonl'
  md.write_text('# Benchmarks\n\nprose kept\n\n<!-- table -->\nold table\n')
  jsonl.write_text(json.dumps(LINE) + '\n')
  bench_table.main(['--jsonl', str(jsonl), '--md', str(md)])
  text = md.read_text()
  assert text.startswith('# Benchmarks\n\nprose kept\n') and 'old table' not in text
  assert '| 2026-12-25 | NVIDIA H200 | evolve-run | warp | 20 | 960 |' in text and '| 1.36M | 2.73M | 19.1 |' in text
  jsonl.write_text(json.dumps(dict(LINE, compile_s=[4.3, 19.1])) + '\n')  # not a number: the table cannot show it
  with pytest.raises(TypeError):
    bench_table.main(['--jsonl', str(jsonl), '--md', str(md)])
  assert md.read_text() == text
