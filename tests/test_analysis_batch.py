"""The re-evaluation's default batch: as many controllers per compiled call as fit (no
compilation)."""

from mjxswarm.analysis import evaluate
from mjxswarm.experiments import presets
from mjxswarm.sim import physics, scene


def test_the_default_batch_fits_the_memory(monkeypatch):
  """Without ``batch`` a re-evaluation takes all controllers per call, or as many as fit in
  half the device memory (here made to hold 3 scenes' worth)."""
  config = presets.preset('demo')
  ev = evaluate.Reevaluator(evaluations=4)
  assert ev.auto_batch(config, evaluate.BASE, 7) == 7
  per = physics.scene_bytes(scene.build_scene(config.stages[0].scene), config.stages[0].physics) * physics.CARRY_FACTOR
  monkeypatch.setattr(physics, 'device_memory', lambda devices=1: (int(2 * 4 * per * 3), True, 'test'))
  assert ev.auto_batch(config, evaluate.BASE, 7) == 3
  monkeypatch.setattr(physics, 'device_memory', lambda devices=1: (1, True, 'test'))
  assert ev.auto_batch(config, evaluate.BASE, 7) == 1  # at least one; stage_parts then refuses it
