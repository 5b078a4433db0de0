"""Reinforcement learning: the swarm as a multi-agent env (``swarm_env``), the Ch7 rewards
(``rewards``), PPO (``ppo``) and its training driver (``train``).  Built on
``mjxswarm.sim``; never imports ``mjxswarm.evo``."""
