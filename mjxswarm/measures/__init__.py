"""Quantities both learners share, computed from the simulation: the per-step view of a scene
and the gait kernels of fitness and rewards (``stepinfo``), and the swarm's shape: clusters and
their ellipses (``swarm_metrics``), and statistics over finite values (``stats``).  Built on
``mjxswarm.sim`` only."""
