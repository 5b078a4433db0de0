"""Ch7: line forming with PPO (§7.2-7.5, Table B.2, Table B.3).

:func:`ch7_line` builds the ``ch7-line`` preset: 10 robots aligned along x with random
headings on the flat field without walls (§7.2.1 and Fig 7.1 describe none; §7.5 calls it
"the flat field"), the block field of §7.5 for D′ and for D″ after its switch, 5000-step
episodes, reward setting A/B/C/D/D1 (D′)/D2 (D″) (``rl.rewards``), Table B.2 PPO, 10
learning trials.  The block region is §7.5's {−30 ≤ x ≤ 30, −10 ≤ y ≤ 150} with its axes
turned to our direction of travel (+x): 160 m long from 10 m behind the start, 60 m wide, so
that the 120 m an episode can cover at v_max = 0.024 m/step (Table B.3) lies on the blocks
(docs/results/ch7.md).  A comma list of A-D (``A,B,C,D``) trains those settings side by side
in one program, 10 trials each (``TrainConfig.settings``).
"""

from __future__ import annotations

from mjxswarm.rl import ppo, rewards, swarm_env, train
from mjxswarm.rl.train import TrainConfig

SETTINGS = rewards.SETTINGS
"""What ``mjxswarm train ch7-line --setting`` accepts (a comma list takes ``rewards.FLAT_SETTINGS``)."""


def ch7_line(setting: str = 'D') -> TrainConfig:
  """Ch7 line forming (PPO): reward setting A/B/C/D on the flat field, D1 (D′) on the block
  field, D2 (D″: flat, then the block field after 70 episodes), no walls (module docstring),
  Table B.2 PPO, 10 learning trials.  A comma list of A-D (``'A,B,C,D'``): those settings side
  by side in one program, 10 trials each (``TrainConfig.settings``)."""
  if isinstance(setting, str) and ',' in setting:
    settings = train.split_settings(setting)
    train.check_settings('ch7-line --setting', settings, shown=repr(setting))
    task = swarm_env.SwarmTask(scene=swarm_env.ch7_scene(10, 'flat'), setting=settings[0])
    return TrainConfig(name='ch7-line', task=task, ppo=ppo.PPOConfig(auto_reset=False), seeds=10, settings=settings)
  if setting not in SETTINGS:
    raise ValueError(f'ch7-line --setting={setting!r}; allowed: {list(SETTINGS)}')
  task = swarm_env.SwarmTask(scene=swarm_env.ch7_scene(10, 'rough' if setting == 'D1' else 'flat'), setting=setting)
  rough = swarm_env.SwarmTask(scene=swarm_env.ch7_scene(10, 'rough'), setting=setting) if setting == 'D2' else None
  return TrainConfig(name='ch7-line', task=task, ppo=ppo.PPOConfig(auto_reset=False), seeds=10, rough_task=rough)
