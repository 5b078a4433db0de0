"""scripts/climb_feasibility.py: --oscillators SWING:LIFT:FREQ becomes the Ch3 oscillator gait,
and a malformed value (or a ramp without a carapace) is refused by name before any probe is built."""

from __future__ import annotations

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'scripts'))
import climb_feasibility  # noqa: E402


def test_spec_gives_the_oscillator_at_full_output():
  g = climb_feasibility.oscillator_gait('0.35:0.9:1.5')
  assert (g.oscillator.swing, g.oscillator.lift, g.oscillator.freq, g.scale) == (0.35, 0.9, 1.5, 1.0)


@pytest.mark.parametrize('spec', ['0.35:0.3', '0.35:x:2', '1:2:3:4'])
def test_a_malformed_spec_is_refused_before_any_work(spec, tmp_path, capsys):
  with pytest.raises(SystemExit):
    climb_feasibility.main(['--out', str(tmp_path / 'out'), '--oscillators', spec])
  assert '--oscillators' in capsys.readouterr().err
  assert not (tmp_path / 'out').exists()


def test_a_ramp_without_a_carapace_is_refused_before_any_work(tmp_path, capsys):
  with pytest.raises(SystemExit):
    climb_feasibility.main(['--out', str(tmp_path / 'out'), '--carapace', '0', '0.3', '--ramp', '0.3'])
  assert 'RobotConfig.ramp=0.3 needs a carapace' in capsys.readouterr().err
  assert not (tmp_path / 'out').exists()
